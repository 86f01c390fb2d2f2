"""The tactics in real JSBSim flights: the cases where the team used to lose gliders in air that differs from the
forecast, each flown end to end (plan, autopilot, replanner, JSBSim). The rules themselves are tested on
hand-made states in test_tactics and on the point mass in test_decisions."""
from __future__ import annotations

import math

import pytest

import planner
from planner import ThermalField
from planner.scenario import parse_scenario
from sim.flight import fly_plan
from sim.replanning import Replanner
from tests.test_replanning import case_no_way_home

pytestmark = pytest.mark.flight


def fly(doc: dict, replan: bool = True, seed: int = 0):
    scenario = parse_scenario(doc)
    plan = planner.plan(scenario)
    replanner = Replanner(scenario, plan) if replan else None
    flights = fly_plan(scenario, plan, ThermalField.actual(scenario), seed=seed, replanner=replanner)
    return {f.id: f for f in flights}, replanner


def only_way_home(direction_deg: float) -> dict:
    """The glider reaches its one thermal 60-70 m above the reserve, which a search 90 m out takes; without the
    climb the goal, 6.5 km on, is far out of reach; the thermal is 90 m from where the forecast puts it."""
    a = math.radians(direction_deg)
    return {"scenario": {"name": "only-way-home"}, "planner": {"reserve_m": 20.0},
            "glider": [{"id": "g1", "start": [0.0, 0.0], "heading_deg": 90.0, "goal": [6500.0, 0.0],
                        "altitude_m": 120.0}],
            "thermal": [{"id": "t1", "at": [900.0, 0.0], "gain_m": 300.0, "w_star_mps": 2.5, "zi_m": 1000.0,
                         "actual": {"offset_m": [90.0 * math.cos(a), 90.0 * math.sin(a)]}}]}


@pytest.mark.slow
def test_a_thermal_90_m_off_that_is_the_only_way_home_is_found_in_9_of_10_seeds():
    """With the team replanning, the old search floor (enough height to glide to the goal, 5.6 km away) made the
    glider leave at once; now no safe landing is in reach, so it searches down to the reserve, and finds it."""
    found = 0
    for seed in range(10):
        flights, _ = fly(only_way_home(37.0 * seed), seed=seed)
        (visit,) = flights["g1"].thermals
        assert visit.entry_height_m - 20.0 < 75.0
        found += visit.found and visit.achieved_gain_m >= 0.9 * visit.planned_gain_m and flights["g1"].outcome == "goal"
    assert found >= 9


def missing_thermal_lift_reported() -> dict:
    """g2's forecast thermal t2 is not there; g1 meets lift x1, missing from the forecast, 900 m from t2."""
    return {"scenario": {"name": "reported-lift"}, "planner": {"reserve_m": 20.0},
            "glider": [{"id": "g1", "start": [0.0, 0.0], "heading_deg": 90.0, "goal": [4000.0, 0.0],
                        "altitude_m": 300.0},
                       {"id": "g2", "start": [0.0, 900.0], "heading_deg": 90.0, "goal": [8000.0, 900.0],
                        "altitude_m": 300.0}],
            "thermal": [{"id": "t2", "at": [2000.0, 900.0], "gain_m": 300.0, "w_star_mps": 2.5, "zi_m": 1000.0,
                         "actual": {"exists": False}}],
            "actual_thermal": [{"id": "x1", "at": [1800.0, 0.0], "w_star_mps": 2.5, "zi_m": 1000.0}]}


def test_the_glider_whose_thermal_is_missing_takes_a_teammates_reported_lift_900_m_away():
    flights, replanner = fly(missing_thermal_lift_reported())
    g2 = flights["g2"]
    assert any(v.id.startswith("lift-g1") and v.found for v in g2.thermals)
    assert g2.outcome == "goal"


def dipping_prediction() -> dict:
    """The air sinks 0.2 m/s more than forecast: the predicted arrival falls below the reserve, but the goal
    stays in final-glide reach above the ground. A forecast thermal off the line, not there in fact, is what a
    replan would have staked the landing on."""
    return {"scenario": {"name": "dipping"}, "planner": {"reserve_m": 40.0},
            "glider": [{"id": "g1", "start": [0.0, 0.0], "heading_deg": 90.0, "goal": [3500.0, 0.0],
                        "altitude_m": 240.0}],
            "thermal": [{"id": "t1", "at": [2000.0, 1200.0], "gain_m": 200.0, "w_star_mps": 2.5, "zi_m": 1000.0,
                         "actual": {"exists": False}}],
            "environment": {"actual": {"sink_mps": 0.2}}}


def test_a_glider_whose_prediction_dips_below_the_reserve_with_the_goal_in_reach_flies_home():
    flights, replanner = fly(dipping_prediction())
    g1 = flights["g1"]
    assert any(e["type"] == "final_glide" for e in g1.events)
    assert not any(v.id == "t1" for v in g1.thermals) and replanner.log == []
    assert g1.outcome == "goal"


def test_with_a_field_in_reach_and_the_only_thermal_missing_the_glider_lands_at_the_field():
    doc = case_no_way_home(7000.0)
    doc["landing_field"] = [{"id": "farm", "at": [3000.0, -300.0]}]
    for replan in (False, True):
        flights, _ = fly(doc, replan=replan)
        assert flights["g1"].outcome == "landed_at_field" and flights["g1"].landing_field == "farm"


def test_summary_json_says_where_each_glider_landed_what_it_decided_and_why(tmp_path):
    """`soar fly` of the field case: summary.json gives the outcome, the field, each decision with its time and
    reason, and the plan's goal probability; the report lists the decisions (and marks them on its map)."""
    import json

    import tomli_w

    from soar.cli import main

    doc = case_no_way_home(7000.0)
    doc["landing_field"] = [{"id": "farm", "at": [3000.0, -300.0]}]
    path = tmp_path / "field.toml"
    path.write_text(tomli_w.dumps(doc))
    assert main(["fly", str(path), "-o", str(tmp_path / "run"), "--rerun", "off"]) == 4       # not at its goal
    (g1,) = json.loads((tmp_path / "run" / "summary.json").read_text())["gliders"]
    assert g1["outcome"] == "landed_at_field" and g1["landing_field"] == "farm"
    kinds = [d["type"] for d in g1["decisions"]]
    assert kinds.index("thermal_left") < kinds.index("diverted")
    diverted = next(d for d in g1["decisions"] if d["type"] == "diverted")
    assert "farm" in diverted["decision"] and diverted["reason"] and diverted["t_s"] > 0
    assert 0.0 < g1["goal_probability"] <= 1.0
    assert g1["separation_losses"] == 0 and g1["min_separation_m"] is None          # it flew alone
    report = (tmp_path / "run" / "report.md").read_text()
    assert "### Decisions" in report and "diverted to field farm" in report


def test_a_team_flight_reports_each_gliders_closest_teammate(s1_run):
    import json

    summary = json.loads((s1_run / "summary.json").read_text())
    g1, g2 = summary["gliders"]
    assert g1["min_separation_with"] == "g2" and g2["min_separation_with"] == "g1"
    assert g1["min_separation_m"] == g2["min_separation_m"] > 50.0
    assert summary["separation_losses"] == [] and g1["separation_losses"] == 0
    report = (s1_run / "report.md").read_text()
    assert "## Separation" in report and f"| g1 | g2 | {g1['min_separation_t_s']:.1f} |" in report
