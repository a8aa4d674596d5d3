#!/usr/bin/env python3
"""Writes a long rolling chain for timing `saltus chta` (BENCHMARKS.md), like the CHTA graph
benchmark's: vertices every metre, the slope a random walk of steps within +-4 deg clamped to
+-12 deg, the paper's Mars limits relative to the slope both ways, g = 3.711 m/s^2, start at
the first vertex and goal at the last, one point inside each segment.

Usage: tools/long_chain.py NODES OUT.json   (NODES = vertices + points inside segments)
Deterministic: the same NODES gives the same file.
"""
import json
import math
import random
import sys


def main():
    nodes, out = int(sys.argv[1]), sys.argv[2]
    segments = max(nodes, 3) // 2
    rng = random.Random(7)
    vertices, slope = [[0.0, 0.0]], 0.0
    for _ in range(segments):
        slope = max(-12.0, min(12.0, slope + rng.uniform(-4.0, 4.0)))
        x, z = vertices[-1]
        vertices.append([x + 1.0, z + math.tan(math.radians(slope))])
    limits = []
    for (x0, z0), (x1, z1) in zip(vertices, vertices[1:]):
        a = math.degrees(math.atan2(z1 - z0, x1 - x0))
        cone = lambda t, l: {"takeoff_deg": t, "max_takeoff_speed": 10.0,
                             "landing_deg": l, "max_landing_speed": 10.0}
        limits.append({"forward": cone([a + 60, a + 90], [a - 90, a - 60]),
                       "reverse": cone([a + 90, a + 120], [a - 120, a - 90])})
    chain = {"gravity": 3.711, "clearance": 0.05, "vertices": vertices, "segments": limits,
             "start": vertices[0], "goal": vertices[-1], "points_per_segment": 1}
    with open(out, "w") as f:
        json.dump(chain, f)


if __name__ == "__main__":
    main()
