#!/usr/bin/env python3
"""ARCHITECTURE.md's crate table against the real dependency graph (`cargo metadata`).

Every workspace crate has a row (the tools listed in TOOLS excepted); the saltus crates a row
names under "depends on" are exactly the crate's normal dependencies among the workspace's;
and every one of them has a row above it, so the table's order is the layering and no crate
depends upward. Exits 1 naming each difference.
"""

import json
import re
import subprocess
import sys
from pathlib import Path

# Workspace members outside the layering: a generator binary, the build-once crate and the test
# kit (a dev-dependency only, depending on no saltus crate).
TOOLS = {"saltus-tilegen", "saltus-workspace-hack", "saltus-testkit"}

root = Path(__file__).resolve().parents[2]
meta = json.loads(
    subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps", "--offline"],
        cwd=root, check=True, capture_output=True, text=True,
    ).stdout
)
members = {p["name"] for p in meta["packages"]}
real = {
    p["name"]: {d["name"] for d in p["dependencies"] if d["kind"] is None and d["name"] in members} - TOOLS
    for p in meta["packages"]
}

text = (root / "ARCHITECTURE.md").read_text()
table = text.split("## Crates", 1)[1].split("\n\n", 2)[1]
rows = []
for line in table.splitlines()[2:]:
    cells = [c.strip() for c in line.strip().strip("|").split("|")]
    name = re.match(r"`([a-z0-9-]+)`", cells[0]).group(1)
    named = set(re.findall(r"saltus-[a-z0-9-]+", cells[2]))
    rows.append((name, named, cells[2]))

errors = []
order = [r[0] for r in rows]
for name in sorted(members - TOOLS - set(order)):
    errors.append(f"{name}: no row in ARCHITECTURE.md's crate table")
for i, (name, named, column) in enumerate(rows):
    if name not in real:
        errors.append(f"{name}: a row, but no such workspace crate")
        continue
    want = real[name]
    if column != "all of the above" and named != want:
        errors.append(
            f"{name}: the table names {sorted(named)}, its Cargo.toml has {sorted(want)}"
        )
    if column == "all of the above" and want != set(order[:i]):
        errors.append(f"{name}: 'all of the above' but it depends on {sorted(want)}")
    for dep in sorted(want):
        if dep in order and order.index(dep) > i:
            errors.append(f"{name} depends upward on {dep} (its row is below)")

if errors:
    print("ARCHITECTURE.md and the dependency graph disagree:", file=sys.stderr)
    for e in errors:
        print(f"  {e}", file=sys.stderr)
    sys.exit(1)
print(f"ok: {len(rows)} crates, each depending only on crates above it, as ARCHITECTURE.md says")
