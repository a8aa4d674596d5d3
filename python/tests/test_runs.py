"""Replays, batches, errors and interrupts: what `saltus run` and `saltus batch` write, the
CLI's error messages, and long calls that Ctrl-C stops."""

from __future__ import annotations

import json
import os
import signal
import threading
import time

import pytest

import saltus

MARS = "configs/mars.toml"
MANIFEST = "tools/cluster/demo-missions.toml"


def test_a_replay_is_saltus_runs_montecarlo_json(in_repo, saltus_cli, tmp_path):
    saltus_cli("run", MARS, "--runs", "8", "--seed", "3", "--no-recordings", "--out", str(tmp_path))
    cli = json.loads((tmp_path / "montecarlo.json").read_text())
    done = saltus.replay(saltus.Scenario.from_toml(MARS), runs=8, seed=3)
    assert done == cli
    assert done["runs"] == 8 and done["seed"] == 3
    assert [loop["planner"] for loop in done["closed_loops"]] == ["fewest_hops", "safest", "min_success"]
    with pytest.raises(saltus.InputError, match="runs: expected a whole number >= 1, got 0"):
        saltus.replay(saltus.Scenario.from_toml(MARS), runs=0)


def test_a_routed_replay_is_saltus_runs_montecarlo_json(in_repo, saltus_cli, tmp_path):
    ridge = "configs/ridge.toml"
    saltus_cli("run", ridge, "--runs", "4", "--no-recordings", "--out", str(tmp_path))
    cli = json.loads((tmp_path / "montecarlo.json").read_text())
    done = saltus.replay(saltus.Scenario.from_toml(ridge), runs=4)
    assert done == cli
    route = json.loads((tmp_path / "plan.json").read_text())
    assert route["routing"] == "waypoints" and len(route["legs"]) >= 2
    assert len(done["open_loop"]["landings"]) == route["hop_count"]


def test_a_batch_yields_saltus_batchs_lines(in_repo, saltus_cli, tmp_path):
    out = tmp_path / "results.jsonl"
    saltus_cli("batch", MANIFEST, "--out", str(out))
    cli = {line["id"]: line for line in map(json.loads, out.read_text().splitlines())}
    lines = list(saltus.batch(MANIFEST))
    assert [line["id"] for line in lines] == ["m-off"] + [f"demo-7-{n}" for n in range(14)]
    for line in lines:
        want = cli[line["id"]]
        assert line.keys() == want.keys()
        # Everything but the time each mission took.
        assert {k: v for k, v in line.items() if k != "time_s"} == {
            k: v for k, v in want.items() if k != "time_s"}
    assert lines[0]["status"] == "error" and "outside the terrain" in lines[0]["reason"]
    shard = list(saltus.batch(MANIFEST, shard=(1, 4)))
    assert [line["id"] for line in shard] == [lines[i]["id"] for i in range(1, 15, 4)]
    with pytest.raises(saltus.InputError, match="shard"):
        saltus.batch(MANIFEST, shard=(4, 4))


@pytest.mark.parametrize(
    "args, call",
    [
        (["plan", "missing.toml"], lambda: saltus.Scenario.from_toml("missing.toml")),
        (["plan", MARS, "--goal", "1e6,0,0"],
         lambda: saltus.plan(saltus.Scenario.from_toml(MARS, goal=[1e6, 0.0, 0.0]))),
        (["plan", MARS, "--goal", "923,445,70"],
         lambda: saltus.plan(saltus.Scenario.from_toml(MARS, goal=[923.0, 445.0, 70.0]))),
        (["batch", "nowhere.toml", "--out", "/dev/null"], lambda: saltus.batch("nowhere.toml")),
    ],
    ids=["no scenario file", "goal off the terrain", "goal above the surface", "no manifest"],
)
def test_errors_carry_the_clis_message(in_repo, saltus_cli, args, call):
    cli = saltus_cli(*args, check=2).stderr
    with pytest.raises(saltus.InputError) as raised:
        call()
    assert f"saltus: error: {raised.value}\n" == cli
    assert isinstance(raised.value, saltus.SaltusError)


def test_a_long_call_releases_the_gil_and_ctrl_c_stops_it(in_repo):
    scenario = saltus.Scenario.from_toml(MARS)
    ticks = []
    stop = threading.Event()

    def tick() -> None:
        # Runs only while the replay has let go of the GIL.
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.01)

    ticker = threading.Thread(target=tick)
    ticker.start()
    # A shell that starts a job in the background has it ignore SIGINT, and Python then installs
    # no handler of its own: the test installs Python's, whatever started it.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    began = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            saltus.replay(scenario, runs=100_000, seed=1)
    finally:
        stop.set()
        ticker.join()
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert time.monotonic() - began < 5.0
    assert len([t for t in ticks if began + 0.1 < t < began + 0.5]) > 10
