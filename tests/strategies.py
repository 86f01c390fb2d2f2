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
