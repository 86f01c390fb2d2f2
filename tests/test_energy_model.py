"""The physical energy model: its parts against the physics they stand for, and its predictions against real
JSBSim flights in still air and in wind."""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import planner
from planner.aircraft import load_polar
from planner.flight_mechanics import G, turn_sink_coefficient
from planner.glide import GlidePolar, interp_float
from planner.prediction import Forecast, Track
from planner.scenario import wind_vector
from soar.cli import main

RUNS = Path(__file__).resolve().parent.parent / "runs"


def physical(name: str, wind: tuple[float, float] = (0.0, 0.0), speed_to_fly: bool = True) -> planner.Scenario:
    """A runs/ scenario under the physical model, in a wind (from compass degrees, speed)."""
    scenario = planner.load_scenario(RUNS / name)
    settings = dataclasses.replace(scenario.planner, energy_model="physical", speed_to_fly=speed_to_fly,
                                   cruise_speed_mps=load_polar(scenario.aircraft)["best_glide_speed_mps"])
    env = dataclasses.replace(scenario.environment, wind_mps=wind_vector(*wind))
    return dataclasses.replace(scenario, planner=settings, environment=env)


def test_speed_to_fly_is_faster_into_a_headwind_and_slower_downwind():
    polar = GlidePolar(load_polar("coopsoar-uav"))
    still, into, down = polar.speed_to_fly(0.0), polar.speed_to_fly(-5.0), polar.speed_to_fly(5.0)
    assert still == pytest.approx(polar.best_glide_speed_mps, abs=0.1)
    assert into > still + 1.0 and down < still


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(["coopsoar-uav", "sgs126"]), st.data())
def test_the_polars_sink_at_one_bank_in_floats_is_numpys_bit_for_bit(aircraft, data):
    """The float path (the autopilot's netto) against the polar's formula in numpy's scalars, at any speed and
    bank and at the tables' own samples (an exact hit in the interpolation). The tangent is the C library's on
    both sides: numpy's AVX-512 builds have a tangent of their own."""
    polar = GlidePolar(load_polar(aircraft))
    speed = data.draw(st.one_of(st.floats(5.0, 40.0), st.sampled_from(polar.table_speeds.tolist())))
    banks = polar.turn_banks.tolist()
    bank = data.draw(st.one_of(st.floats(-1.3, 1.3), st.sampled_from(banks + [-b for b in banks])))
    curvature = G * np.float64(math.tan(bank)) / speed ** 2
    numpy_sink = (np.interp(speed, polar.table_speeds, polar.table_sinks)
                  * (1.0 + turn_sink_coefficient(polar.polar, speed) * curvature ** 2)
                  * np.interp(np.abs(np.float64(bank)), polar.turn_banks, polar.turn_ratios))
    sink = polar.sink(speed, bank)
    assert isinstance(sink, float) and sink == numpy_sink


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(-100.0, 100.0), min_size=1, max_size=8, unique=True),
       st.lists(st.floats(-10.0, 10.0), min_size=8, max_size=8),
       st.one_of(st.floats(-150.0, 150.0), st.sampled_from([math.nan, math.inf, -math.inf])), st.booleans())
def test_interp_float_is_np_interp_bit_for_bit(xs, ys, x, on_a_sample):
    xs = sorted(xs)
    ys = ys[:len(xs)]
    x = xs[len(xs) // 2] if on_a_sample else x
    expected = float(np.interp(x, xs, ys))
    got = interp_float(x, xs, ys)
    assert got == expected or (math.isnan(got) and math.isnan(expected))


def test_a_straight_glide_in_still_air_loses_distance_over_the_polars_glide_ratio():
    forecast = Forecast(physical("checks/short_of_energy.toml"))
    forecast.air.thermals.clear()
    polar = forecast.polar
    speed = polar.best_glide_speed_mps
    _, leg = forecast.fly(Track.straight(0j, 3000 + 0j), 400.0, speed)
    assert leg.height_loss_m == pytest.approx(3000.0 * float(polar.sink(speed, 0.0)) / speed, rel=1e-9)
    assert leg.time_s == pytest.approx(3000.0 / speed)


def test_wind_makes_a_leg_and_its_reverse_cost_differently():
    scenario = physical("checks/short_of_energy.toml", wind=(90.0, 5.0))       # from the east
    forecast = Forecast(scenario)
    forecast.air.thermals.clear()
    east = lambda a, b: forecast.fly(Track.straight(a, b), 400.0, forecast.airspeed(a, b))[1]  # noqa: E731
    into, back = east(0j, 3000 + 0j), east(3000 + 0j, 0j)
    assert into.height_loss_m > 1.5 * back.height_loss_m and into.airspeed_mps > back.airspeed_mps
    assert into.time_s == pytest.approx(3000.0 / (into.airspeed_mps - 5.0), rel=1e-9)


def test_a_climb_is_capped_by_the_ceiling_and_needs_a_minimum_climb():
    scenario = physical("checks/one_thermal.toml")
    thermal = scenario.thermals[0]
    forecast = Forecast(scenario)
    full = forecast.climb(thermal.id, 150.0)
    assert full.gain_m == pytest.approx(thermal.gain_m) and full.climb_mps > 0.5
    capped = Forecast(dataclasses.replace(scenario, planner=dataclasses.replace(scenario.planner, ceiling_m=200.0)))
    assert capped.climb(thermal.id, 150.0).gain_m == pytest.approx(50.0, abs=CLIMB_TOLERANCE)
    weak = Forecast(dataclasses.replace(scenario, planner=dataclasses.replace(scenario.planner, min_climb_mps=5.0)))
    none = weak.climb(thermal.id, 150.0)
    assert none.gain_m == 0.0 and none.time_s == 0.0


CLIMB_TOLERANCE = 2.0          # the climb is integrated over height steps of this size


def test_a_thermal_drifts_downwind_so_the_climb_ends_downwind_of_where_it_began():
    scenario = physical("checks/one_thermal.toml", wind=(270.0, 4.0))          # from the west: drift east
    forecast = Forecast(scenario)
    thermal = scenario.thermals[0]
    climb = forecast.climb(thermal.id, 150.0)
    entry = forecast.centre(thermal.id, 150.0)
    assert climb.exit_at[0] - entry.real == pytest.approx(4.0 * climb.gain_m / thermal.rise_rate_mps, rel=1e-9)


def test_plan_json_carries_the_predictions_and_reads_them_back(tmp_path):
    scenario = physical("demo.toml")
    plan = planner.plan(scenario)
    path = planner.write_plan(plan, tmp_path / "plan.json")
    document = json.loads(path.read_text())
    glider = document["epp"]["gliders"][0]
    assert {"predicted_arrival_height_m", "predicted_time_s"} <= set(glider)
    assert {"predicted_height_loss_m", "airspeed_mps", "time_s"} <= set(glider["legs"][0])
    assert {"predicted_climb_mps", "predicted_gain_m", "predicted_time_s", "exit_at"} <= set(glider["thermals"][0])
    assert document["vsp"]["cost_unit"] == "height"
    assert planner.read_plan(path) == plan


def test_a_layout_that_cannot_be_flown_in_a_headwind_visits_fewer_points_or_none():
    still = planner.plan(physical("thesis/s1.toml"), vsp_only=True)
    windy = planner.plan(physical("thesis/s1.toml", wind=(0.0, 7.0)), vsp_only=True)      # across the legs
    assert len(windy.visits.unvisited) > len(still.visits.unvisited)
    with pytest.raises(planner.InfeasibleScenario, match="cannot reach the goal"):
        planner.plan(physical("thesis/s1.toml", wind=(90.0, 6.0)), vsp_only=True)     # the goals lie upwind


def test_an_upwind_goal_out_of_reach_is_infeasible(tmp_path, capsys):
    text = (RUNS / "checks" / "short_of_energy.toml").read_text().replace('energy_model = "thesis"',
                                                                       'energy_model = "physical"')
    path = tmp_path / "upwind.toml"
    path.write_text(text + "\n[environment]\nwind = { from_deg = 90.0, speed_mps = 9.0 }\n")
    assert main(["plan", str(path), "-o", str(tmp_path / "plan.json")]) == 3
    assert "cannot reach the goal" in capsys.readouterr().err


def physical_file(folder: Path, name: str, source: str, wind: tuple[float, float] | None = None,
                  w_star: float | None = None) -> Path:
    """A runs/ scenario file under the physical model at its speeds to fly, in a wind (from compass degrees,
    speed) and with every thermal's w* set, written to ``folder``."""
    import tomllib

    import tomli_w

    doc = tomllib.loads((RUNS / source).read_text())
    doc["planner"]["energy_model"] = "physical"
    doc["planner"].pop("cruise_speed_mps")
    if wind:
        doc["environment"] = {"wind": {"from_deg": wind[0], "speed_mps": wind[1]}}
    for thermal in doc["thermal"] if w_star is not None else ():
        thermal["w_star_mps"] = w_star
    path = folder / f"{name}.toml"
    path.write_text(tomli_w.dumps(doc))
    return path


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    """The demo in still air, and s1 in 4 m/s of wind from the north (across its legs), under the physical
    model, in JSBSim."""
    out = {}
    folder = tmp_path_factory.mktemp("energy")
    for name, source, wind in (("still", "demo.toml", None), ("windy", "thesis/s1.toml", (0.0, 4.0))):
        path = physical_file(folder, name, source, wind)
        assert main(["fly", str(path), "-o", str(folder / name), "--rerun", "off"]) == 0
        out[name] = json.loads((folder / name / "summary.json").read_text())
    return out


@pytest.mark.flight
@pytest.mark.parametrize("case", ["still", "windy"])
def test_predicted_arrival_heights_hold_in_the_flight(flights, case):
    """Within the stated bounds: 5 m in still air, 10 m in wind (its bound for nine gliders in ten). The plan's
    gain is the climb at a pass of the next leg's course, where the flight leaves it, so the climb ends within a
    few metres of it (a sixth of a circle's climb is ~2.5 m here)."""
    bound = 5.0 if case == "still" else 10.0
    for g in flights[case]["gliders"]:
        assert g["outcome"] == "goal"
        assert abs(g["predicted_arrival_height_m"] - g["final_height_m"]) <= bound, g["id"]
        assert all(t["left_because"] == "gain" for t in g["thermals"])
        assert all(abs(t["achieved_gain_m"] - t["planned_gain_m"]) <= 3.0 for t in g["thermals"])


@pytest.mark.flight
def test_each_leg_is_flown_at_its_planned_airspeed(flights):
    for g in flights["windy"]["gliders"]:
        assert g["airspeed_error_max_mps"] < 1.5


def strong_thermals_in_wind(name: str, wind: tuple[float, float], w_star: float) -> planner.Scenario:
    scenario = physical(name, wind)
    thermals = tuple(dataclasses.replace(t, strength_mps=w_star) for t in scenario.thermals)
    return dataclasses.replace(scenario, thermals=thermals)


def thermal_waypoints(route) -> dict:
    """Each thermal of a route: where the route reaches it, and the height its prediction meets it at."""
    ends = {leg.end_id: complex(leg.curve.control_points()[-1]) for leg in route.legs}
    return {t.id: (ends[t.id], t.entry_height_m) for t in route.prediction.thermals}


def test_a_route_reaches_each_thermal_where_its_column_is_at_the_height_it_meets_it():
    """In 6 m/s over a 3 m/s rise a column leans 2 m per metre of height; the PH routes meet the thermals lower
    than VSP's straight legs (at first 65 m lower: 130 m upwind), so the routes are planned again there."""
    from planner.planning import COLUMN_SETTLED_M

    scenario = strong_thermals_in_wind("thesis/s2.toml", (270.0, 6.0), 3.0)
    forecast = Forecast(scenario)
    plan = planner.plan(scenario)
    met = [(t, *where) for r in plan.routes.gliders for t, where in thermal_waypoints(r).items()]
    assert met
    for thermal, waypoint, height in met:
        assert abs(forecast.centre(thermal, height) - waypoint) <= COLUMN_SETTLED_M


def test_a_route_that_misses_a_column_gets_no_climb_from_it():
    """Routes planned for heights 150 m off put the thermals 300 m from their columns: no climb is credited."""
    import numpy as np

    from planner.epp import plan_routes
    from planner.vsp import SOLVERS
    from planner.vsp.heights import solve_in_height

    scenario = strong_thermals_in_wind("thesis/s2.toml", (270.0, 6.0), 3.0)
    forecast = Forecast(scenario)
    visit_plan, _, heights = solve_in_height(forecast, SOLVERS["dp"], np.zeros(len(scenario.gliders)))
    routes = plan_routes(scenario, visit_plan, forecast, {k: h + 150.0 for k, h in heights.items()})
    predictions = [forecast.predict(r, scenario.glider(r.id)) for r in routes.gliders]
    assert [t for p in predictions for t in p.thermals]
    assert all(t.gain_m == 0.0 and t.time_s == 0.0 for p in predictions for t in p.thermals)


@pytest.mark.flight
def test_in_a_strong_wind_the_glider_finds_its_thermal_and_arrives_as_predicted(tmp_path):
    """s2 in 6 m/s from the west with w* 3, in JSBSim: before the routes were planned at the heights they meet
    the thermals, g1 reached t1's waypoint 125 m downwind of the column, never found it, and landed out where 138 m
    were predicted."""
    path = physical_file(tmp_path, "s2-windy", "thesis/s2.toml", (270.0, 6.0), 3.0)
    assert main(["fly", str(path), "-o", str(tmp_path / "run"), "--rerun", "off", "--replan", "off"]) == 0
    for g in json.loads((tmp_path / "run" / "summary.json").read_text())["gliders"]:
        assert g["outcome"] == "goal"
        assert abs(g["predicted_arrival_height_m"] - g["final_height_m"]) <= 10.0, g["id"]
        assert all(t["found"] and t["left_because"] == "gain" for t in g["thermals"])
