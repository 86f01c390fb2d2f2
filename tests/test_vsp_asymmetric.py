"""The exact VSP solvers on asymmetric costs (wind makes a leg and its reverse cost differently): every solver
agrees with the exhaustive reference, on random cost matrices and on scenarios planned in wind under the
physical model."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.prediction import Forecast
from planner.scenario import Environment, Glider, InterestPoint, PlannerSettings, Scenario, Thermal, wind_vector
from planner.vsp import SOLVERS
from planner.vsp.heights import HeightCosts, close_triangles, initial_heights
from planner.vsp.problem import VspProblem

EXACT = ("dp", "blgs", "blgs-lpa")


@st.composite
def asymmetric_problems(draw, max_gliders: int = 2, max_waypoints: int = 6) -> VspProblem:
    n_v, n_wp = draw(st.integers(1, max_gliders)), draw(st.integers(0, max_waypoints))
    n_ip = draw(st.integers(0, n_wp))
    seed = draw(st.integers(0, 2 ** 31 - 1))
    rng = np.random.default_rng(seed)
    dist = rng.uniform(10.0, 100.0, (n_wp, n_wp))           # i -> j and j -> i drawn apart
    np.fill_diagonal(dist, 0.0)
    delta = np.concatenate([np.zeros(n_ip), rng.uniform(0.0, 150.0, n_wp - n_ip)])
    problem = VspProblem(n_ip, delta, dist, rng.uniform(10.0, 100.0, (n_v, n_wp)),
                         rng.uniform(10.0, 100.0, (n_v, n_wp)), rng.uniform(20.0, 150.0, n_v), rng.uniform(50.0, 250.0, n_v))
    return close_triangles(problem)          # costs in wind keep the triangle inequality (planner.vsp.heights)


def _objectives(problem: VspProblem) -> dict:
    out = {}
    for name in ("exhaustive",) + EXACT:
        plan = SOLVERS[name](problem)
        plan.check(problem)
        out[name] = plan.objective()
    return out


def _agree(objectives: dict) -> None:
    reference = objectives["exhaustive"]
    for name, value in objectives.items():
        assert value[0] == reference[0], (name, objectives)
        assert math.isclose(value[1], reference[1], rel_tol=1e-9, abs_tol=1e-6) or value[1] == reference[1], \
            (name, objectives)


@settings(max_examples=150, deadline=None)
@given(asymmetric_problems())
def test_exact_solvers_agree_on_asymmetric_costs(problem):
    assert problem.n_wp < 2 or not np.allclose(problem.dist, problem.dist.T)
    _agree(_objectives(problem))


def _windy_scenario(seed: int) -> Scenario:
    rng = np.random.default_rng(seed)
    point = lambda: tuple(float(v) for v in rng.uniform(0.0, 2500.0, 2))  # noqa: E731
    gliders = tuple(Glider(f"g{i}", point(), 90.0, point(), 0.0, float(rng.uniform(120.0, 260.0)))
                    for i in range(int(rng.integers(1, 3))))
    ips = tuple(InterestPoint(f"ip{i}", point()) for i in range(int(rng.integers(1, 4))))
    thermals = tuple(Thermal(f"t{i}", point(), 0.0, float(rng.uniform(50.0, 150.0)), "allen",
                             float(rng.uniform(1.2, 3.0)), 1200.0, 1200.0) for i in range(int(rng.integers(0, 3))))
    wind = wind_vector(float(rng.uniform(0.0, 360.0)), float(rng.uniform(2.0, 6.0)))
    settings_ = PlannerSettings(glide_ratio=20.0, reserve_m=30.0, cruise_speed_mps=11.4, energy_model="physical",
                                speed_to_fly=True)
    return Scenario("windy", gliders, ips, thermals, settings_, "coopsoar-uav",
                    environment=Environment(wind, 0.0, 3.6e7))


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_exact_solvers_agree_in_wind_under_the_physical_model(seed):
    forecast = Forecast(_windy_scenario(seed))
    problem = HeightCosts(forecast, initial_heights(forecast), np.zeros(len(forecast.scenario.gliders))).problem()
    _agree(_objectives(problem))


def test_a_headwind_leg_costs_more_than_its_tailwind_reverse():
    forecast = Forecast(_windy_scenario(3))
    costs = HeightCosts(forecast, initial_heights(forecast), np.zeros(len(forecast.scenario.gliders)))
    east, west = complex(0.0, 0.0), complex(2000.0, 0.0)
    wind = complex(*forecast.air.wind)
    into, back = costs.loss(east, west, 200.0), costs.loss(west, east, 200.0)
    assert (into > back) == (wind.real < 0) and abs(into - back) > 5.0
