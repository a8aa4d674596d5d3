"""The guide's Python examples (docs/guide/python.md) and examples/python_plan.py, run."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from conftest import REPO

GUIDE = REPO / "docs" / "guide" / "python.md"
BLOCKS = re.findall(r"^```python\n(.*?)^```", GUIDE.read_text(), re.S | re.M)


def test_the_guide_has_python_examples():
    assert len(BLOCKS) >= 3


@pytest.mark.parametrize("block", range(len(BLOCKS)))
def test_each_python_example_of_the_guide_runs(in_repo, block, capsys):
    exec(compile(BLOCKS[block], f"{GUIDE}:block {block + 1}", "exec"), {})


def test_the_example_plots_a_plan_read_with_rasterio(tmp_path):
    done = subprocess.run([sys.executable, str(REPO / "examples" / "python_plan.py"), "--out",
                           str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    figure = tmp_path / "python_plan.png"
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert re.match(r"\d+ hops, predicted success 0\.\d{3}\n", done.stdout)
