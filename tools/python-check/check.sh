#!/usr/bin/env bash
# The Python package (python/, issue 37): `pip install ./python` into a virtual environment,
# as a user installs it, then its tests (pytest python/tests), which run the `saltus` binary
# of `cargo build --release --locked` beside it. CI runs it after the workspace's tests.
#
# The virtual environment is made on first use (target/python-venv, or $SALTUS_PYTHON_VENV)
# with python/tests/requirements.txt. maturin builds the native module with cargo in the
# workspace's target directory from its Cargo.lock (`cargo rustc --release --locked -p
# saltus-python`, PYO3_BUILD_EXTENSION_MODULE set). First that build is made here with cargo's
# report of every unit, and the script fails when it compiles a crate of `cargo build
# --release --locked` again (the workspace's crates or their dependencies with other features:
# see crates/workspace-hack/Cargo.toml); only PyO3, rust-numpy and the module may be its own.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
venv="${SALTUS_PYTHON_VENV:-$root/target/python-venv}"
# shellcheck source=../venv.sh
. "$root/tools/venv.sh"
make_venv "$venv" "$root/python/tests/requirements.txt"

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$root"
start=$SECONDS
cargo build --release --locked --message-format=json-render-diagnostics > "$tmp/main.json"
# The interpreter maturin will name, so that pip's build below finds this one fresh.
PYO3_BUILD_EXTENSION_MODULE=1 PYO3_PYTHON="$venv/bin/python3" \
  cargo build --release --locked -p saltus-python --message-format=json-render-diagnostics \
  > "$tmp/python.json"
python3 - "$tmp/main.json" "$tmp/python.json" <<'PY'
import json
import sys

def artifacts(path):
    with open(path) as f:
        return [m for m in map(json.loads, filter(lambda l: l.startswith("{"), f))
                if m.get("reason") == "compiler-artifact"]

main, python = artifacts(sys.argv[1]), artifacts(sys.argv[2])
main_pkgs = {a["package_id"] for a in main}
main_files = {f for a in main for f in a["filenames"]}
# A crate of the main build whose unit here has other files is built twice.
again = sorted({a["package_id"].rsplit("#", 1)[-1] for a in python
                if a["package_id"] in main_pkgs and not set(a["filenames"]) <= main_files})
own = sorted({a["package_id"].rsplit("#", 1)[-1] for a in python if a["package_id"] not in main_pkgs})
print("== the Python package's build: %d units, its own: %s" % (len(python), ", ".join(own)))
if again:
    print("FAIL: the Python package's build compiles again crates of `cargo build --release "
          "--locked`, with other features (crates/workspace-hack/Cargo.toml): " + ", ".join(again))
    sys.exit(1)
print("ok: the Python package's build reuses every crate the main command built")
PY
if ! "$venv/bin/pip" install -v --disable-pip-version-check --force-reinstall --no-deps \
  ./python > "$tmp/pip.log" 2>&1; then
  cat "$tmp/pip.log"
  exit 1
fi
compiled=$(sed -n 's/^ *Compiling \([^ ]*\) v.*/\1/p' "$tmp/pip.log" | tr '\n' ' ')
echo "== pip install ./python: $((SECONDS - start)) s with the builds above (maturin compiled: ${compiled:-nothing})"
exec "$venv/bin/python" -m pytest python/tests -q -p no:cacheprovider "$@"
