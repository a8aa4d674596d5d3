#!/usr/bin/env bash
# Lists the dependencies that the README's main command (`cargo build --release`: the root
# package, no dev-dependencies) resolves with other features than the test command (`cargo test
# --release --workspace`: every member with its dev-dependencies). Each one is compiled twice;
# add its test-command features to crates/workspace-hack/Cargo.toml. No build: `cargo tree` only.
# Prints nothing and exits 0 when the two commands agree; exits 1 otherwise.
set -euo pipefail
cd "$(dirname "$0")/../.."

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# One line per (package, feature set) as the build resolves it; a package built for the host
# (build scripts, proc macros) with other features appears on a second line.
tree() {
  cargo tree --locked "$@" -f '{p} {f}' --prefix none \
    | sed -E 's/ \(\*\)$//; s/ \(proc-macro\)//; s/ \((\/|registry|git)[^)]*\)//; s/ +$//' | sort -u
}
tree -p saltus -e normal,build > "$tmp/main"
tree --workspace -e normal,build,dev > "$tmp/test"

status=0
# Packages of the main build whose feature sets the test build does not have all of.
while read -r name version features; do
  if ! grep -qxF "$name $version${features:+ $features}" "$tmp/test"; then
    echo "$name $version: main command [${features}]; test command:"
    awk -v n="$name" -v v="$version" '$1 == n && $2 == v { print "    [" $3 "]" }' "$tmp/test"
    status=1
  fi
done < "$tmp/main"
exit $status
