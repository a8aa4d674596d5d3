"""The stubs: they match the native module (mypy's stubtest), and code using the package
type-checks under `mypy --strict` while a misuse does not."""

from __future__ import annotations

import subprocess
import sys
import textwrap

USAGE = '''
from pathlib import Path

import numpy as np
import numpy.typing as npt

import saltus

scenario: saltus.Scenario = saltus.Scenario.from_toml(Path("configs/mars.toml"), gravity=3.711)
plan: saltus.Plan = saltus.plan(scenario, routing="line", objective="safest")
count: int = plan.hop_count
success: float | None = plan.predicted_success
takeoffs: npt.NDArray[np.float64] = plan.hops["takeoff_3d"]
terrain = saltus.Terrain.from_array(np.zeros((3, 3)), 1.0, origin=(0.0, 0.0))
heights: npt.NDArray[np.float64] = terrain.heights
frame: str = terrain.frame
done: dict[str, object] = saltus.replay(scenario, runs=3, seed=2)
for line in saltus.batch("missions.toml", shard=(0, 2)):
    status: object = line["status"]
try:
    saltus.Terrain.open("dem.tif")
except saltus.InputError as e:
    message: str = str(e)
'''

MISUSE = '''
import saltus

saltus.plan(saltus.Scenario.from_toml("a.toml"), routing="sideways")
saltus.replay(saltus.Scenario.from_toml("a.toml"), runs="many")
n: str = saltus.plan(saltus.Scenario.from_toml("a.toml")).hop_count
'''


def test_the_stubs_match_the_native_module(tmp_path):
    done = subprocess.run([sys.executable, "-m", "mypy.stubtest", "saltus._saltus"],
                          capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr


def test_code_using_the_package_type_checks_strictly_and_misuse_does_not(tmp_path):
    # One mypy run over both files (numpy's stubs are read once).
    (tmp_path / "usage.py").write_text(textwrap.dedent(USAGE))
    (tmp_path / "misuse.py").write_text(textwrap.dedent(MISUSE))
    done = subprocess.run([sys.executable, "-m", "mypy", "--strict", "usage.py", "misuse.py"],
                          capture_output=True, text=True, cwd=tmp_path)
    errors = [line for line in done.stdout.splitlines() if ": error:" in line]
    assert not [e for e in errors if e.startswith("usage.py")], done.stdout
    assert len([e for e in errors if e.startswith("misuse.py")]) == 3, done.stdout
