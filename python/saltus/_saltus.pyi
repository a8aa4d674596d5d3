# Stubs of the native module saltus._saltus (python/src/*.rs), checked by
# python/tests/test_stubs.py with mypy's stubtest and a strict mypy run.
import os
from typing import Any, Final, Literal, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "__version__",
    "BatchRun",
    "InputError",
    "InternalError",
    "OutputError",
    "Plan",
    "SaltusError",
    "Scenario",
    "Terrain",
    "plan",
    "replay_json",
]
__version__: Final[str]

class SaltusError(Exception):
    """Every error saltus raises; its message is what the `saltus` command prints."""

class InputError(SaltusError):
    """The input is invalid: a scenario, a terrain file, an array, an option (the CLI's exit 2)."""

class InternalError(SaltusError):
    """saltus broke its own promise: a bug to report (the CLI's exit 3)."""

class OutputError(SaltusError):
    """An output could not be written (the CLI's exit 4)."""

@final
class Terrain:
    @staticmethod
    def open(
        path: str | os.PathLike[str],
        *,
        cell_size: float | None = None,
        z_scale: float | None = None,
        z_offset: float | None = None,
    ) -> Terrain: ...
    @staticmethod
    def from_array(
        heights: npt.ArrayLike,
        cell_size: float | tuple[float, float],
        origin: tuple[float, float] = ...,  # (0.0, 0.0)
    ) -> Terrain: ...
    @property
    def heights(self) -> npt.NDArray[np.float64]: ...
    @property
    def shape(self) -> tuple[int, int]: ...
    @property
    def transform(self) -> tuple[float, float, float, float, float, float]: ...
    @property
    def origin(self) -> tuple[float, float]: ...
    @property
    def cell_size(self) -> tuple[float, float]: ...
    @property
    def frame(self) -> Literal["projected", "geographic"]: ...
    @property
    def radius_m(self) -> float | None: ...
    @property
    def path(self) -> str | None: ...

@final
class Scenario:
    @staticmethod
    def from_toml(path: str | os.PathLike[str], **overrides: Any) -> Scenario: ...
    @property
    def name(self) -> str: ...
    @property
    def terrain(self) -> str: ...
    @property
    def start(self) -> tuple[float, float, float]: ...
    @property
    def goal(self) -> tuple[float, float, float]: ...
    @property
    def routing(self) -> Literal["line", "waypoints"]: ...
    @property
    def objective(self) -> Literal["fewest_hops", "safest", "min_success"]: ...
    @property
    def min_success(self) -> float | None: ...

@final
class Plan:
    @property
    def feasible(self) -> bool: ...
    @property
    def hop_count(self) -> int: ...
    @property
    def predicted_success(self) -> float | None: ...
    @property
    def reason(self) -> str | None: ...
    @property
    def routing(self) -> Literal["line", "waypoints"]: ...
    @property
    def hops(self) -> dict[str, npt.NDArray[Any]]: ...
    def to_json(self) -> str: ...

@final
class BatchRun:
    def __new__(
        cls,
        manifest: str | os.PathLike[str],
        *,
        shard: tuple[int, int] | None = None,
        montecarlo: int | None = None,
    ) -> BatchRun: ...
    def __iter__(self) -> BatchRun: ...
    def __next__(self) -> str: ...
    def __len__(self) -> int: ...

def plan(
    scenario: Scenario,
    *,
    routing: Literal["line", "waypoints"] | None = None,
    objective: Literal["fewest_hops", "safest"] | float | None = None,
) -> Plan: ...
def replay_json(scenario: Scenario, *, runs: int | None = None, seed: int | None = None) -> str: ...
