"""Our glider model and the polar measured by flying it in real JSBSim (no mocks)."""
from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from planner.aircraft_data import polar_file
from sim.aircraft import InitialState, new_fdm, read_state, set_air
from sim.cli import main
from sim.control import InnerLoops
from sim.polar import measure_polar
from sim.trim import trim_glider

G = 9.80665
OURS = "coopsoar-uav"


@pytest.fixture(scope="module")
def sgs126_polar():
    return measure_polar("sgs126")


def test_sgs126_polar_matches_jsbsims_own_model_by_trim(sgs126_polar):
    assert sgs126_polar["best_glide_ratio"] == pytest.approx(26.0, abs=1.0)
    assert sgs126_polar["best_glide_speed_mps"] == pytest.approx(19.0, abs=1.5)
    fdm = new_fdm("sgs126")
    trim = trim_glider(fdm, InitialState(500.0, sgs126_polar["best_glide_speed_mps"], 90.0))
    assert trim.converged
    by_trim = 1.0 / math.tan(math.radians(-trim.gamma_deg))
    assert sgs126_polar["best_glide_ratio"] == pytest.approx(by_trim, rel=0.01)


def test_turn_radius_and_sink_follow_the_turn_equations(sgs126_polar):
    ours = tomllib.loads(polar_file(OURS).read_text())
    # sgs126's weak rudder leaves 1-2 deg of sideslip in steep turns, which widens them by up to ~7 %
    for polar, tolerance in ((ours, 0.03), (sgs126_polar, 0.10)):
        sinks = [t["sink_mps"] for t in polar["turn"]]
        assert sinks == sorted(sinks) and sinks[0] > polar["min_sink_mps"]
        for t in polar["turn"]:
            ideal = t["speed_mps"] ** 2 / (G * math.tan(math.radians(t["bank_deg"])))
            assert t["radius_m"] == pytest.approx(ideal, rel=tolerance)


def test_our_polar_is_reproducible_from_the_command(tmp_path):
    out = tmp_path / "polar.toml"
    assert main(["polar", OURS, "-o", str(out)]) == 0
    assert tomllib.loads(out.read_text()) == tomllib.loads(polar_file(OURS).read_text())


def test_our_model_has_the_specified_performance():
    polar = tomllib.loads(polar_file(OURS).read_text())
    assert 18.0 <= polar["best_glide_ratio"] <= 25.0
    assert 11.0 <= polar["best_glide_speed_mps"] <= 14.0
    assert polar["k"] > 0 and polar["cd0"] > 0


def _trimmed(speed=12.0, bank=0.0, height=600.0):
    fdm = new_fdm(OURS)
    trim = trim_glider(fdm, InitialState(height, speed, 90.0, bank))
    return fdm, trim


def test_roll_rate_is_at_least_40_deg_per_second():
    fdm, trim = _trimmed()
    fdm["fcs/elevator-cmd-norm"] = trim.elevator
    fdm["fcs/aileron-cmd-norm"] = 1.0
    rates = []
    for _ in range(120):
        fdm.run()
        rates.append(fdm["velocities/p-rad_sec"])
    assert math.degrees(max(rates)) >= 40.0


def test_spiral_stable_and_phugoid_damped():
    fdm, trim = _trimmed(bank=10.0)
    fdm["fcs/elevator-cmd-norm"] = trim.elevator          # controls fixed from here on
    for _ in range(int(60 / fdm.get_delta_t())):
        fdm.run()
    assert abs(math.degrees(fdm["attitude/phi-rad"])) < 5.0       # the bank decays instead of tightening

    fdm, trim = _trimmed(speed=14.0)                    # 2 m/s above the trim speed of 12 m/s, elevator fixed
    trim12 = trim_glider(new_fdm(OURS), InitialState(600.0, 12.0, 90.0))
    fdm["fcs/elevator-cmd-norm"] = trim12.elevator
    speeds = []
    for _ in range(int(120 / fdm.get_delta_t())):
        fdm.run()
        speeds.append(read_state(fdm).airspeed_mps)
    speeds = np.array(speeds)
    early, late = np.ptp(speeds[: len(speeds) // 4]), np.ptp(speeds[-len(speeds) // 4:])
    assert late < 0.5 * early


@pytest.mark.parametrize("aircraft, speed", [(OURS, 12.0), ("sgs126", 19.0)])
def test_uniform_updraft_gives_updraft_minus_polar_sink(aircraft, speed):
    updraft = 2.0
    still, lifted = [], []
    for w, out in ((0.0, still), (updraft, lifted)):
        fdm = new_fdm(aircraft)
        trim = trim_glider(fdm, InitialState(600.0, speed, 90.0))
        loops = InnerLoops.after_trim(fdm, aircraft, trim.elevator)
        dt = fdm.get_delta_t()
        for step in range(int(40 / dt)):
            set_air(fdm, w)
            loops.step(fdm, 0.0, speed, dt)
            fdm.run()
            if step * dt > 20:
                out.append(read_state(fdm).climb_mps)
    sink = -float(np.mean(still))
    assert float(np.mean(lifted)) == pytest.approx(updraft - sink, abs=0.05)
