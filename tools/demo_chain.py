#!/usr/bin/env python3
"""Writes assets/chains/mars-profile.json: a synthetic 76 m Mars-like profile for `saltus chta`.

The profile (a crater rim, a boulder field, a gentle rise) is made up, not measured. Limits
follow the paper's Mars case (Section V-B, ERRATA 8): forward take-off [alpha + 60, alpha + 90]
deg, landing [alpha - 90, alpha - 60] deg, 10 m/s both, g = 3.711 m/s^2; reverse limits are
their mirror image about the segment normal. Deterministic: run it again to get the same file.
"""
import json
import math
import pathlib

# (x, z) in metres, x strictly increasing.
PROFILE = [
    (0.0, 0.0), (6.0, 0.3), (11.0, 0.2), (14.0, 1.4), (16.5, 2.1), (18.0, 1.9),
    (21.0, 0.4), (27.0, -0.6), (33.0, -0.4), (36.0, 0.5), (36.8, 1.3), (37.6, 0.6),
    (43.0, 0.8), (49.0, 1.9), (55.0, 2.6), (58.0, 2.4), (58.7, 3.2), (59.4, 2.5),
    (64.0, 3.1), (70.0, 4.0), (76.0, 4.63),
]


def limits(alpha_deg, reverse):
    if not reverse:
        takeoff = [alpha_deg + 60.0, alpha_deg + 90.0]
        landing = [alpha_deg - 90.0, alpha_deg - 60.0]
    else:
        # phi -> 180 + 2 alpha - phi, the reflection about the normal alpha + 90.
        takeoff = [alpha_deg + 90.0, alpha_deg + 120.0]
        landing = [alpha_deg - 120.0, alpha_deg - 90.0]
    return {
        "takeoff_deg": [round(a, 6) for a in takeoff],
        "max_takeoff_speed": 10.0,
        "landing_deg": [round(a, 6) for a in landing],
        "max_landing_speed": 10.0,
    }


def main():
    segments = []
    for (x0, z0), (x1, z1) in zip(PROFILE, PROFILE[1:]):
        alpha = math.degrees(math.atan2(z1 - z0, x1 - x0))
        segments.append({"forward": limits(alpha, False), "reverse": limits(alpha, True)})
    chain = {
        "gravity": 3.711,
        "clearance": 0.05,
        "vertices": [list(p) for p in PROFILE],
        "segments": segments,
        "start": list(PROFILE[0]),
        "goal": list(PROFILE[-1]),
    }
    out = pathlib.Path(__file__).resolve().parent.parent / "assets" / "chains" / "mars-profile.json"
    out.write_text(json.dumps(chain, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
