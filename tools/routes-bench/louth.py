#!/usr/bin/env python3
"""Routes against the line on a real DEM: the same generated missions planned by `saltus batch`
along the line and with routing = "waypoints", timed, and summed up as BENCHMARKS.md gives them.

    tools/routes-bench/louth.py DEM.tif [--count 400] [--seed 20261224] [--jobs 2]
                                        [--baseline N] [--spacings 10,5]

DEM.tif is the HiRISE Louth DTM of ../shared/data/mars (never committed); the rules are the
Mars scenario's. Needs the release binary (cargo build --release --locked). Writes its
manifests and results into a temporary folder and prints the table.

With --baseline N, the first N missions are also planned by the single-hop lattice of
crates/route/examples/single_hop_lattice.rs (`cargo build --release --locked -p saltus-route
--example single_hop_lattice`) at each lattice spacing, in --jobs processes, and a second table
sets it beside the line and the routes on those missions.
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
SALTUS = ROOT / "target" / "release" / "saltus"
LATTICE = ROOT / "target" / "release" / "examples" / "single_hop_lattice"

MARS = ROOT / "configs" / "mars.toml"


def scenario(dem, routing):
    """configs/mars.toml's rules and settings on `dem` (read at its own scale: no [raster]),
    with `routing`; start and goal are the manifest's."""
    kept, table = [], None
    for line in MARS.read_text().splitlines():
        if line.startswith("["):
            table = line.split("]")[0] + "]"
        key = line.split("=")[0].strip()
        if table == "[raster]" or (table is None and key in ("name", "terrain", "start", "goal")):
            continue
        kept.append(line)
    head = f'name = "louth"\nterrain = "{dem}"\nstart = [0.0, 0.0, 0.0]\ngoal = [1.0, 0.0, 0.0]\n{routing}\n'
    return head + "\n".join(kept) + "\n"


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
    (work / f"{name}.toml").write_text(scenario(args.dem, routing))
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
    p.add_argument("--baseline", type=int, default=0, metavar="N")
    p.add_argument("--spacings", default="10,5", help="lattice spacings of the baseline, m")
    args = p.parse_args()
    args.dem = args.dem.resolve()
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        line_wall, line = batch(work, "line", "", args)
        route_wall, route = batch(work, "routed", 'routing = "waypoints"', args)
        lattices = baseline(work, route, args) if args.baseline else {}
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
    if lattices:
        compare(line, route, lattices)


def natural(mission_id):
    return [int(p) if p.isdigit() else p for p in mission_id.split("-")]


def baseline(work, route, args):
    """The single-hop lattice on the first N missions, at each spacing: {spacing: {id: (hops, time_s)}}."""
    ids = sorted(route, key=natural)[: args.baseline]
    chunks = [ids[i :: args.jobs] for i in range(args.jobs)]
    found = {}
    for spacing in args.spacings.split(","):
        procs = []
        for n, chunk in enumerate(chunks):
            tsv = work / f"missions-{n}.tsv"
            tsv.write_text("".join(" ".join([i] + [repr(x) for x in route[i]["start"] + route[i]["goal"]]) + "\n" for i in chunk))
            procs.append(subprocess.Popen([str(LATTICE), str(work / "routed.toml"), str(tsv), spacing],
                                          stdout=subprocess.PIPE, text=True))
        rows = {}
        for proc in procs:
            out, _ = proc.communicate()
            if proc.returncode:
                sys.exit(f"single_hop_lattice exited {proc.returncode}")
            for row in out.splitlines():
                i, hops, _evaluated, _nodes, time_s = row.split()
                rows[i] = (None if hops == "-" else int(hops), float(time_s))
        found[spacing] = rows
    return found


def compare(line, route, lattices):
    ids = sorted(next(iter(lattices.values())), key=natural)
    hops = lambda lines, i: lines[i].get("hop_count") if lines[i]["status"] == "feasible" else None
    columns = [("line", {i: (hops(line, i), line[i]["time_s"]) for i in ids}),
               ("routes", {i: (hops(route, i), route[i]["time_s"]) for i in ids})]
    columns += [(f"single-hop lattice, {s} m", rows) for s, rows in lattices.items()]
    every = [i for i in ids if all(c[i][0] is not None for _, c in columns)]
    print(f"\n| the first {len(ids)} missions | " + " | ".join(n for n, _ in columns) + " |")
    print("| --- |" + " ---: |" * len(columns))
    print("| missions with a plan | " + " | ".join(str(sum(c[i][0] is not None for i in ids)) for _, c in columns) + " |")
    print(f"| hops, summed over the {len(every)} all of them plan | " + " | ".join(str(sum(c[i][0] for i in every)) for _, c in columns) + " |")
    print("| time per mission, mean / max | " + " | ".join(
        f"{statistics.mean(c[i][1] for i in ids):.2f} / {max(c[i][1] for i in ids):.1f} s" for _, c in columns) + " |")


if __name__ == "__main__":
    main()
