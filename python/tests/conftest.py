"""Shared fixtures: the repository, the `saltus` binary built by `cargo build --release`, and
`saltus_cli` to run it the way a user does (from the repository root)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def saltus_bin() -> Path:
    path = Path(os.environ.get("SALTUS_BIN", REPO / "target" / "release" / "saltus"))
    if not path.is_file():
        pytest.fail(f"{path}: no saltus binary; build it with `cargo build --release --locked`")
    return path


@pytest.fixture()
def in_repo(monkeypatch: pytest.MonkeyPatch) -> Path:
    """Runs the test from the repository root, as the README's commands are."""
    monkeypatch.chdir(REPO)
    return REPO


@pytest.fixture()
def saltus_cli(saltus_bin: Path):
    def run(*args: str, cwd: Path = REPO, check: int | None = 0) -> subprocess.CompletedProcess[str]:
        done = subprocess.run([str(saltus_bin), *args], cwd=cwd, capture_output=True, text=True)
        if check is not None:
            assert done.returncode == check, done.stderr
        return done

    return run
