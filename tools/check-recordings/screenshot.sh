#!/usr/bin/env bash
# Renders the default layout of an .rrd to PNG, as a reviewer's browser would show it: rerun's
# web viewer (`rerun --serve-web`, from the check venv) on 127.0.0.1, opened by Debian's
# Chromium, headless, with software WebGL (SwiftShader), driven over the Chrome DevTools
# Protocol by screenshot.mjs (Node >= 20, no npm packages).
#   tools/check-recordings/screenshot.sh out/mars/recording.rrd out/mars/recording.png
# Environment: SALTUS_SCREENSHOT_WAIT_S (default 45: the viewer loads, streams and draws),
# SALTUS_SCREENSHOT_SIZE (default 1600,900), SALTUS_CHECK_VENV, CHROMIUM (default chromium).
set -euo pipefail
if [ $# -ne 2 ]; then
    echo "usage: $0 RECORDING.rrd OUT.png" >&2
    exit 2
fi
rrd=$1 png=$2
[ -f "$rrd" ] || { echo "$0: no such recording: $rrd" >&2; exit 2; }
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="${SALTUS_CHECK_VENV:-$here/../../target/check-venv}"
chromium="${CHROMIUM:-chromium}"
command -v "$chromium" >/dev/null || { echo "$0: $chromium not found (apt-get install chromium)" >&2; exit 2; }
command -v node >/dev/null || { echo "$0: node not found (Node >= 20)" >&2; exit 2; }
# shellcheck source=../venv.sh
. "$here/../venv.sh"
make_venv "$venv" "$here/requirements.txt"

free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
web=$(free_port) grpc=$(free_port) devtools=$(free_port)
scratch=$(mktemp -d)
pids=()
# Each server runs in a session of its own (setsid), stopped as a group by its own id: the
# venv's `rerun` is a wrapper that starts the viewer binary as a child, and Chromium has helpers.
cleanup() {
    for p in "${pids[@]}"; do kill -- "-$p" 2>/dev/null || true; done
    for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
    rm -rf "$scratch"
}
trap cleanup EXIT

setsid "$venv/bin/rerun" --serve-web --bind 127.0.0.1 --web-viewer-port "$web" --port "$grpc" \
    "$rrd" >"$scratch/rerun.log" 2>&1 &
pids+=($!)
setsid "$chromium" --headless=new --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader \
    --ignore-gpu-blocklist --window-size="${SALTUS_SCREENSHOT_SIZE:-1600,900}" \
    --remote-debugging-address=127.0.0.1 --remote-debugging-port="$devtools" \
    --user-data-dir="$scratch/profile" about:blank >"$scratch/chromium.log" 2>&1 &
pids+=($!)
for _ in $(seq 1 60); do
    if curl -sf "http://127.0.0.1:$web/" >/dev/null && curl -sf "http://127.0.0.1:$devtools/json/version" >/dev/null; then
        break
    fi
    sleep 0.5
done
curl -sf "http://127.0.0.1:$web/" >/dev/null || { cat "$scratch/rerun.log" >&2; echo "$0: the web viewer did not start" >&2; exit 1; }
url="http://127.0.0.1:$web/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A$grpc%2Fproxy"
node --experimental-websocket --no-warnings "$here/screenshot.mjs" "$devtools" "$url" "$png.partial" \
    "${SALTUS_SCREENSHOT_WAIT_S:-45}"
mv "$png.partial" "$png"
echo "wrote $png"
