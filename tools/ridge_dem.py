#!/usr/bin/env python3
"""Writes assets/terrain/ridge.asc: a DEM (ESRI ASCII grid) whose straight line cannot be hopped.

100 x 60 cells of 2 m: gently rolling ground cut by a ridge 40 m high along x = 100 m, which
ends 35 m from the southern edge. Under the Mars rules no hop rises even 14 m, so the line
from (20, 70) to (180, 70) has no plan; a route around the ridge's southern end has one. Made
up, not measured; deterministic (no random numbers).
"""
import math
import pathlib

COLS, ROWS, CELL = 100, 60, 2.0
RIDGE_X, RIDGE_HALF_WIDTH, RIDGE_HEIGHT, RIDGE_END_Y = 100.0, 5.0, 40.0, 35.0


def height(x, y):
    z = 0.3 * math.sin(x / 11.0) * math.cos(y / 9.0) + 0.002 * x
    along = 1.0 / (1.0 + math.exp(-(y - RIDGE_END_Y) / 2.0))
    z += RIDGE_HEIGHT * along * math.exp(-(((x - RIDGE_X) / RIDGE_HALF_WIDTH) ** 2))
    return z


def main():
    lines = [f"ncols {COLS}", f"nrows {ROWS}", "xllcorner 0.0", "yllcorner 0.0", f"cellsize {CELL}", "NODATA_value -9999"]
    for r in range(ROWS):
        y = (ROWS - 1 - r) * CELL + CELL / 2
        lines.append(" ".join(f"{height(c * CELL + CELL / 2, y):.4f}" for c in range(COLS)))
    out = pathlib.Path(__file__).resolve().parent.parent / "assets" / "terrain" / "ridge.asc"
    out.write_text("\n".join(lines) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
