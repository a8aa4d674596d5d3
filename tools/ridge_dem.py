#!/usr/bin/env python3
"""Writes assets/terrain/ridge.asc: a DEM (ESRI ASCII grid) whose straight line cannot be hopped.

100 x 60 cells of 2 m: gently rolling ground cut by a ridge 40 m high along x = 100 m, which
ends 35 m from the southern edge. Under the Mars rules no hop rises even 14 m, so the line
from (20, 70) to (180, 70) has no plan; a route around the ridge's southern end has one. Made
up, not measured; deterministic (no random numbers).
"""
import math

from demo_dem import write_asc

COLS, ROWS, CELL = 100, 60, 2.0
RIDGE_X, RIDGE_HALF_WIDTH, RIDGE_HEIGHT, RIDGE_END_Y = 100.0, 5.0, 40.0, 35.0


def height(x, y):
    z = 0.3 * math.sin(x / 11.0) * math.cos(y / 9.0) + 0.002 * x
    along = 1.0 / (1.0 + math.exp(-(y - RIDGE_END_Y) / 2.0))
    z += RIDGE_HEIGHT * along * math.exp(-(((x - RIDGE_X) / RIDGE_HALF_WIDTH) ** 2))
    return z


def main():
    write_asc("ridge.asc", COLS, ROWS, CELL, height)


if __name__ == "__main__":
    main()
