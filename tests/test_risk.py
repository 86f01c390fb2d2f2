"""The planner's risk: final-glide heights, fallbacks, the analytic goal probability, and the [planner] risk
settings that plan a glider again for a safer plan; all on hand-made scenarios under the thesis's bookkeeping,
whose heights can be worked out by hand (distance / glide ratio)."""
import json
import math
import tomllib

import pytest

import planner
from planner.aircraft import load_polar
from planner.glide import GlidePolar
from planner.plans import read_plan, write_plan
from planner.risk import Fallback, fallbacks, final_glide_height, goal_probability

# start (0, 0) at 100 m, reserve 30 m, glide ratio 20: 1400 m of range; the goal 3000 m east needs t1, 1000 m on
# the way, and its 100 m: 50 m on arrival at t1, 150 m after the climb, 50 m at the goal (20 m above the reserve)
ONE_THERMAL = """
[scenario]
name = "one-thermal"
[planner]
energy_model = "thesis"
glide_ratio = 20.0
reserve_m = 30.0
{planner}
[[glider]]
id = "g1"
start = [0.0, 0.0]
heading_deg = 90.0
goal = [3000.0, 0.0]
altitude_m = 100.0
[[thermal]]
id = "t1"
at = [1000.0, 0.0]
gain_m = 100.0
{thermal}
"""
FIELD = """
[[landing_field]]
id = "f1"
at = [1300.0, 200.0]
"""


def scenario_of(text: str) -> planner.Scenario:
    return planner.parse_scenario(tomllib.loads(text))


def one_thermal(thermal: str = "exists_probability = 0.85", planner_keys: str = "", extra: str = "") -> planner.Scenario:
    return scenario_of(ONE_THERMAL.format(thermal=thermal, planner=planner_keys) + extra)


# --- final glide -------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def polar() -> GlidePolar:
    return GlidePolar(load_polar("coopsoar-uav"))


@pytest.fixture(scope="module")
def table_point(polar) -> tuple[float, float]:
    """An airspeed of the polar's straight table and its measured sink (no interpolation between rows)."""
    return float(polar.table_speeds[4]), float(polar.table_sinks[4])


@pytest.mark.parametrize("wind, ground_speed", [
    (0j, lambda v: v),                                   # still air
    (-4 + 0j, lambda v: v - 4.0),                        # headwind: the glide east meets air moving west
    (4 + 0j, lambda v: v + 4.0),                         # tailwind
    (4j, lambda v: math.sqrt(v * v - 16.0)),             # crosswind: the glider crabs, sqrt(V^2 - c^2) along
    (3 + 4j, lambda v: 3.0 + math.sqrt(v * v - 16.0)),   # both
])
def test_final_glide_height_is_distance_times_sink_over_ground_speed(polar, table_point, wind, ground_speed):
    speed, sink = table_point
    needed = final_glide_height(polar, 100 + 50j, 1100 + 50j, wind, speed)
    assert needed == pytest.approx(1000.0 * sink / ground_speed(speed), rel=1e-12)


def test_final_glide_height_is_infinite_when_the_wind_beats_the_glider(polar, table_point):
    speed, _ = table_point
    assert final_glide_height(polar, 0j, 1000 + 0j, -(speed + 1.0) + 0j, speed) == math.inf     # headwind
    assert final_glide_height(polar, 0j, 1000 + 0j, complex(0, speed), speed) == math.inf         # crosswind
    assert final_glide_height(polar, 0j, 1000 + 0j, complex(-speed + 0.5, 0), speed) > 0.0        # just makes it
    assert final_glide_height(polar, 5 + 5j, 5 + 5j, 10 + 0j, speed) == 0.0                       # already there


# --- fallbacks -------------------------------------------------------------------------------------------
def test_fallbacks_take_the_best_landing_in_reach_from_the_height_before_the_climb():
    scenario = one_thermal(extra=FIELD)
    plan = planner.plan(scenario)
    start, at_t1, at_goal = fallbacks(scenario, plan)["g1"]
    # start, 100 m: the goal needs 150 m (out of reach), f1 at |1300 + 200j| = 1315.3 m needs 65.8 m
    assert start == Fallback("f1", pytest.approx(100.0 - 30.0 - math.hypot(1300.0, 200.0) / 20.0, abs=1e-6))
    # t1 on arrival, 50 m (before its climb): f1 at |300 + 200j| = 360.6 m needs 18.0 m
    assert at_t1 == Fallback("f1", pytest.approx(50.0 - 30.0 - math.hypot(300.0, 200.0) / 20.0, abs=1e-6))
    assert at_goal == Fallback("goal", pytest.approx(20.0, abs=1e-6))
    assert all(f.in_reach for f in (start, at_t1, at_goal))


def test_without_a_field_the_fallback_says_none_is_in_reach():
    scenario = one_thermal()
    start, at_t1, at_goal = fallbacks(scenario, planner.plan(scenario))["g1"]
    assert start == Fallback("goal", pytest.approx(100.0 - 30.0 - 3000.0 / 20.0, abs=1e-6)) and not start.in_reach
    assert at_t1 == Fallback("goal", pytest.approx(50.0 - 30.0 - 2000.0 / 20.0, abs=1e-6)) and not at_t1.in_reach
    assert at_goal.in_reach


# --- goal probability ------------------------------------------------------------------------------------
def test_a_route_needing_one_thermal_has_its_existence_probability():
    scenario = one_thermal()
    plan = planner.plan(scenario)
    assert goal_probability(scenario, plan, "g1") == pytest.approx(0.85, abs=1e-12)
    assert plan.risk.glider("g1").goal_probability == pytest.approx(0.85, abs=1e-12)
    assert goal_probability(scenario, plan, "g1", confirmed={"t1"}) == 1.0


def test_a_field_in_reach_is_a_safe_landing_not_the_goal():
    scenario = one_thermal(extra=FIELD)
    assert goal_probability(scenario, planner.plan(scenario), "g1") == pytest.approx(0.85, abs=1e-12)


def test_position_and_strength_uncertainty_multiply_in():
    """t1 needs 80 % of its gain (slack 20 m of 100); position sd 160 m, the aircraft's search radius: found with
    1 - e^-1; strength sd 0.2: at least 0.8 with Phi(1) = 0.8413."""
    scenario = one_thermal("exists_probability = 0.85\nposition_sigma_m = 160.0\nstrength_sigma = 0.2")
    expected = 0.85 * (1.0 - math.exp(-1.0)) * 0.5 * math.erfc(-1.0 / math.sqrt(2.0))
    assert goal_probability(scenario, planner.plan(scenario), "g1") == pytest.approx(expected, rel=1e-9)


def test_a_thermal_the_route_does_not_need_does_not_count():
    text = ONE_THERMAL.format(thermal="exists_probability = 0.5", planner="").replace("altitude_m = 100.0",
                                                                                      "altitude_m = 190.0")
    text = text.replace('[[thermal]]', '[[interest_point]]\nid = "ip1"\nat = [1000.0, 300.0]\n[[thermal]]', 1)
    scenario = scenario_of(text)
    plan = planner.plan(scenario)
    assert "t1" not in plan.visits.glider("g1").sequence          # 190 m reach the goal without it
    assert goal_probability(scenario, plan, "g1") == 1.0


# --- [planner] risk settings -----------------------------------------------------------------------------
# start (0, 0) at 130 m: 2000 m of range; the goal 1800 m east is in reach straight, but not by way of ip1
# (2546 m), which needs t1 (exists with probability 0.5)
DETOUR = """
[scenario]
name = "detour"
[planner]
energy_model = "thesis"
glide_ratio = 20.0
reserve_m = 30.0
{planner}
[[glider]]
id = "g1"
start = [0.0, 0.0]
heading_deg = 90.0
goal = [1800.0, 0.0]
altitude_m = {altitude}
[[interest_point]]
id = "ip1"
at = [900.0, 900.0]
[[thermal]]
id = "t1"
at = [900.0, 500.0]
gain_m = 100.0
exists_probability = 0.5
"""


def detour(planner_keys: str = "", altitude: float = 130.0) -> planner.Scenario:
    return scenario_of(DETOUR.format(planner=planner_keys, altitude=altitude))


def test_points_plans_the_interest_point_at_its_risk():
    plan = planner.plan(detour())
    assert plan.visits.glider("g1").sequence == ("t1", "ip1", "goal")
    assert plan.risk.glider("g1").goal_probability == pytest.approx(0.5)
    assert plan.risk.mode == "points" and plan.risk.unmet == ()


def test_min_goal_probability_drops_the_interest_point_that_needs_the_thermal():
    plan = planner.plan(detour("min_goal_probability = 0.9"))
    assert plan.visits.glider("g1").sequence == ("goal",)
    assert plan.visits.unvisited == ("ip1",) and plan.visits.total_score == 0.0
    assert plan.risk.glider("g1").goal_probability == 1.0 and plan.risk.unmet == ()
    assert plan.route("g1").legs[-1].end_id == "goal" and len(plan.route("g1").legs) == 1


def test_risk_safe_takes_the_plan_of_highest_goal_probability():
    plan = planner.plan(detour('risk = "safe"'))
    assert plan.visits.glider("g1").sequence == ("goal",) and plan.risk.glider("g1").goal_probability == 1.0
    certain = planner.plan(scenario_of(DETOUR.format(planner='risk = "safe"', altitude=130.0)
                                       .replace("exists_probability = 0.5", "")))
    assert certain.visits.glider("g1").sequence == ("t1", "ip1", "goal")     # nothing to gain by dropping it


def test_no_plan_meeting_the_probability_is_a_result_that_says_so(tmp_path):
    """At 85 m even the straight glide needs t1: no plan reaches 0.9, and the plan says so."""
    plan = planner.plan(detour("min_goal_probability = 0.9", altitude=85.0))
    assert plan.risk.unmet == ("g1",) and plan.risk.glider("g1").goal_probability == pytest.approx(0.5)
    assert any("no plan of g1 reaches min_goal_probability 0.9" in line for line in planner.summary_lines(plan))
    document = json.loads(write_plan(plan, tmp_path / "plan.json").read_text())
    assert document["risk"] == {"mode": "points", "min_goal_probability": 0.9, "met": False, "unmet": ["g1"]}


def test_bad_risk_settings_are_one_line_errors():
    with pytest.raises(planner.ScenarioError, match="planner.risk = 'bold'.*one of points, safe"):
        detour('risk = "bold"')
    with pytest.raises(planner.ScenarioError, match=r"planner.min_goal_probability = 0.0: must be within \(0, 1\]"):
        detour("min_goal_probability = 0.0")


# --- plan.json -------------------------------------------------------------------------------------------
def test_plan_json_carries_the_risk_and_reads_it_back(tmp_path):
    scenario = one_thermal(extra=FIELD)
    plan = planner.plan(scenario)
    path = write_plan(plan, tmp_path / "plan.json")
    assert read_plan(path, scenario) == plan
    route = json.loads(path.read_text())["epp"]["gliders"][0]
    assert route["goal_probability"] == pytest.approx(0.85)
    assert route["start_fallback"]["id"] == "f1"
    assert [leg["fallback"]["id"] for leg in route["legs"]] == ["f1", "goal"]
    assert route["legs"][-1]["fallback"]["margin_m"] == pytest.approx(20.0, abs=1e-6)
