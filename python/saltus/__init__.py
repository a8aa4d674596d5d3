"""saltus from Python: constrained hopping mission planning on terrain, on numpy.

Plans, replays and batches are the ``saltus`` command's own (``saltus plan --json``,
``saltus run``'s montecarlo.json, ``saltus batch``'s result lines), made by the same library
calls; this package only converts between them and Python::

    import saltus

    scenario = saltus.Scenario.from_toml("configs/mars.toml")
    plan = saltus.plan(scenario)
    print(plan.hop_count, plan.hops["takeoff_speed"])

Every error is a :class:`SaltusError` carrying the message ``saltus`` prints; no path from
start to goal is not an error (``plan.feasible`` is False). Long calls release the GIL, and
Ctrl-C interrupts them.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from typing import Any

from ._saltus import (
    BatchRun,
    InputError,
    InternalError,
    OutputError,
    Plan,
    SaltusError,
    Scenario,
    Terrain,
    __version__,
    plan,
    replay_json,
)

# The API in the order of the guide (docs/guide/python.md): inputs, the calls, their errors.
__all__ = ["Scenario", "Terrain", "Plan", "plan", "replay", "batch", "__version__"]
__all__ += ["SaltusError", "InputError", "InternalError", "OutputError"]


def replay(scenario: Scenario, *, runs: int | None = None, seed: int | None = None) -> dict[str, Any]:
    """The Monte-Carlo replay of ``saltus run`` (its ``--runs`` and ``--seed``): the content of
    montecarlo.json. ``runs`` and ``seed`` default to the scenario's, else 100 and 1."""
    result: dict[str, Any] = json.loads(replay_json(scenario, runs=runs, seed=seed))
    return result


def batch(
    manifest: str | os.PathLike[str],
    *,
    shard: tuple[int, int] | None = None,
    montecarlo: int | None = None,
) -> Iterator[dict[str, Any]]:
    """The missions of a batch manifest, each result line of ``saltus batch`` as a dict, made one
    at a time as they are taken (``shard=(i, n)``: shard i of n; ``montecarlo``: replay each
    feasible mission this many runs). The manifest is loaded, and its errors raised, here."""
    run = BatchRun(manifest, shard=shard, montecarlo=montecarlo)
    return (json.loads(line) for line in run)
