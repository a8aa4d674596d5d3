#!/usr/bin/env bash
# Checks saltus recordings with the official Python clients, in a virtual environment made on
# first use (target/check-venv, or $SALTUS_CHECK_VENV).
#   tools/check-recordings/check.sh --rrd out/mars/recording.rrd --mcap out/mars/recording.mcap
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="${SALTUS_CHECK_VENV:-$here/../../target/check-venv}"
stamp="$venv/.requirements"
if ! cmp -s "$here/requirements.txt" "$stamp" 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$here/requirements.txt"
    cp "$here/requirements.txt" "$stamp"
fi
exec "$venv/bin/python" "$here/check.py" "$@"
