"""Seeded random mission instances for the benchmarks: gliders crossing a 4 km field west to east."""
from __future__ import annotations

import numpy as np

from planner import Glider, InterestPoint, Scenario, Thermal


def random_mission(seed: int, n_gliders: int, n_ip: int, n_thermals: int) -> Scenario:
    rng = np.random.default_rng(seed)
    gliders = []
    for i in range(n_gliders):
        start = (0.0, float(rng.uniform(0.0, 4000.0)))
        goal = (4000.0, float(rng.uniform(0.0, 4000.0)))
        direct = float(np.hypot(goal[0] - start[0], goal[1] - start[1]))
        gliders.append(Glider(f"g{i + 1}", start, 90.0, goal, direct * float(rng.uniform(1.2, 1.8))))
    ips = [InterestPoint(f"ip{i + 1}", tuple(rng.uniform(0.0, 4000.0, 2))) for i in range(n_ip)]
    thermals = [Thermal(f"t{i + 1}", tuple(rng.uniform(0.0, 4000.0, 2)), float(rng.uniform(1000.0, 3000.0)))
                for i in range(n_thermals)]
    return Scenario(f"random-{seed}", tuple(gliders), tuple(ips), tuple(thermals))


def survey_document(seed: int = 0, n_gliders: int = 4, n_ip: int = 80, n_thermals: int = 20) -> dict:
    """A large survey mission as a scenario document (for ``tomli_w``): gliders crossing a 9 km x 6 km field west to
    east in parallel lanes, interest points and thermals (w* 1.5-3 m/s) scattered over the field, start heights that
    reach the goal with room to spare but not for every point (so thermals matter). ``runs/checks/survey-100.toml``
    is ``survey_document(0)``."""
    rng = np.random.default_rng(seed)
    lanes = np.linspace(750.0, 5250.0, n_gliders)
    gliders = [{"id": f"g{i + 1}", "start": [0.0, float(y)], "heading_deg": 90.0, "goal": [9000.0, float(y)],
                "altitude_m": 450.0} for i, y in enumerate(lanes)]
    points = [{"id": f"ip{i + 1}", "at": [float(v) for v in rng.uniform([500.0, 0.0], [8500.0, 6000.0])]}
              for i in range(n_ip)]
    thermals = [{"id": f"t{i + 1}", "at": [float(v) for v in rng.uniform([1000.0, 0.0], [8000.0, 6000.0])],
                 "gain_m": float(rng.uniform(150.0, 300.0)), "model": "allen",
                 "w_star_mps": float(rng.uniform(1.5, 3.0))} for i in range(n_thermals)]
    return {"scenario": {"name": f"survey-{n_ip + n_thermals}"}, "planner": {"energy_model": "thesis"},
            "glider": gliders, "interest_point": points,
            "thermal": thermals}
