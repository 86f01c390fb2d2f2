"""Physics benchmark: JSBSim steps per second for our model bare, with the inner loops and with the guidance law too
(both run by JSBSim inside its step), and with the updraft field evaluated and set every step; updraft evaluations
per second, vectorised and one point at a time.

    python bench/physics.py
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from planner import Thermal, ThermalField  # noqa: E402
from sim.guidance import PathAhead  # noqa: E402
from sim.jsbsim_io import Airframe, InitialState  # noqa: E402
from sim.params import load_params  # noqa: E402
from sim.trim import trim_glider  # noqa: E402

STEPS = 60_000          # 500 simulated seconds at 120 Hz
AIRCRAFT = "coopsoar-uav"


def field() -> ThermalField:
    specs = [Thermal(f"t{k}", (800.0 * k, 300.0 * k), 0.0, None, "allen", 2.5, 1200.0, 1200.0) for k in range(3)]
    return ThermalField(specs, wind_mps=(2.0, 1.0), area_m2=5000.0 ** 2)


def steps_per_second(with_loops: bool, with_field: bool, with_guidance: bool = False) -> float:
    """JSBSim steps per second; ``with_loops``: the inner loops engaged (JSBSim runs them inside its step), and with
    ``with_guidance`` the guidance law too, following a straight path; ``with_field``: the state read and the
    updraft set every step."""
    airframe = Airframe(AIRCRAFT)
    trim = trim_glider(airframe, InitialState(1000.0, 12.0, 90.0))
    params = load_params(AIRCRAFT)
    if with_loops:
        airframe.engage(params.inner, trim.elevator, airframe.state().pitch_rad,
                        params.guidance if with_guidance else None)
        airframe.command(0.0, 12.0)
    if with_guidance:
        airframe.follow(PathAhead(1.0 + 0j, 0.0, 2.0, 0j, math.radians(30.0)), 12.0)
    air = field()
    dt = airframe.dt
    started = time.perf_counter()
    for step in range(STEPS):
        if with_field:
            x, y = 12.0 * step * dt, 0.0                      # the glider flies east at 12 m/s
            airframe.set_air(air.updraft_at(x, y, airframe.state().height_m))
        airframe.run()
    return STEPS / (time.perf_counter() - started)


def evaluations_per_second(n: int | None) -> float:
    """Points per second of ``updraft`` on arrays of n points, or of ``updraft_at`` (n None)."""
    air = field()
    rng = np.random.default_rng(0)
    size = n or 20_000
    x, y, z = rng.uniform(-500, 2500, size), rng.uniform(-500, 1500, size), rng.uniform(0, 1100, size)
    started = time.perf_counter()
    if n is None:
        for a, b, c in zip(x.tolist(), y.tolist(), z.tolist()):
            air.updraft_at(a, b, c)
        return size / (time.perf_counter() - started)
    repeats = max(1, 200_000 // n)
    for _ in range(repeats):
        air.updraft(x, y, z)
    return repeats * n / (time.perf_counter() - started)


def main() -> None:
    rows = [("bare run()", steps_per_second(False, False)),
            ("inner loops", steps_per_second(True, False)),
            ("inner loops + guidance law", steps_per_second(True, False, with_guidance=True)),
            ("field each step", steps_per_second(False, True)),
            ("inner loops + field", steps_per_second(True, True))]
    bare = rows[0][1]
    print(f"JSBSim {AIRCRAFT}, dt = 1/120 s, {STEPS} steps each, one run\n")
    print("| case | steps/s | x real time at 120 Hz | cost vs bare |")
    print("|---|---|---|---|")
    for name, rate in rows:
        print(f"| {name} | {rate:,.0f} | {rate / 120:,.0f} | {bare / rate:.2f}x |")
    print("\n| updraft evaluation | points/s |")
    print("|---|---|")
    print(f"| updraft_at, one point per call (the flight loop) | {evaluations_per_second(None):,.0f} |")
    for n in (1, 100, 10_000, 100_000):
        print(f"| updraft, {n:,} points per call | {evaluations_per_second(n):,.0f} |")


if __name__ == "__main__":
    main()
