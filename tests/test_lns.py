"""The anytime solver: the dp optimum on instances dp can solve, the exact solvers' rules, reproducible runs."""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from strategies import random_mission

from planner.vsp import SOLVERS, choose, dp, exhaustive, lns
from planner.vsp import _lns_kernel as kernel
from planner.vsp.bound import score_upper_bound
from planner.vsp.problem import ProblemTooLarge, VspProblem
from soar.cli import main

pytestmark = pytest.mark.usefixtures("lns_kernel")
#: (gliders, interest points, thermals) of the dp comparison, 10 to 18 waypoints, thermals in every one
SIZES = [(2, 6, 4), (3, 7, 4), (2, 9, 5), (3, 9, 4), (2, 11, 5), (3, 10, 4), (2, 12, 6), (2, 13, 5)]
SEEDS = range(3)
#: an iteration budget that runs well within 1 s per instance on our 2-core machine (mean 0.2 s; docs/large-missions.md)
ITERATIONS = 5000


def same_objective(plan, reference) -> bool:
    (score, cost), (ref_score, ref_cost) = plan.objective(), reference.objective()
    return score == ref_score and math.isclose(cost, ref_cost, rel_tol=1e-6)


@pytest.mark.slow
def test_finds_the_dp_optimum_on_instances_dp_solves():
    found = []
    for (n_v, n_ip, n_t), seed in [(size, seed) for size in SIZES for seed in SEEDS]:
        problem = VspProblem.from_scenario(random_mission(seed, n_v, n_ip, n_t))
        plan = lns.solve(problem, seed=seed, iterations=ITERATIONS, time_limit=math.inf)
        plan.check(problem)
        found.append(same_objective(plan, dp.solve(problem)))
    assert sum(found) >= 0.95 * len(found), found


def test_same_seed_and_iterations_reproduce():
    problem = VspProblem.from_scenario(random_mission(3, 3, 20, 8))
    runs = [lns.solve(problem, seed=5, iterations=200, time_limit=math.inf) for _ in range(2)]
    assert runs[0].sequences == runs[1].sequences
    assert runs[0].stats["stopped_by"] == "iterations" and runs[0].stats["iterations"] == 200


def test_asymmetric_costs_match_exhaustive():
    # wind-like costs: every leg i -> j differs from j -> i; the solver must read them in the flown direction
    problem = VspProblem.from_scenario(random_mission(11, 2, 4, 3))
    rng = np.random.default_rng(0)
    skew = rng.uniform(0.7, 1.3, problem.dist.shape)
    windy = dataclasses.replace(problem, dist=problem.dist * skew, score=problem.score)
    plan = lns.solve(windy, iterations=500, time_limit=math.inf)
    plan.check(windy)
    assert same_objective(plan, exhaustive.solve(windy))


def test_per_glider_thermal_gain_is_read_per_glider():
    # glider 1 gains nothing at the thermal, glider 0 does: only glider 0 can use it to reach the far point
    problem = VspProblem.from_scenario(random_mission(2, 2, 5, 3))
    per_glider = np.vstack([problem.delta, np.zeros_like(problem.delta)])
    P = lns.arrays(dataclasses.replace(problem, delta=per_glider, score=problem.score))
    assert P[5].shape == (2, problem.n_wp) and not P[5][1].any() and (P[5][0] == problem.delta).all()


def test_pool_combines_routes_met_in_different_plans():
    # two identical gliders, four points on a line; plan 1 flies (0, 1) and (2), plan 2 flies (2, 3) and (0):
    # neither visits all four, the pool's recombination (0, 1) + (2, 3) does
    xy = np.array([[1.0, 0.0], [2.0, 0.0], [1.0, 1.0], [2.0, 1.0]])
    home = np.tile(np.hypot(*xy.T), (2, 1))
    problem = VspProblem(n_ip=4, delta=np.zeros(4), dist=np.linalg.norm(xy[:, None] - xy[None], axis=-1),
                         from_start=home, to_goal=home, start_goal=np.zeros(2), energy=np.full(2, 10.0))
    P = lns.arrays(problem)
    pool = lns._RoutePool(P)
    assert pool.glider_class.tolist() == [0, 0]
    for routes in [((0, 1), (2,)), ((2, 3), (0,))]:
        plan = lns.empty_solution(problem)
        for g, route in enumerate(routes):
            for p, j in enumerate(route):
                kernel.insert(P, plan, g, p, j)
        pool.add(kernel.harvest(plan, pool.buffer, 0))
    seq, length = pool.combine(plan, time_limit=10.0)
    assert sorted(tuple(sorted(seq[g, :length[g]])) for g in range(2)) == [(0, 1), (2, 3)]


def test_bound_is_above_every_plan():
    for seed in range(4):
        problem = VspProblem.from_scenario(random_mission(seed, 2, 10, 4))
        assert score_upper_bound(problem) >= dp.solve(problem).total_score - 1e-9


def test_auto_picks_dp_for_small_and_lns_for_large_missions():
    small = VspProblem.from_scenario(random_mission(0, 2, 6, 3))
    large = VspProblem.from_scenario(random_mission(0, 4, 80, 20))
    assert choose(small)[0] == "dp" and choose(large)[0] == "lns"
    assert SOLVERS["auto"](small).stats["auto"]["chose"] == "dp"
    with pytest.raises(ProblemTooLarge, match="100 waypoints.*--solver lns"):
        dp.solve(large)


def test_plan_reports_score_and_bound(tmp_path, capsys):
    import tomli_w

    from planner.top import TopInstance, scenario_document

    points = [(0.0, 0.0, 0.0)] + [(float(i % 7), float(i // 7), float(1 + i % 3)) for i in range(1, 30)] + [(6.0, 0.0, 0.0)]
    scenario = tmp_path / "s.toml"
    scenario.write_text(tomli_w.dumps(scenario_document(TopInstance("grid", 2, 15.0, tuple(points)))))
    out = tmp_path / "plan.json"
    assert main(["plan", str(scenario), "--solver", "lns", "--iterations", "100", "--vsp-only", "-o", str(out)]) == 0
    vsp = json.loads(out.read_text())["vsp"]
    assert math.isclose(vsp["total_score"] + vsp["unvisited_score"], sum(p[2] for p in points))
    assert vsp["stats"]["score_bound"] >= vsp["total_score"] and vsp["stats"]["stopped_by"] == "iterations"
    assert main(["plan", str(scenario), "--solver", "dp", "--vsp-only", "-o", str(out)]) == 2
    assert "use --solver lns" in capsys.readouterr().err
