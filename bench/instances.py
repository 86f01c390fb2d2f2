"""Seeded random mission instances for the benchmarks: gliders crossing a 4 km field west to east."""
from __future__ import annotations

import numpy as np

from planner.scenario import Glider, InterestPoint, Scenario, Thermal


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
