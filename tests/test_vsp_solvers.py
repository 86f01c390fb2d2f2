"""Every exact VSP solver agrees with the exhaustive reference, and every route it reports is feasible."""
from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from strategies import scenarios

from planner.scenario import Glider, InterestPoint, Scenario, Thermal
from planner.vsp import SOLVERS
from planner.vsp.problem import VspProblem

pytestmark = pytest.mark.usefixtures("lns_kernel")        # its solvers include lns
FAST = ["blgs", "dp"]


def assert_same_objective(plan, reference):
    assert plan.feasible == reference.feasible
    if plan.feasible:
        score, total = plan.objective()
        ref_score, ref_total = reference.objective()
        assert score == ref_score
        assert math.isclose(plan.total_score, reference.total_score)
        assert math.isclose(total, ref_total, rel_tol=1e-6, abs_tol=1e-9)


def check_against_exhaustive(scenario, solvers):
    problem = VspProblem.from_scenario(scenario)
    reference = SOLVERS["exhaustive"](problem)
    reference.check(problem)
    for name in solvers:
        plan = SOLVERS[name](problem)
        plan.check(problem)
        assert_same_objective(plan, reference)


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(max_gliders=3, max_waypoints=8))
def test_blgs_and_dp_match_exhaustive(scenario):
    check_against_exhaustive(scenario, FAST)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(max_gliders=3, max_waypoints=6))
def test_lpa_matches_exhaustive(scenario):
    check_against_exhaustive(scenario, ["blgs-lpa"])


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(max_gliders=2, max_waypoints=8))
def test_lpa_matches_exhaustive_on_eight_waypoints(scenario):
    check_against_exhaustive(scenario, ["blgs-lpa"])


def _corridor(energy: float) -> Scenario:
    """One glider, goal 3 km away, one interest point 1 km off the track, a thermal near the start."""
    return Scenario("corridor", (Glider("g1", (0.0, 0.0), 90.0, (3000.0, 0.0), energy),),
                    (InterestPoint("ip1", (1500.0, 1000.0)),), (Thermal("t1", (300.0, 0.0), 1500.0),))


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_thermal_needed_to_reach_goal_is_used(name):
    # 3 km to go with 2.5 km of range: only the thermal makes the goal reachable.
    problem = VspProblem.from_scenario(_corridor(2500.0))
    plan = SOLVERS[name](problem)
    plan.check(problem)
    assert 1 in plan.sequences[0]


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_unreachable_goal_is_an_infeasible_result(name):
    problem = VspProblem.from_scenario(_corridor(200.0))
    assert not SOLVERS[name](problem).feasible


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_two_gliders_cannot_share_one_thermal(name):
    gliders = tuple(Glider(f"g{i}", (0.0, 100.0 * i), 90.0, (3000.0, 100.0 * i), 2500.0) for i in range(2))
    scenario = Scenario("share", gliders, (), (Thermal("t1", (300.0, 50.0), 1500.0),))
    assert not SOLVERS[name](VspProblem.from_scenario(scenario)).feasible


def test_stats_count_expansions():
    problem = VspProblem.from_scenario(_corridor(4000.0))
    for name in ("blgs", "blgs-lpa"):
        stats = SOLVERS[name](problem).stats
        assert stats["upper_expanded"] >= 1 and stats["lower_expanded"] >= 1


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_higher_score_beats_more_points(name):
    # Range for either the two near points (score 1 each) or the far one (score 3), not all three.
    gliders = (Glider("g1", (0.0, 0.0), 90.0, (2000.0, 0.0), 2900.0),)
    ips = (InterestPoint("near1", (700.0, 300.0)), InterestPoint("near2", (1300.0, 300.0)),
           InterestPoint("far", (1000.0, -1000.0), 3.0))
    problem = VspProblem.from_scenario(Scenario("weights", gliders, ips, ()))
    plan = SOLVERS[name](problem)
    plan.check(problem)
    assert plan.sequences == ((2,),) and plan.total_score == 3.0 and plan.unvisited_score == 2.0


def test_score_must_be_positive_and_finite():
    from planner.scenario import ScenarioError, parse_scenario

    doc = {"scenario": {"name": "s"}, "glider": [{"id": "g", "start": [0, 0], "heading_deg": 0, "goal": [1, 0],
                                                  "energy_m": 10.0}]}
    for bad in (0.0, -1.0, float("inf")):
        with pytest.raises(ScenarioError, match="score"):
            parse_scenario(doc | {"interest_point": [{"id": "p", "at": [0, 1], "score": bad}]})
    assert parse_scenario(doc | {"interest_point": [{"id": "p", "at": [0, 1]}]}).interest_points[0].score == 1.0
