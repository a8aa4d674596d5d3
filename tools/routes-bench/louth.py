#!/usr/bin/env python3
"""Routes against the line on a real DEM: the same generated missions planned by `saltus batch`
along the line and with routing = "waypoints", timed, and summed up as BENCHMARKS.md gives them.

    tools/routes-bench/louth.py DEM.tif [--count 400] [--seed 20261224] [--jobs 2]

DEM.tif is the HiRISE Louth DTM of ../shared/data/mars (never committed); the rules are the
Mars scenario's. Needs the release binary (cargo build --release --locked). Writes its
manifests and results into a temporary folder and prints the table.
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
SALTUS = ROOT / "target" / "release" / "saltus"

SCENARIO = """name = "louth"
terrain = "{dem}"
start = [0.0, 0.0, 0.0]
goal = [1.0, 0.0, 0.0]
gravity = 3.711
clearance = 0.05
snap_tolerance = 0.01
points_per_segment = "auto"
{routing}
[rules.forward]
takeoff_deg = [60.0, 90.0]
landing_deg = [-90.0, -60.0]
relative_to_slope = true
max_takeoff_speed = 10.0
max_landing_speed = 10.0
"""

MANIFEST = """scenario = "{scenario}"
[[terrain]]
id = "louth"
path = "{dem}"
[[generate]]
terrain = "louth"
count = {count}
seed = {seed}
min_distance = 150.0
max_distance = 900.0
"""


def batch(work, name, routing, args):
    (work / f"{name}.toml").write_text(SCENARIO.format(dem=args.dem, routing=routing))
    manifest = work / f"{name}-manifest.toml"
    manifest.write_text(MANIFEST.format(scenario=f"{name}.toml", dem=args.dem, count=args.count, seed=args.seed))
    out = work / f"{name}.jsonl"
    t0 = time.monotonic()
    subprocess.run([str(SALTUS), "batch", str(manifest), "--out", str(out), "--jobs", str(args.jobs)],
                   check=True, stderr=subprocess.DEVNULL)
    wall = time.monotonic() - t0
    return wall, {l["id"]: l for l in map(json.loads, out.read_text().splitlines())}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("dem", type=pathlib.Path)
    p.add_argument("--count", type=int, default=400)
    p.add_argument("--seed", type=int, default=20261224)
    p.add_argument("--jobs", type=int, default=2)
    args = p.parse_args()
    args.dem = args.dem.resolve()
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        line_wall, line = batch(work, "line", "", args)
        route_wall, route = batch(work, "routed", 'routing = "waypoints"', args)
    feasible = lambda lines: sum(l["status"] == "feasible" for l in lines.values())
    more = [i for i, r in route.items() if r.get("hop_count") and line[i].get("hop_count")
            and r["hop_count"] > line[i]["hop_count"]]
    fewer = [i for i, r in route.items() if r.get("hop_count") and line[i].get("hop_count")
             and r["hop_count"] < line[i]["hop_count"]]
    rescued = [i for i, r in route.items() if r["status"] == "feasible" and line[i]["status"] != "feasible"]
    times = lambda lines, ids: [lines[i]["time_s"] for i in ids]
    n = len(line)
    print(f"| | line | routes |\n| --- | ---: | ---: |")
    print(f"| missions with a plan | {feasible(line)} of {n} | {feasible(route)} of {n} |")
    print(f"| wall time, {args.jobs} jobs | {line_wall:.1f} s | {route_wall:.1f} s ({route_wall / line_wall:.1f}x) |")
    print(f"| missions the line has no plan for, routed | | {len(rescued)} |")
    print(f"| missions with more hops than the line | | {len(more)} |")
    print(f"| missions with fewer hops than the line | | {len(fewer)} |")
    for name, lines in (("line", line), ("routes", route)):
        t = [l["time_s"] for l in lines.values()]
        print(f"| {name}: mission time median / 90th pct / max | {statistics.median(t):.2f} / "
              f"{statistics.quantiles(t, n=10)[-1]:.2f} / {max(t):.1f} s |")
    legs = [r["legs"] for r in route.values() if r.get("legs")]
    print(f"| legs of a route: 1 / 2 / 3+ | {legs.count(1)} / {legs.count(2)} / {sum(k >= 3 for k in legs)} |")


if __name__ == "__main__":
    main()
