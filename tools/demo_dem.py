#!/usr/bin/env python3
"""Writes assets/terrain/demo.asc: a small synthetic DEM (ESRI ASCII grid) for `saltus plan`.

120 x 60 cells of 1 m: a gentle rise with a crater (raised rim, bowl about 0.2 deep per
diameter) and a few boulders. Made up, not measured; deterministic (no random numbers).
"""
import math
import pathlib

COLS, ROWS, CELL = 120, 60, 1.0
CRATER = (62.0, 30.0, 9.0)  # centre x, y and radius, m
BOULDERS = [(30.0, 28.0, 1.2, 0.8), (88.0, 33.0, 1.5, 1.0), (101.0, 29.0, 1.0, 0.6)]  # x, y, r, h


def height(x, y):
    z = 0.03 * x + 0.4 * math.sin(x / 9.0) * math.cos(y / 7.0)
    cx, cy, rad = CRATER
    r = math.hypot(x - cx, y - cy) / rad
    if r < 1.0:
        z += -0.2 * 2 * rad * (1 - r * r) * 0.5 + 0.6 * r ** 4
    else:
        z += 0.6 * math.exp(-((r - 1.0) / 0.35) ** 2)
    for bx, by, br, bh in BOULDERS:
        d = math.hypot(x - bx, y - by) / br
        if d < 1.0:
            z += bh * math.sqrt(1 - d * d)
    return z


def write_asc(name, cols, rows, cell, height):
    """Writes assets/terrain/NAME: `height(x, y)` at the centres of cols x rows cells of `cell` m
    from (0, 0), rounded to 0.1 mm."""
    lines = [f"ncols {cols}", f"nrows {rows}", "xllcorner 0.0", "yllcorner 0.0", f"cellsize {cell}", "NODATA_value -9999"]
    for r in range(rows):
        y = (rows - 1 - r) * cell + cell / 2
        lines.append(" ".join(f"{height(c * cell + cell / 2, y):.4f}" for c in range(cols)))
    out = pathlib.Path(__file__).resolve().parent.parent / "assets" / "terrain" / name
    out.write_text("\n".join(lines) + "\n")
    print(f"wrote {out}")


def main():
    write_asc("demo.asc", COLS, ROWS, CELL, height)


if __name__ == "__main__":
    main()
