#!/usr/bin/env bash
# Build once (issue 18): runs the builds of the README's two commands in order, in one target
# directory, and fails when the second one builds a crate of the first one's dependency tree
# again (with other features). Allowed in the second build: the workspace's own crates (their
# test targets) and dev-only dependencies (criterion, proptest, jsonschema, tempfile, ... and
# what only they use).
#
#   1. `cargo build --release --locked`: what the README's main command,
#      `cargo run --release --locked -- run configs/mars.toml`, builds (the root package `saltus`
#      and its one binary; no dev-dependencies, no other members).
#   2. `cargo test --release --locked --workspace --no-run`: what the README's test command
#      builds before it runs the tests.
#
# Cargo reports every unit of both builds as JSON, fresh or not, with the files it stands for
# (their names carry the hash of the features and flags). A dependency of step 1 whose unit in
# step 2 has other files was built twice; on a fresh machine the README's test command would
# compile it again. This holds on a warm target directory too, where both copies already exist
# and nothing says `Compiling`. `tools/build-once/features-diff.sh` names the features that
# differ; the fix goes into crates/workspace-hack/Cargo.toml.
set -euo pipefail
cd "$(dirname "$0")/../.."

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

echo "== build once, 1/2: the main command's build: cargo build --release --locked"
cargo build --release --locked --message-format=json-render-diagnostics > "$tmp/main.json"
echo "== build once, 2/2: the test command's build: cargo test --release --locked --workspace --no-run"
cargo test --release --locked --workspace --no-run --message-format=json-render-diagnostics \
  > "$tmp/test.json"
cargo metadata --locked --no-deps --format-version 1 > "$tmp/metadata.json"

status=0
python3 - "$tmp/main.json" "$tmp/test.json" "$tmp/metadata.json" <<'PY' || status=$?
import json
import sys

def artifacts(path):
    out = []
    with open(path) as f:
        for line in f:
            if line.startswith("{"):
                msg = json.loads(line)
                if msg.get("reason") == "compiler-artifact":
                    out.append(msg)
    return out

main, test = artifacts(sys.argv[1]), artifacts(sys.argv[2])
with open(sys.argv[3]) as f:
    members = set(json.load(f)["workspace_members"])

def name(pkg_id):
    # "registry+https://...#serde@1.0.230" -> "serde 1.0.230"; "path+file:///x#0.1.0" -> "x 0.1.0"
    tail = pkg_id.rsplit("#", 1)[-1]
    if "@" in tail:
        return tail.replace("@", " ")
    return pkg_id.rsplit("#", 1)[0].rstrip("/").rsplit("/", 1)[-1] + " " + tail

main_pkgs = {a["package_id"] for a in main if a["package_id"] not in members}
main_files = {f for a in main for f in a["filenames"]}
again = {}
compiled = {"workspace": 0, "dev-only": 0, "again": 0}
for a in test:
    pkg = a["package_id"]
    kind = "workspace" if pkg in members else "again" if pkg in main_pkgs else "dev-only"
    # Other files: another build of the crate (other features). Same files but not fresh:
    # step 1's build did not hold (a flag or the environment differs).
    if kind == "again" and (not a["fresh"] or not set(a["filenames"]) <= main_files):
        again.setdefault(name(pkg), []).append(
            "[%s]%s" % (",".join(a["features"]), "" if a["fresh"] else " (compiled now)"))
    if not a["fresh"]:
        compiled[kind] += 1

print("== build once: step 1 has %d units (%d dependency packages); step 2 compiled %d units now: "
      "%d of the workspace, %d of dev-only dependencies, %d of the main command's dependencies"
      % (len(main), len(main_pkgs), sum(compiled.values()), compiled["workspace"],
         compiled["dev-only"], compiled["again"]))
if again:
    print("FAIL: the README's test command builds these dependencies of the main command again,"
          " with other features (%d):" % len(again))
    for pkg in sorted(again):
        print("  %s: %s" % (pkg, "; ".join(again[pkg])))
    sys.exit(1)
print("ok: the README's test command reuses every dependency the main command built")
PY
if [ $status -ne 0 ]; then
  echo "Features that differ between the two builds (tools/build-once/features-diff.sh):"
  tools/build-once/features-diff.sh || true
fi
exit $status
