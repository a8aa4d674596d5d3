"""Plans across the demo crater from Python, notebook style: the DEM read with rasterio, planned
by saltus on the array, and the route and its predicted success drawn with matplotlib.

    pip install ./python rasterio matplotlib
    python examples/python_plan.py --out /tmp/saltus-example     # writes python_plan.png there

python/tests/test_docs.py runs it.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no window

import matplotlib.pyplot as plt
import numpy as np
import rasterio

import saltus

REPO = Path(__file__).resolve().parents[1]

# %% The DEM, read by GDAL: heights (rows from north to south), the cells' size, and where
# the centre of the first sample stands. Its decimals read as float64, as saltus reads them.
with rasterio.open(REPO / "assets/terrain/demo.asc", DATATYPE="Float64") as src:
    heights = src.read(1, masked=True).filled(np.nan)
    cell_size, origin = src.res, src.xy(0, 0)
    west, south, east, north = src.bounds

# %% The scenario of configs/demo.toml, planned on the array.
terrain = saltus.Terrain.from_array(heights, cell_size, origin=origin)
scenario = saltus.Scenario.from_toml(REPO / "configs/demo.toml", terrain=terrain)
plan = saltus.plan(scenario)
print(f"{plan.hop_count} hops, predicted success {plan.predicted_success:.3f}")

# %% The route over the terrain, and each hop's success probability.
hops = plan.hops
fig, (above, odds) = plt.subplots(1, 2, figsize=(11, 4), width_ratios=[2, 1])
shown = above.imshow(heights, extent=(west, east, south, north), cmap="terrain")
fig.colorbar(shown, ax=above, label="height (m)")
ends = np.vstack([hops["takeoff_3d"][:1], hops["landing_3d"]])
above.plot(ends[:, 0], ends[:, 1], "o-", color="crimson", label="take-offs and landings")
above.set(xlabel="x (m, east)", ylabel="y (m, north)", title=f"{scenario.name}: {plan.hop_count} hops")
above.legend(loc="lower right")
n = np.arange(1, plan.hop_count + 1)
odds.bar(n, hops["success_probability"], color="steelblue", label="hop")
odds.plot(n, np.cumprod(hops["success_probability"]), "k.-", label="mission so far")
odds.set(xlabel="hop", ylabel="predicted success", ylim=(0, 1.05), xticks=n)
odds.legend(loc="lower left")
fig.tight_layout()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(tempfile.mkdtemp(prefix="saltus-")))
    out = parser.parse_args().out
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "python_plan.png", dpi=100)
    print(f"wrote {out / 'python_plan.png'}")


if __name__ == "__main__":
    main()
