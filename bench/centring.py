"""Thermal centring benchmark: one glider, one Allen thermal (w* 2.5 m/s, zi 1000 m, planned gain 150 m), the
actual thermal moved 0-90 m from its forecast place, in still air and in wind; each flown in JSBSim with seeded
sensor noise. Prints gain achieved against planned, search time, the EKF's final centre error against the actual
centre at the exit height, the mean climb once found, and why the thermal was left.

    python bench/centring.py [--seeds N]
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import planner  # noqa: E402
from planner import ThermalField, parse_scenario  # noqa: E402
from sim.flight import fly_plan  # noqa: E402

OFFSETS_M = (0.0, 30.0, 60.0, 90.0)
WINDS = ((0.0, 0.0), (4.0, 270.0), (4.0, 0.0))          # (speed m/s, from deg)
DIRECTIONS_DEG = (0.0, 135.0, 250.0)                   # of the actual centre from the forecast one


def scenario(offset_m: float, direction_deg: float, wind: tuple[float, float]):
    a = math.radians(direction_deg)
    doc = {"scenario": {"name": "centring"}, "planner": {"reserve_m": 20.0},
           "glider": [{"id": "g1", "start": [0.0, 0.0], "heading_deg": 90.0, "goal": [3000.0, 0.0],
                       "altitude_m": 250.0}],
           "thermal": [{"id": "t1", "at": [900.0, 0.0], "gain_m": 150.0, "w_star_mps": 2.5, "zi_m": 1000.0,
                        "actual": {"offset_m": [offset_m * math.cos(a), offset_m * math.sin(a)]}}]}
    if wind[0]:
        doc["environment"] = {"wind": {"from_deg": wind[1], "speed_mps": wind[0]}}
    return parse_scenario(doc)


def fly(offset_m: float, direction_deg: float, wind: tuple[float, float], seed: int) -> dict:
    s = scenario(offset_m, direction_deg, wind)
    (flight,) = fly_plan(s, planner.plan(s), seed=seed)
    (v,) = flight.thermals
    actual = ThermalField.actual(s).centre_at("t1", v.exit_height_m)
    return {"gain": v.achieved_gain_m / v.planned_gain_m, "search": v.search_time_s, "climb": v.climb_mps,
            "error": abs(v.estimate.centre - actual) if v.estimate else math.nan, "reason": v.reason,
            "goal": flight.outcome == "goal"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=1)
    args = parser.parse_args()
    print(f"one Allen thermal, w* 2.5 m/s, planned gain 150 m; {len(DIRECTIONS_DEG)} directions x {args.seeds} "
          "seed(s) per row\n")
    print("| wind | offset m | gain achieved / planned (min, mean) | search s (max) | centre error m (max) | "
          "climb m/s (mean) | left because | at goal |")
    print("|---|---|---|---|---|---|---|---|")
    for wind in WINDS:
        for offset in OFFSETS_M:
            runs = [fly(offset, d, wind, seed) for d in DIRECTIONS_DEG for seed in range(args.seeds)]
            gains = [r["gain"] for r in runs]
            reasons = sorted({r["reason"] for r in runs})
            label = f"{wind[0]:.0f} m/s from {wind[1]:.0f}" if wind[0] else "still"
            print(f"| {label} | {offset:.0f} | {min(gains):.1%}, {sum(gains) / len(gains):.1%} | "
                  f"{max(r['search'] for r in runs):.0f} | {max(r['error'] for r in runs):.1f} | "
                  f"{sum(r['climb'] for r in runs) / len(runs):.2f} | {', '.join(reasons)} | "
                  f"{sum(r['goal'] for r in runs)}/{len(runs)} |")


if __name__ == "__main__":
    main()
