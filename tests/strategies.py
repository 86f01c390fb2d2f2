"""Random VSP instances for property tests: 1-3 gliders in a 2 km box, ranges that make thermals matter, and
interest-point scores drawn from a few values (equal ones too, so ties in score are exercised)."""
from __future__ import annotations

from hypothesis import strategies as st

from planner.scenario import Glider, InterestPoint, Scenario, Thermal

coordinate = st.floats(0.0, 2000.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coordinate, coordinate)
score = st.sampled_from([1.0, 1.0, 2.0, 0.5, 3.25, 7.0])


@st.composite
def scenarios(draw, max_gliders: int = 3, max_waypoints: int = 8) -> Scenario:
    n_v = draw(st.integers(1, max_gliders))
    n_wp = draw(st.integers(0, max_waypoints))
    n_ip = draw(st.integers(0, n_wp))
    gliders = tuple(
        Glider(f"g{i}", draw(point), 0.0, draw(point), draw(st.floats(500.0, 5000.0)))
        for i in range(n_v))
    ips = tuple(InterestPoint(f"ip{i}", draw(point), draw(score)) for i in range(n_ip))
    thermals = tuple(Thermal(f"t{i}", draw(point), draw(st.floats(0.0, 3000.0))) for i in range(n_wp - n_ip))
    return Scenario("random", gliders, ips, thermals)


def random_mission(seed: int, n_gliders: int, n_ip: int, n_thermals: int) -> Scenario:
    """Seeded mission across a 4 km field, ranges 1.2-1.8 times the direct distance (so thermals matter), scores
    1-5."""
    import numpy as np

    rng = np.random.default_rng(seed)
    gliders = []
    for i in range(n_gliders):
        start, goal = (0.0, float(rng.uniform(0.0, 4000.0))), (4000.0, float(rng.uniform(0.0, 4000.0)))
        direct = float(np.hypot(goal[0] - start[0], goal[1] - start[1]))
        gliders.append(Glider(f"g{i}", start, 90.0, goal, direct * float(rng.uniform(1.2, 1.8))))
    ips = tuple(InterestPoint(f"ip{i}", tuple(rng.uniform(0.0, 4000.0, 2)), float(rng.integers(1, 6)))
                for i in range(n_ip))
    thermals = tuple(Thermal(f"t{i}", tuple(rng.uniform(0.0, 4000.0, 2)), float(rng.uniform(1000.0, 3000.0)))
                     for i in range(n_thermals))
    return Scenario(f"mission-{seed}", tuple(gliders), ips, thermals)
