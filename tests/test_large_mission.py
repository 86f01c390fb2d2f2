"""Large missions end to end: 100 waypoints and 4 gliders planned by `soar plan` (VSP and EPP), planned again where
a PH route needs more range than its straight-line plan left, routes split at their thermals, and the
infeasibility explanation without dp tables."""
from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from planner.epp import RouteProblem, _windows, compass_to_complex, kappa_max, optimise_route, optimise_window
from planner.planning import explain_infeasible, plan
from planner.scenario import Glider, InterestPoint, Scenario, Thermal, load_scenario, parse_scenario
from planner.vsp.problem import VspProblem
from soar.cli import main

pytestmark = pytest.mark.usefixtures("lns_kernel")
RUNS = Path(__file__).resolve().parent.parent / "runs"
SURVEY = RUNS / "checks" / "survey-100.toml"


@pytest.mark.slow
def test_survey_of_100_waypoints_and_4_gliders_plans_completely(tmp_path):
    out = tmp_path / "plan.json"
    # the straight-line VSP plan leaves g3 144 m short of its PH route (the thesis's bookkeeping plans to the
    # last metre); planned again at the PH lengths its legs showed, every route holds its range
    assert main(["plan", str(SURVEY), "--solver", "lns", "--iterations", "2000", "-o", str(out)]) == 0
    doc = json.loads(out.read_text())
    scenario = load_scenario(SURVEY)
    assert len(scenario.gliders) == 4 and len(scenario.waypoints) == 100
    vsp, epp = doc["vsp"], doc["epp"]
    sequences = {g["id"]: g["sequence"] for g in vsp["gliders"]}
    visited = [w for seq in sequences.values() for w in seq[:-1]]
    assert len(visited) == len(set(visited))                                   # each waypoint serves one glider
    points = {p.id for p in scenario.interest_points}
    assert points == {w for w in visited if w in points} | set(vsp["unvisited"])
    assert len(points & set(visited)) >= 40                                    # a survey, not a transit
    assert {g["id"] for g in epp["gliders"]} == set(sequences) and epp["feasible"]
    for glider in epp["gliders"]:
        legs = glider["legs"]
        assert [leg["to"] for leg in legs] == sequences[glider["id"]]         # EPP flies the VSP sequence ...
        assert [leg["from"] for leg in legs] == [glider["id"]] + sequences[glider["id"]][:-1]
        assert all(leg["feasible"] and not leg["violations"] for leg in legs)  # ... under every constraint
        assert glider["feasible"] and glider["energy_feasible"]
        joined = [np.array(a["control_points"][-1]) for a in legs[:-1]], [np.array(b["control_points"][0]) for b in legs[1:]]
        thermal = [leg["to"] in {t.id for t in scenario.thermals} for leg in legs[:-1]]
        for end, start, at_thermal in zip(*joined, thermal):
            assert at_thermal or np.linalg.norm(end - start) < 1e-6             # continuous at interest points


def test_a_sequence_whose_ph_route_is_too_long_is_planned_again_at_its_ph_lengths():
    """s2 with g1 started at 136 m: the straight-line plan takes ip1, beside the start, on 2120 m of range and the
    thermal's 2000; the PH route must loop to reach ip1 and is 106 m too long. Planned again with each leg
    flown costing its PH length, g1 leaves ip1 out and its route holds its range."""
    doc = tomllib.loads((RUNS / "thesis" / "s2.toml").read_text())
    doc["glider"][0]["altitude_m"] = 136.0
    scenario = parse_scenario(doc, "s2-low")
    straight = plan(scenario, vsp_only=True)
    assert straight.visits.glider("g1").sequence == ("ip1", "t1", "goal")
    planned = plan(scenario)
    g1 = planned.route("g1")
    assert planned.visits.glider("g1").sequence == ("t1", "goal")
    assert g1.energy_feasible and g1.margin_m > 0
    assert all(r.energy_feasible for r in planned.routes.gliders)


def _chain(n_legs: int, thermals: set[int], seed: int = 1) -> RouteProblem:
    rng = np.random.default_rng(seed)
    points = [0j]
    for _ in range(n_legs):
        points.append(points[-1] + complex(rng.uniform(300.0, 700.0), rng.uniform(-600.0, 600.0)))
    smooth = tuple(j + 1 not in thermals for j in range(n_legs - 1))
    return RouteProblem(tuple(f"w{k}" for k in range(n_legs + 1)), tuple(points), smooth, compass_to_complex(90.0),
                        None, kappa_max(30.0, 12.0))


def test_long_route_splits_at_its_thermals_into_independent_parts():
    problem = _chain(10, {3, 7})
    assert _windows(problem) == [(0, 3), (3, 7), (7, 10)]
    route = optimise_route(problem, "g")
    assert route.feasible and len(route.legs) == 10
    assert [leg.end_id for leg in route.legs] == list(problem.ids[1:])
    for leg, end in zip(route.legs, problem.points[1:]):
        assert abs(complex(leg.curve.control_points()[-1]) - end) < 0.01
    whole = optimise_window(problem, "g")                      # the same programme unsplit: same optimum
    assert whole.feasible
    assert route.arc_length_m == pytest.approx(whole.arc_length_m, rel=2e-3)


def test_infeasible_large_mission_is_explained_without_dp_tables(monkeypatch):
    import planner.vsp.dp as dp

    def refuse(*args, **kwargs):
        raise AssertionError("explain_infeasible built a dp table on a large mission")

    monkeypatch.setattr(dp, "GliderTable", refuse)
    rng = np.random.default_rng(3)
    gliders = (Glider("near", (0.0, 0.0), 90.0, (3000.0, 0.0), 4000.0),
               Glider("far", (0.0, 500.0), 90.0, (9000.0, 500.0), 2000.0))          # 9 km on 2 km of range
    points = tuple(InterestPoint(f"ip{i}", tuple(rng.uniform(0.0, 3000.0, 2))) for i in range(36))
    thermals = tuple(Thermal(f"t{i}", (float(6000.0 + 200 * i), 3000.0), 500.0) for i in range(4))
    scenario = Scenario("large-infeasible", gliders, points, thermals)
    message = explain_infeasible(scenario, VspProblem.from_scenario(scenario))
    assert "far" in message and "near" not in message and "cannot reach the goal" in message
