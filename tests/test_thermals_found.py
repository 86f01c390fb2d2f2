"""Thermals as the glider finds them: forecast against actual air, seeded sensors, the centring EKF,
the search for a missing thermal, and what the summary, the recordings and the report say of it. The flights are
real JSBSim flights; the EKF also meets synthetic readings with a known answer."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

import planner
from planner.air import ThermalField
from planner.scenario import ScenarioError, parse_scenario
from sim.centring import ThermalEKF, ThermalEstimate
from sim.flight import fly_plan
from sim.params import load_params
from soar.cli import main

CENTRING = load_params("coopsoar-uav").centring
THERMAL_AT = (900.0, 0.0)


def document(actual: dict | None = None, goal_x: float = 3000.0, wind: tuple | None = None, gain: float = 150.0,
             **thermal) -> dict:
    """One glider, one Allen thermal (w* 2.5 m/s, zi 1000 m) on its way, the goal beyond it."""
    t = {"id": "t1", "at": list(THERMAL_AT), "gain_m": gain, "w_star_mps": 2.5, "zi_m": 1000.0, **thermal}
    if actual is not None:
        t["actual"] = actual
    doc = {"scenario": {"name": "found"}, "planner": {"reserve_m": 20.0},
           "glider": [{"id": "g1", "start": [0.0, 0.0], "heading_deg": 90.0, "goal": [goal_x, 0.0], "altitude_m": 250.0}],
           "thermal": [t]}
    if wind:
        doc["environment"] = {"wind": {"from_deg": wind[0], "speed_mps": wind[1]}}
    return doc


def fly_one(doc: dict, seed: int = 0):
    scenario = parse_scenario(doc)
    plan = planner.plan(scenario)
    assert [w for w in plan.visits.gliders[0].sequence] == ["t1", "goal"]
    (flight,) = fly_plan(scenario, plan, seed=seed)
    return scenario, plan, flight


# --- the EKF on synthetic readings -----------------------------------------------------------------------
def gaussian(w: float, r: float, centre: complex, at: complex) -> float:
    return w * math.exp(-abs(at - centre) ** 2 / r ** 2)


def fly_circles(ekf: ThermalEKF, truth: tuple, readings: int, noise: float, radius: float = 25.0,
                recentre_every: int = 90, seed: int = 0) -> None:
    """Feed the EKF readings taken on a circle around its own estimate, re-centred once a circle, as the glider
    flies it (10 readings a second, a circle in 9 s)."""
    rng = np.random.default_rng(seed)
    centre = ekf.estimate.centre
    for k in range(readings):
        at = centre + radius * complex(math.cos(2 * math.pi * k / recentre_every), math.sin(2 * math.pi * k / recentre_every))
        ekf.predict(0j, 0.1)
        ekf.update(at, gaussian(*truth, at) + noise * rng.standard_normal())
        if k % recentre_every == recentre_every - 1:
            centre = ekf.estimate.centre


@pytest.mark.parametrize("seed", range(5))
def test_the_ekf_finds_a_gaussian_thermal_from_noisy_readings_on_a_circle(seed):
    truth = (3.0, 45.0, complex(25.0, -15.0))
    ekf = ThermalEKF(CENTRING, ThermalEstimate(2.0, 40.0, 0j))
    fly_circles(ekf, truth, 1200, 0.15, seed=seed)
    estimate = ekf.estimate
    assert abs(estimate.centre - truth[2]) < 4.0
    assert abs(estimate.strength_mps - truth[0]) < 0.4


def test_the_ekf_moves_its_centre_by_the_drift_it_is_given():
    ekf = ThermalEKF(CENTRING, ThermalEstimate(2.0, 40.0, complex(10.0, 10.0)))
    for _ in range(50):
        ekf.predict(complex(1.5, -0.5), 0.1)
    assert abs(ekf.estimate.centre - complex(17.5, 7.5)) < 1e-9
    assert ekf.covariance[2, 2] > CENTRING.initial_centre_sd_m ** 2          # and grows less sure of it


def matrix_update(x: np.ndarray, P: np.ndarray, position: complex, netto: float, noise: float, min_radius: float):
    """The EKF's update in its textbook matrix form (the reference for the written-out floats)."""
    w, r, cx, cy = x
    d = np.array([cx - position.real, cy - position.imag])
    e = math.exp(-(d @ d) / r ** 2)
    h = np.array([e, 2 * w * (d @ d) / r ** 3 * e, *(-2 * w * d / r ** 2 * e)])
    gain = P @ h / (h @ P @ h + noise ** 2)
    x = x + gain * (netto - w * e)
    P = P - np.outer(gain, P @ h)
    return np.array([max(x[0], 0.0), max(x[1], min_radius), x[2], x[3]]), 0.5 * (P + P.T)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.5, 5.0), st.floats(20.0, 120.0), st.complex_numbers(max_magnitude=150.0),
       st.complex_numbers(max_magnitude=150.0), st.floats(-2.0, 6.0), st.integers(0, 30))
def test_the_ekf_written_out_in_floats_is_the_matrix_kalman_update(w, r, centre, at, netto, earlier):
    ekf = ThermalEKF(CENTRING, ThermalEstimate(w, r, centre))
    rng = np.random.default_rng(earlier)
    for k in range(earlier):                 # a covariance with off-diagonal terms, from earlier readings
        ekf.predict(complex(0.3, -0.2), 0.1)
        ekf.update(centre + 30.0 * complex(math.cos(0.4 * k), math.sin(0.4 * k)), 2.0 + rng.standard_normal())
    x, P = np.array(ekf.x), ekf.covariance
    ekf.update(at, netto)
    x_ref, P_ref = matrix_update(x, P, at, netto, CENTRING.measurement_noise_mps, CENTRING.min_radius_m)
    assert np.allclose(ekf.x, x_ref, rtol=1e-9, atol=1e-9)
    assert np.allclose(ekf.covariance, P_ref, rtol=1e-9, atol=1e-9 * np.abs(P_ref).max())
    assert np.array_equal(ekf.covariance, ekf.covariance.T)


def test_the_ekf_keeps_the_radius_above_its_floor_and_the_strength_positive():
    ekf = ThermalEKF(CENTRING, ThermalEstimate(2.0, 40.0, 0j))
    for k in range(300):
        ekf.predict(0j, 0.1)
        ekf.update(20.0 * complex(math.cos(0.07 * k), math.sin(0.07 * k)), -1.5)     # sink everywhere: no thermal
        assert ekf.estimate.strength_mps >= 0.0 and ekf.estimate.radius_m >= CENTRING.min_radius_m


# --- the scenario's actual air ----------------------------------------------------------------------------
def test_the_actual_air_is_read_beside_the_forecast_which_the_planner_sees_alone():
    doc = document({"offset_m": [60.0, 0.0], "w_star_mps": 1.8})
    doc["actual_thermal"] = [{"id": "t9", "at": [1500.0, 300.0], "w_star_mps": 2.0}]
    doc["environment"] = {"wind": {"from_deg": 270.0, "speed_mps": 2.0},
                          "actual": {"wind": {"from_deg": 300.0, "speed_mps": 3.0}}}
    scenario = parse_scenario(doc)
    actual = scenario.actual_air
    assert [t.id for t in actual.thermals] == ["t1", "t9"]
    assert actual.thermal("t1").at == (960.0, 0.0) and actual.thermal("t1").strength_mps == 1.8
    assert scenario.thermals[0].at == THERMAL_AT and scenario.thermals[0].strength_mps == 2.5
    assert ThermalField.of(scenario).wind == pytest.approx([2.0, 0.0], abs=1e-9)
    assert math.hypot(*ThermalField.actual(scenario).wind) == pytest.approx(3.0)
    same = parse_scenario(document())
    assert same.actual is None and same.actual_air.thermals == same.thermals


def test_a_missing_thermal_is_absent_from_the_actual_field():
    scenario = parse_scenario(document({"exists": False}))
    assert scenario.actual_air.missing == ("t1",)
    assert not ThermalField.actual(scenario).has("t1") and ThermalField.of(scenario).has("t1")


@pytest.mark.parametrize("actual, field", [
    ({"exists": False, "offset_m": [1.0, 0.0]}, "thermal[0].actual.offset_m"),
    ({"at": [1.0, 0.0], "offset_m": [1.0, 0.0]}, "thermal[0].actual.offset_m"),
    ({"peak_mps": 3.0}, "thermal[0].actual.peak_mps"),
    ({"w_star_mps": -1.0}, "thermal[0].actual.w_star_mps"),
    ({"w_star_mps": 50.0}, "thermal[0].actual.w_star_mps"),
    ({"exists": "no"}, "thermal[0].actual.exists"),
    ({"colour": "red"}, "thermal[0].actual.colour"),
    ({"offset_m": [float("nan"), 0.0]}, "thermal[0].actual.offset_m"),
])
def test_bad_actual_air_is_a_one_line_error_naming_the_field(actual, field):
    with pytest.raises(ScenarioError) as error:
        parse_scenario(document(actual), "f.toml")
    assert field in str(error.value) and "\n" not in str(error.value)


def test_an_actual_only_thermal_needs_a_unique_id(tmp_path, capsys):
    doc = document()
    doc["actual_thermal"] = [{"id": "t1", "at": [100.0, 100.0]}]
    path = tmp_path / "dup.toml"
    path.write_text(tomli_w.dumps(doc))
    assert main(["plan", str(path)]) == 2
    assert "actual_thermal[0].id" in capsys.readouterr().err


# --- flights ----------------------------------------------------------------------------------------------
@pytest.mark.flight
@pytest.mark.parametrize("offset_m, direction_deg", [(0.0, 0.0), (30.0, 120.0), (60.0, 240.0), (90.0, 300.0)])
def test_the_glider_centres_a_thermal_away_from_its_forecast(offset_m, direction_deg):
    a = math.radians(direction_deg)
    offset = [offset_m * math.cos(a), offset_m * math.sin(a)]
    scenario, plan, flight = fly_one(document({"offset_m": offset}))
    (visit,) = flight.thermals
    assert visit.found and visit.reason == "gain"
    assert visit.achieved_gain_m >= (0.95 if offset_m <= 60.0 else 0.90) * visit.planned_gain_m
    actual = ThermalField.actual(scenario).centre_at("t1", visit.exit_height_m)
    assert abs(visit.estimate.centre - actual) <= 15.0
    assert flight.outcome == "goal"


@pytest.mark.flight
def test_a_wind_the_forecast_missed_leans_the_column_where_the_glider_measures_it():
    """Forecast still air, 3 m/s from the south in fact: the column leans hundreds of metres north at the entry
    height, and the glider looks for it there (its own wind estimate), not above the forecast's foot."""
    doc = document()
    doc["environment"] = {"actual": {"wind": {"from_deg": 180.0, "speed_mps": 3.0}}}
    scenario, plan, flight = fly_one(doc)
    (visit,) = flight.thermals
    actual = ThermalField.actual(scenario)
    assert abs(actual.centre_at("t1", visit.entry_height_m) - complex(*THERMAL_AT)) > 200.0
    assert visit.found and visit.search_time_s == 0.0 and visit.reason == "gain"
    assert visit.achieved_gain_m >= 0.9 * visit.planned_gain_m
    assert abs(visit.estimate.centre - actual.centre_at("t1", visit.exit_height_m)) <= 15.0


def steady_climb(flight) -> float:
    """The slope of height over time while centred (from 30 s after the thermal was found to the exit)."""
    (visit,) = flight.thermals
    r = flight.records
    steady = (r["t"] > visit.found_t + 30.0) & (r["t"] < visit.exit_t)
    return float(np.polyfit(r["t"][steady], r["height_m"][steady], 1)[0])


@pytest.mark.flight
def test_in_4_mps_of_wind_the_climb_is_at_least_90_percent_of_the_still_air_climb():
    still = steady_climb(fly_one(document(gain=250.0, goal_x=6500.0))[2])
    for wind_from in (270.0, 45.0):
        windy = steady_climb(fly_one(document(gain=250.0, goal_x=6500.0, wind=(wind_from, 4.0)))[2])
        assert windy >= 0.9 * still, (wind_from, windy, still)


@pytest.mark.flight
def test_a_forecast_thermal_that_is_not_there_is_searched_for_then_left_and_the_flight_goes_on():
    _, _, flight = fly_one(document({"exists": False}))
    (visit,) = flight.thermals
    assert visit.reason == "not_found" and not visit.found and visit.estimate is None
    assert 0.0 < visit.search_time_s <= CENTRING.search_time_s + 1.0
    assert flight.outcome == "goal"                         # the goal was within reach without it
    _, _, far = fly_one(document({"exists": False}, goal_x=6500.0))
    assert far.thermals[0].reason == "not_found" and far.outcome == "landed_out"


def flown_messages(folder: Path) -> list[tuple]:
    from mcap.reader import make_reader

    with open(folder / "flight.mcap", "rb") as f:
        return [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages()
                if c.topic.startswith("/glider/")]


@pytest.mark.flight
def test_two_seeds_give_two_flights_and_one_seed_the_same_files_twice(tmp_path):
    path = tmp_path / "found.toml"
    path.write_text(tomli_w.dumps(document({"offset_m": [40.0, 20.0]})))
    runs = {}
    for name, seed in (("a", "3"), ("b", "3"), ("c", "4")):
        assert main(["fly", str(path), "-o", str(tmp_path / name), "--seed", seed, "--rerun", "off"]) == 0
        runs[name] = tmp_path / name
    assert flown_messages(runs["a"]) == flown_messages(runs["b"])        # plan.json also holds the solve time
    assert (runs["a"] / "tracks.npz").read_bytes() == (runs["b"] / "tracks.npz").read_bytes()
    a, c = np.load(runs["a"] / "tracks.npz")["g1/x"], np.load(runs["c"] / "tracks.npz")["g1/x"]
    n = min(len(a), len(c))
    assert np.abs(a[:n] - c[:n]).max() > 0.1                # the noise moved the track


@pytest.fixture(scope="module")
def found_run(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("found")
    path = folder / "found.toml"
    path.write_text(tomli_w.dumps(document({"offset_m": [50.0, 0.0]}, wind=(270.0, 3.0))))
    assert main(["fly", str(path), "-o", str(folder / "out")]) == 0
    return folder / "out"


@pytest.mark.flight
def test_the_summary_says_what_was_found_and_how_well_it_was_estimated(found_run):
    (thermal,) = json.loads((found_run / "summary.json").read_text())["gliders"][0]["thermals"]
    assert thermal["found"] is True and thermal["left_because"] == "gain" and thermal["search_time_s"] == 0.0
    assert thermal["estimated_centre_error_m"] <= 15.0
    assert thermal["climb_mps"] > 1.0 and thermal["estimated_strength_mps"] > 1.0
    assert math.dist(thermal["forecast_centre"], thermal["actual_centre"]) > 40.0


@pytest.mark.flight
def test_the_mcap_recording_carries_the_estimate_beside_the_actual_centre(found_run):
    from mcap.reader import make_reader

    with open(found_run / "flight.mcap", "rb") as f:
        states = [json.loads(m.data) for _, c, m in make_reader(f).iter_messages(topics=["/glider/g1/state"])]
    circling = [s for s in states if s["estimate_x"] is not None]
    assert len(circling) > 100
    first, last = circling[0], circling[-1]
    error = lambda s: math.hypot(s["estimate_x"] - s["actual_x"], s["estimate_y"] - s["actual_y"])  # noqa: E731
    assert error(first) > 30.0 > 15.0 > error(last)          # from the forecast to the thermal: the filter converges


@pytest.mark.flight
def test_the_rerun_recording_carries_the_estimate(found_run):
    import rerun.chunk

    errors, points = [], 0
    for chunk in rerun.chunk.RrdReader(str(found_run / "flight.rrd")).store().stream():
        if chunk.entity_path == "/plots/estimate_centre_error/g1":
            batch = chunk.to_record_batch()
            order = np.argsort(batch.column("sim_time").to_numpy())
            values = [row[0] for row in batch.column("Scalars:scalars").to_pylist()]
            errors += [values[k] for k in order]
        elif chunk.entity_path in ("/world/thermal_estimate/g1", "/world/thermal_actual/g1"):
            points += chunk.num_rows
    assert len(errors) > 100 and errors[0] > 30.0 and errors[-1] < 15.0
    assert points == 2 * len(errors)


@pytest.mark.flight
def test_the_report_compares_forecast_actual_and_estimate(found_run):
    assert main(["report", str(found_run)]) == 0
    text = (found_run / "report.md").read_text()
    section = text.split("## Thermals: forecast, actual and found")[1].split("\n## ")[0]
    row = next(line for line in section.splitlines() if line.startswith("| g1 | t1 |"))
    assert "w* 2.50 m/s" in row and "| yes |" in row and "| gain |" in row


def test_sweep_keys_perturb_the_actual_air_only_and_the_derived_scenario_records_it():
    from soar.batch import derive

    base = document(wind=(270.0, 3.0))
    values = {"thermal_position_error_m": 80.0, "thermal_strength_error": 0.5, "wind_error_mps": 2.0,
              "wind_direction_error_deg": 20.0}
    scenario = parse_scenario(derive(base, values, np.random.default_rng(7), None, "d"))
    assert scenario.thermals == parse_scenario(base).thermals                      # the forecast is untouched
    assert ThermalField.of(scenario).wind == pytest.approx(ThermalField.of(parse_scenario(base)).wind)
    moved = scenario.actual_air.thermal("t1")
    assert math.dist(moved.at, THERMAL_AT) == pytest.approx(80.0) and moved.strength_mps == pytest.approx(1.25)
    wind = ThermalField.actual(scenario).wind
    assert math.hypot(*wind) == pytest.approx(5.0)
    assert math.degrees(math.atan2(-wind[0], -wind[1])) % 360.0 == pytest.approx(290.0)
    gone = parse_scenario(derive(base, {"thermal_missing_probability": 1.0}, np.random.default_rng(7), None, "d"))
    assert gone.actual_air.missing == ("t1",)
