#!/usr/bin/env python3
"""Checks saltus recordings with the official Python clients.

    check.py [--rrd FILE.rrd] [--mcap FILE.mcap] [--expect-hops N]

- MCAP (the `mcap` package): a summary with statistics and chunk indexes, zstd chunks, every
  channel's schema and encodings, every message valid against the JSON Schema its channel
  declares (and, with --foxglove-schemas, the Foxglove messages against Foxglove's own
  schemas), message counts matching the statistics, log times in order.
- .rrd (`rerun-sdk`, whose wheel ships the `rerun` program): `rerun rrd verify` must say it
  verified the file (it prints "0 files verified" rather than failing on junk, so its output
  is read, not only its exit code), and `rerun rrd print` must list the entity paths saltus
  documents.

Exit 0 when every check passes, 1 otherwise; a line per check on stdout.
"""

import argparse
import collections
import json
import os
import re
import shutil
import subprocess
import sys

FOXGLOVE = {"/scene": "foxglove.SceneUpdate", "/tf": "foxglove.FrameTransform"}
SALTUS = {
    "/saltus/plan": "saltus.Plan",
    "/saltus/hop": "saltus.Hop",
    "/saltus/montecarlo/landing": "saltus.MonteCarloLanding",
    "/saltus/montecarlo/hop": "saltus.MonteCarloHop",
    "/saltus/montecarlo/reliability": "saltus.ReliabilityBin",
}
ENTITY_FIELDS = {
    "timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "arrows", "cubes",
    "spheres", "cylinders", "lines", "triangles", "texts", "models",
}
# Always present in a recording of a feasible plan; with --expect-hops N and a replay, the
# Monte-Carlo paths too.
RRD_ENTITIES = [
    "/mission",
    "/mission/terrain",
    "/mission/chain",
    "/mission/ends",
    "/mission/plan/arcs",
    "/mission/plan/landings",
    "/mission/plan/cones/takeoff",
    "/mission/plan/cones/landing",
    "/mission/hopper",
    "/stats/plan/takeoff_speed_mps",
    "/stats/plan/landing_speed_mps",
    "/stats/plan/flight_time_s",
    "/events",
]
REPLAY_ENTITIES = [
    "/mission/montecarlo/robots",
    "/mission/closed_loop/fewest_hops/paths",
    "/mission/closed_loop/safest/paths",
    "/mission/closed_loop/min_success/paths",
    "/stats/landing_error_m/median",
    "/stats/reliability/safest",
]

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def official_validators(folder):
    """Validators of Foxglove's own schemas (from npm @foxglove/schemas), by topic."""
    import jsonschema

    if not folder:
        return {}
    out = {}
    for topic, name in FOXGLOVE.items():
        with open(os.path.join(folder, name.split(".")[1] + ".json")) as f:
            out[topic] = jsonschema.Draft202012Validator(json.load(f))
    return out


def check_mcap(path, expect_hops, foxglove_schemas):
    import jsonschema
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        check(summary is not None, f"{path}: has a summary")
        if summary is None:
            return
        check(summary.statistics is not None, f"{path}: summary has statistics")
        check(len(summary.chunk_indexes) > 0, f"{path}: has chunk indexes")
        compressions = {c.compression for c in summary.chunk_indexes}
        check(compressions == {"zstd"}, f"{path}: chunks are zstd ({sorted(compressions)})")
        topics = {ch.topic: ch for ch in summary.channels.values()}
        expected = {**FOXGLOVE, **SALTUS}
        check(set(topics) == set(expected), f"{path}: topics {sorted(topics)}")
        validators = {}
        for topic, ch in topics.items():
            schema = summary.schemas[ch.schema_id]
            check(schema.name == expected.get(topic), f"{topic}: schema {schema.name}")
            check(schema.encoding == "jsonschema" and ch.message_encoding == "json",
                  f"{topic}: jsonschema / json encodings")
            doc = json.loads(schema.data)
            jsonschema.Draft202012Validator.check_schema(doc)
            validators[ch.id] = jsonschema.Draft202012Validator(doc)
        counts = collections.Counter()
        invalid = collections.Counter()
        official = official_validators(foxglove_schemas)
        not_official = collections.Counter()
        entity_fields_ok = True
        last = 0
        ordered = True
        f.seek(0)
        for _schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            counts[channel.topic] += 1
            doc = json.loads(message.data)
            if not validators[channel.id].is_valid(doc):
                invalid[channel.topic] += 1
            if channel.topic in official and not official[channel.topic].is_valid(doc):
                not_official[channel.topic] += 1
            if channel.topic == "/scene":
                for e in doc.get("entities", []):
                    entity_fields_ok &= set(e) == ENTITY_FIELDS
            ordered &= message.log_time >= last
            last = message.log_time
        for topic in sorted(topics):
            stat = summary.statistics.channel_message_counts.get(topics[topic].id, 0)
            # A plan without a replay has no Monte-Carlo messages, an infeasible one no hops.
            needed = topic in ("/scene", "/tf", "/saltus/plan")
            check(counts[topic] == stat and (stat > 0 or not needed),
                  f"{topic}: {counts[topic]} messages, statistics say {stat}")
            check(invalid[topic] == 0, f"{topic}: every message valid against its schema")
        for topic in sorted(official):
            check(not_official[topic] == 0,
                  f"{topic}: every message valid against Foxglove's own schema (@foxglove/schemas)")
        if not official:
            print("skip Foxglove's own schemas: no --foxglove-schemas (check.sh fetches them with npm)")
        check(entity_fields_ok, "/scene: every SceneEntity carries all its fields")
        check(ordered, f"{path}: messages in log-time order")
        if expect_hops is not None:
            check(counts["/saltus/hop"] == expect_hops,
                  f"/saltus/hop: {counts['/saltus/hop']} hops, expected {expect_hops}")


def rerun_cli():
    here = os.path.dirname(sys.executable)
    for candidate in (os.path.join(here, "rerun"), shutil.which("rerun")):
        if candidate and os.path.exists(candidate):
            return candidate
    return None


def check_rrd(path, expect_hops):
    import rerun as rr

    check(rr.__version__.startswith("0.36."), f"rerun-sdk {rr.__version__} (0.36 expected)")
    exe = rerun_cli()
    check(exe is not None, "the rerun CLI is installed (rerun-sdk ships it)")
    if exe is not None:
        out = subprocess.run([exe, "rrd", "verify", path], capture_output=True, text=True)
        text = out.stdout + out.stderr
        verified = re.search(r"(\d+) files? verified", text)
        n = int(verified.group(1)) if verified else 0
        check(out.returncode == 0 and n == 1,
              f"rerun rrd verify {path}: exit {out.returncode}, {n} file(s) verified")
        if n != 1:
            print(text.strip())
    if exe is None:
        return
    # The official reader's listing of every chunk: "Chunk(...) with N rows (...) - /path - ...".
    out = subprocess.run([exe, "rrd", "print", path], capture_output=True, text=True)
    rows = collections.Counter()
    for m in re.finditer(r"^Chunk\(\S+\) with (\d+) rows? \(.*?\) - (\S+)", out.stdout, re.M):
        rows[m.group(2)] += int(m.group(1))
    check(out.returncode == 0 and rows, f"rerun rrd print {path}: {sum(rows.values())} rows")
    replay = any(e.startswith("/mission/montecarlo/") for e in rows)
    expected = RRD_ENTITIES + (REPLAY_ENTITIES if replay else [])
    if replay and expect_hops is not None:
        for h in range(1, expect_hops + 1):
            expected += [f"/mission/montecarlo/hop_{h}/trajectories",
                         f"/mission/montecarlo/hop_{h}/landings"]
    for e in expected:
        check(rows[e] > 0, f"{path}: entity {e} ({rows[e]} rows)")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rrd")
    p.add_argument("--mcap")
    p.add_argument("--expect-hops", type=int)
    p.add_argument("--foxglove-schemas", help="a folder with SceneUpdate.json and FrameTransform.json")
    a = p.parse_args()
    if not (a.rrd or a.mcap):
        p.error("give --rrd, --mcap or both")
    if a.mcap:
        check_mcap(a.mcap, a.expect_hops, a.foxglove_schemas)
    if a.rrd:
        check_rrd(a.rrd, a.expect_hops)
    print(f"{len(failures)} check(s) failed" if failures else "all checks passed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
