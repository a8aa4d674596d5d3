#!/usr/bin/env bash
# Checks saltus recordings with the official Python clients, in a virtual environment made on
# first use (target/check-venv, or $SALTUS_CHECK_VENV).
#   tools/check-recordings/check.sh --rrd out/mars/recording.rrd --mcap out/mars/recording.mcap
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="${SALTUS_CHECK_VENV:-$here/../../target/check-venv}"
# shellcheck source=../venv.sh
. "$here/../venv.sh"
make_venv "$venv" "$here/requirements.txt"
# Foxglove's own JSON schemas (npm @foxglove/schemas), when npm is here: the MCAP messages are
# then also validated against them, not only against the schemas the file declares.
official="$venv/foxglove-schemas"
if command -v npm >/dev/null 2>&1 && [ ! -f "$official/FrameTransform.json" ]; then
    mkdir -p "$official"
    if ! (
        cd "$official"
        npm init -y >/dev/null
        npm install --silent --no-audit --no-fund @foxglove/schemas@2.1.0
        node -e '
            const s = require("@foxglove/schemas/jsonschema");
            for (const n of ["SceneUpdate", "FrameTransform"])
                require("fs").writeFileSync(n + ".json", JSON.stringify(s[n]));'
    ); then
        echo "note: could not fetch @foxglove/schemas with npm; checking without them" >&2
        rm -rf "$official"
    fi
fi
if [ -f "$official/FrameTransform.json" ]; then
    set -- --foxglove-schemas "$official" "$@"
fi
exec "$venv/bin/python" "$here/check.py" "$@"
