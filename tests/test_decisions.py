"""The autopilot's and the replanner's decisions, flown on the point-mass airframe (sim.point_mass): when a flight
has reached its goal, how long a search goes on, which replan a glider takes and which it refuses, and what a
teammate's report changes. Each case is a whole mission through the real planner, autopilot and replanner; only
the aircraft is the point mass, so a case takes about a second. The JSBSim end-to-end flights of the same features
are in test_replanning and test_thermals_found."""
from __future__ import annotations

from dataclasses import dataclass

import pytest

import planner
from planner.air import ThermalField
from planner.planning import route_problems
from planner.scenario import parse_scenario
from sim.flight import GliderFlight, fly_plan
from sim.point_mass import start_point_mass
from sim.replanning import Replanner
from tests.test_replanning import case_missing_thermal, case_no_way_home, case_shared_lift


@dataclass
class Mission:
    flights: dict[str, GliderFlight]
    replanner: Replanner | None

    def glider(self, gid: str) -> GliderFlight:
        return self.flights[gid]

    def events(self, gid: str, kind: str) -> list[dict]:
        return [e for e in self.flights[gid].events if e["type"] == kind]


def fly(doc: dict, replan: bool = True, share: bool = True) -> Mission:
    scenario = parse_scenario(doc)
    plan = planner.plan(scenario)
    replanner = Replanner(scenario, plan, share) if replan else None
    flights = fly_plan(scenario, plan, ThermalField.actual(scenario), replanner=replanner,
                       start_airframe=start_point_mass)
    return Mission({f.id: f for f in flights}, replanner)


def one_glider(start_to_goal_m: float, altitude_m: float = 150.0, **extra) -> dict:
    doc = {"scenario": {"name": "decision"}, "planner": {"energy_model": "thesis"},
           "glider": [{"id": "g1", "start": [0.0, 0.0], "heading_deg": 90.0, "goal": [start_to_goal_m, 0.0],
                       "altitude_m": altitude_m}]}
    return doc | extra


# --- when the flight has arrived ----------------------------------------------------------------------------
@pytest.mark.parametrize("goal_m", [1.5, 25.0, 500.0])
def test_a_goal_passed_on_the_way_to_an_interest_point_is_not_the_end(goal_m):
    """start -> ip1 -> goal, the goal on the way out (or at the start): the flight visits ip1, then arrives."""
    mission = fly(one_glider(goal_m, interest_point=[{"id": "ip1", "at": [1000.0, 0.0]}]), replan=False)
    g1 = mission.glider("g1")
    assert g1.outcome == "goal"
    assert [e["id"] for e in mission.events("g1", "interest_point_passed")] == ["ip1"]
    assert mission.events("g1", "goal")[0]["t"] > mission.events("g1", "interest_point_passed")[0]["t"]


def test_a_goal_beside_a_thermal_does_not_end_the_climb():
    """start -> t1 -> ip1 -> goal with the goal 50 m beyond t1: the glider climbs its planned gain there, visits
    ip1, then arrives."""
    doc = one_glider(1050.0, interest_point=[{"id": "ip1", "at": [1000.0, 1500.0]}],
                     thermal=[{"id": "t1", "at": [1000.0, 0.0], "gain_m": 100.0, "w_star_mps": 3.0, "zi_m": 1000.0}])
    doc["planner"]["reserve_m"] = 20.0
    mission = fly(doc, replan=False)
    (visit,) = mission.glider("g1").thermals
    assert visit.reason == "gain" and visit.achieved_gain_m >= 90.0
    assert [e["id"] for e in mission.events("g1", "interest_point_passed")] == ["ip1"]
    assert mission.glider("g1").outcome == "goal"


# --- replans that are flown, and replans that are not -------------------------------------------------------
def test_a_landing_replan_never_adopts_a_route_beyond_its_limits():
    """The only thermal cannot be climbed (its top below the glider): the replan to land finds no certified route
    home and the glider flies on along its plan, towards the goal, instead of the 20 km loop the optimiser left
    (which took it 3.9 km behind its start)."""
    doc = one_glider(3000.0, thermal=[{"id": "t1", "at": [1000.0, 0.0], "gain_m": 90.0, "w_star_mps": 3.0,
                                       "zi_m": 100.0}])
    mission = fly(doc)
    for version in mission.replanner.versions[1:]:
        assert route_problems(version) == []
    g1 = mission.glider("g1")
    assert g1.outcome == "landed_out" and g1.records["x"][-1] > 1000.0 and abs(g1.records["y"][-1]) < 300.0


def test_a_missing_thermal_is_searched_for_then_the_glider_replans_to_another_and_reaches_its_goal():
    off, on = fly(case_missing_thermal(), replan=False), fly(case_missing_thermal())
    assert off.glider("g1").thermals[0].reason == "not_found" and off.glider("g1").outcome == "landed_out"
    g1 = on.glider("g1")
    assert g1.thermals[0].reason == "not_found" and g1.outcome == "goal"
    first = on.replanner.log[0]
    assert first.glider == "g1" and "t1 left not_found" in first.trigger
    assert first.after[0] == "t2" and "t1" not in first.after


def test_lift_met_by_one_glider_brings_another_home_only_when_shared():
    alone = fly(case_shared_lift(), share=False)
    assert alone.glider("g2").outcome == "landed_out"
    shared = fly(case_shared_lift())
    g2 = shared.glider("g2")
    assert not any(v.id == "t2" and v.found for v in g2.thermals)
    assert any(v.id.startswith("lift-g1") and v.found for v in g2.thermals)
    assert g2.outcome == "goal"
    assert any("report from g1" in r.trigger for r in shared.replanner.log)


@pytest.mark.parametrize("goal_m", [4400.0, 7000.0])
def test_a_glider_no_plan_brings_home_is_sent_to_its_best_landing(goal_m):
    on = fly(case_no_way_home(goal_m))
    (landing,) = on.events("g1", "landing")
    if goal_m == 4400.0:        # straight home, without ip1, it arrives below the reserve but above the ground
        assert landing["landing"] == "the goal, below the reserve"
        assert on.glider("g1").outcome == "goal" and on.glider("g1").final_height_m < 40.0
    else:                       # nothing reaches the goal: it flies on along its plan, ip1 with it, and lands
        assert landing["landing"] == "along its plan, short of the goal" and on.replanner.log == []
        assert on.glider("g1").outcome == "landed_out"
        assert [e["id"] for e in on.events("g1", "interest_point_passed")] == ["ip1"]


@pytest.mark.parametrize("replan", [False, True])
def test_a_search_stops_where_the_goal_stops_being_in_reach_with_the_reserve(replan):
    """5500 m to go from 230 m, t1 missing: the goal is in final-glide reach with the reserve when the glider
    arrives, so it searches only down to the height that glide needs, then goes home and arrives."""
    mission = fly(case_no_way_home(5500.0), replan=replan)
    (visit,) = mission.glider("g1").thermals
    assert visit.reason == "not_found" and visit.exit_height_m >= 40.0
    assert mission.glider("g1").outcome == "goal"


def test_a_thermal_that_is_the_only_way_home_is_searched_down_to_the_reserve():
    """7000 m to go: no safe landing is in reach from t1, so the search for it is not cut short: it goes on to
    its own end (the spiral's radius or time) above the reserve (40 m)."""
    for replan in (False, True):
        (visit,) = fly(case_no_way_home(7000.0), replan=replan).glider("g1").thermals
        assert visit.reason == "not_found" and visit.search_time_s > 100.0 and visit.exit_height_m > 40.0


# --- landing out -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("replan", [False, True])
def test_with_a_field_in_reach_and_the_only_thermal_missing_the_glider_lands_at_the_field(replan):
    """7000 m to go and t1 missing: neither the goal nor a thermal is in reach after the search, a field 1.5 km on
    is: the glider diverts to it and lands there (over its circle, at any height)."""
    doc = case_no_way_home(7000.0)
    doc["landing_field"] = [{"id": "farm", "at": [3000.0, -300.0]}]
    mission = fly(doc, replan=replan)
    g1 = mission.glider("g1")
    assert g1.outcome == "landed_at_field" and g1.landing_field == "farm"
    (diverted,) = mission.events("g1", "diverted")
    assert diverted["field"] == "farm" and diverted["t"] >= g1.thermals[0].exit_t
    assert abs(complex(g1.records["x"][-1], g1.records["y"][-1]) - complex(3000.0, -300.0)) < 150.0


def test_a_field_out_of_reach_is_not_flown_to():
    doc = case_no_way_home(7000.0)
    doc["landing_field"] = [{"id": "far", "at": [-6000.0, 0.0]}]
    mission = fly(doc, replan=False)
    assert mission.glider("g1").outcome == "landed_out" and mission.events("g1", "diverted") == []
