"""Our glider model and the polar measured by flying it in real JSBSim (no mocks)."""
from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from planner.aircraft import aircraft_folder, polar_file
from planner.flight_mechanics import G
from sim.jsbsim_io import Airframe, InitialState
from sim.params import AircraftError, load_params, read_params
from sim.polar import measure_polar
from sim.trim import trim_glider
from soar.cli import main

OURS = "coopsoar-uav"


@pytest.fixture(scope="module")
def sgs126_polar():
    return measure_polar("sgs126")


@pytest.mark.flight
def test_sgs126_polar_matches_jsbsims_own_model_by_trim(sgs126_polar):
    assert sgs126_polar["best_glide_ratio"] == pytest.approx(26.0, abs=1.0)
    assert sgs126_polar["best_glide_speed_mps"] == pytest.approx(19.0, abs=1.5)
    airframe = Airframe("sgs126")
    trim = trim_glider(airframe, InitialState(500.0, sgs126_polar["best_glide_speed_mps"], 90.0))
    assert trim.converged
    by_trim = 1.0 / math.tan(math.radians(-trim.gamma_deg))
    assert sgs126_polar["best_glide_ratio"] == pytest.approx(by_trim, rel=0.01)


@pytest.mark.flight
def test_turn_radius_and_sink_follow_the_turn_equations(sgs126_polar):
    ours = tomllib.loads(polar_file(OURS).read_text())
    # sgs126's weak rudder leaves 1-2 deg of sideslip in steep turns, which widens them by up to ~7 %
    for polar, tolerance in ((ours, 0.03), (sgs126_polar, 0.10)):
        sinks = [t["sink_mps"] for t in polar["turn"]]
        assert sinks == sorted(sinks) and sinks[0] > polar["min_sink_mps"]
        for t in polar["turn"]:
            ideal = t["speed_mps"] ** 2 / (G * math.tan(math.radians(t["bank_deg"])))
            assert t["radius_m"] == pytest.approx(ideal, rel=tolerance)


def _leaves(doc, path: str = "") -> dict:
    """Every value of a TOML document by its path (tables and arrays walked into)."""
    if isinstance(doc, dict):
        return {k: v for key, value in doc.items() for k, v in _leaves(value, f"{path}.{key}").items()}
    if isinstance(doc, list):
        return {k: v for i, value in enumerate(doc) for k, v in _leaves(value, f"{path}[{i}]").items()}
    return {path: doc}


@pytest.mark.flight
def test_our_polar_is_reproducible_from_the_command(tmp_path):
    """The shipped polar is what ``soar polar`` measures: the same keys and texts, and numbers equal up to the
    last bits (the fit's sums round differently on other CPUs and numpy builds: 1 ulp seen on a new machine)."""
    out = tmp_path / "polar.toml"
    assert main(["polar", OURS, "-o", str(out)]) == 0
    measured, shipped = _leaves(tomllib.loads(out.read_text())), _leaves(tomllib.loads(polar_file(OURS).read_text()))
    assert measured.keys() == shipped.keys()
    for key, value in shipped.items():
        if isinstance(value, float):
            assert measured[key] == pytest.approx(value, rel=1e-12, abs=1e-12), key
        else:
            assert measured[key] == value, key


def test_our_model_has_the_specified_performance():
    polar = tomllib.loads(polar_file(OURS).read_text())
    assert 18.0 <= polar["best_glide_ratio"] <= 25.0
    assert 11.0 <= polar["best_glide_speed_mps"] <= 14.0
    assert polar["k"] > 0 and polar["cd0"] > 0


def _trimmed(speed=12.0, bank=0.0, height=600.0):
    airframe = Airframe(OURS)
    trim = trim_glider(airframe, InitialState(height, speed, 90.0, bank))
    return airframe, trim


@pytest.mark.flight
def test_roll_rate_is_at_least_40_deg_per_second():
    airframe, trim = _trimmed()
    airframe.set_controls(1.0, 0.0, trim.elevator)
    rates = []
    for _ in range(120):
        airframe.run()
        rates.append(airframe.state().roll_rate_rad_s)
    assert math.degrees(max(rates)) >= 40.0


@pytest.mark.flight
def test_spiral_stable_and_phugoid_damped():
    airframe, trim = _trimmed(bank=10.0)
    airframe.set_controls(0.0, 0.0, trim.elevator)          # controls fixed from here on
    for _ in range(int(60 / airframe.dt)):
        airframe.run()
    assert abs(math.degrees(airframe.state().bank_rad)) < 5.0       # the bank decays instead of tightening

    airframe, trim = _trimmed(speed=14.0)                    # 2 m/s above the trim speed of 12 m/s, elevator fixed
    trim12 = trim_glider(Airframe(OURS), InitialState(600.0, 12.0, 90.0))
    airframe.set_controls(0.0, 0.0, trim12.elevator)
    speeds = []
    for _ in range(int(120 / airframe.dt)):
        airframe.run()
        speeds.append(airframe.state().airspeed_mps)
    speeds = np.array(speeds)
    early, late = np.ptp(speeds[: len(speeds) // 4]), np.ptp(speeds[-len(speeds) // 4:])
    assert late < 0.5 * early


@pytest.mark.flight
@pytest.mark.parametrize("aircraft, speed", [(OURS, 12.0), ("sgs126", 19.0)])
def test_uniform_updraft_gives_updraft_minus_polar_sink(aircraft, speed):
    updraft = 2.0
    still, lifted = [], []
    for w, out in ((0.0, still), (updraft, lifted)):
        airframe = Airframe(aircraft)
        trim = trim_glider(airframe, InitialState(600.0, speed, 90.0))
        airframe.engage(load_params(aircraft).inner, trim.elevator, airframe.state().pitch_rad)
        airframe.command(0.0, speed)
        dt = airframe.dt
        for step in range(int(40 / dt)):
            airframe.set_air(w)
            airframe.run()
            if step * dt > 20:
                out.append(airframe.state().climb_mps)
    sink = -float(np.mean(still))
    assert float(np.mean(lifted)) == pytest.approx(updraft - sink, abs=0.05)


def test_an_aircraft_without_parameters_is_a_clear_error():
    with pytest.raises(AircraftError, match="has no autopilot parameters"):
        load_params("no-such-aircraft")
    assert main(["polar", "no-such-aircraft"]) == 2


def test_parameters_name_the_missing_unknown_or_out_of_range_entry(tmp_path):
    """Each aircraft's file gives values only; their ranges are sim.params's, and every wrong entry is one line
    naming the file, the entry and the value."""
    text = (aircraft_folder(OURS) / "params.toml").read_text()
    path = tmp_path / "params.toml"
    for changed, message in ((text.replace("pitch_kd_per_rad_s =", "unused ="), "inner.unused is not a parameter"),
                             (text.replace("pitch_kd_per_rad_s =", "# pitch_kd_per_rad_s ="),
                              r"inner.pitch_kd_per_rad_s is missing \(elevator per rad/s"),
                             (text.replace("bank_kp_per_rad = 2.0", "bank_kp_per_rad = 99.0"),
                              r"inner.bank_kp_per_rad = 99.0 is outside its range \[0.2, 20\] aileron/rad"),
                             (text.replace("bank_kp_per_rad = 2.0", 'bank_kp_per_rad = "2"'),
                              "inner.bank_kp_per_rad = '2' must be a finite number"),
                             (text.replace("course_gain_per_s =", "other ="), "guidance.other is not a parameter"),
                             (text + "[tactics]\n", r"\[tactics\] is not a parameter section")):
        assert changed != text
        path.write_text(changed)
        with pytest.raises(AircraftError, match=message) as error:
            read_params(path)
        assert "\n" not in str(error.value) and str(path) in str(error.value)
    assert read_params(aircraft_folder(OURS) / "params.toml") == load_params(OURS)
