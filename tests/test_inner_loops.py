"""The inner loops JSBSim runs inside its step (aircraft/systems/inner-loops.xml) against the Python loops they
replaced (tests/reference_loops.py), on real JSBSim flights of both our aircraft through bank and airspeed steps.

They are not bit for bit alike: the Python loops computed each step's surfaces from the state before the step,
JSBSim's run after its integrator has moved the attitude on by that step, 1/120 s fresher. Measured: bank within
0.22 deg (coopsoar-uav, which rolls at 60 deg/s) and 0.02 deg (sgs126), airspeed within 0.009 m/s, height within
0.013 m over 70 s.
"""
from __future__ import annotations

import math

import pytest

from sim.jsbsim_io import Airframe, InitialState
from sim.params import load_params
from sim.trim import trim_glider
from tests.reference_loops import InnerLoops

pytestmark = pytest.mark.flight
SECONDS = 70.0


def commands(t: float, speed: float) -> tuple[float, float]:
    """Bank right 30 deg, then left 20 deg, then 1.5 m/s faster."""
    bank = math.radians(30.0) if 5 < t < 25 else (math.radians(-20.0) if 30 < t < 40 else 0.0)
    return bank, speed + (1.5 if 45 < t < 60 else 0.0)


def fly(aircraft: str, speed: float, in_jsbsim: bool) -> list[tuple[float, float, float, float]]:
    """(t, bank, airspeed, height) of every step, flown by JSBSim's loops or by the Python reference."""
    airframe = Airframe(aircraft)
    trim = trim_glider(airframe, InitialState(800.0, speed, 90.0))
    gains = load_params(aircraft).inner
    if in_jsbsim:
        airframe.engage(gains, trim.elevator, airframe.state().pitch_rad)
    else:
        loops = InnerLoops(gains, trim.elevator, airframe.state().pitch_rad)
    trace = []
    for _ in range(int(SECONDS / airframe.dt)):
        state = airframe.state()
        bank, airspeed = commands(state.t, speed)
        if in_jsbsim:
            airframe.command(bank, airspeed)
        else:
            airframe.set_controls(*loops.step(state, bank, airspeed, airframe.dt))
        airframe.run()
        trace.append((state.t, state.bank_rad, state.airspeed_mps, state.height_m))
    return trace


@pytest.mark.parametrize("aircraft, speed", [("coopsoar-uav", 12.0), ("sgs126", 19.0)])
def test_jsbsims_inner_loops_fly_as_the_python_loops_did(aircraft, speed):
    jsbsim, python = fly(aircraft, speed, True), fly(aircraft, speed, False)
    assert [row[0] for row in jsbsim] == [row[0] for row in python]
    assert max(abs(a[1] - b[1]) for a, b in zip(jsbsim, python)) < math.radians(0.5)
    assert max(abs(a[2] - b[2]) for a, b in zip(jsbsim, python)) < 0.02
    assert max(abs(a[3] - b[3]) for a, b in zip(jsbsim, python)) < 0.05
    banked = [row[1] for row in jsbsim if 15 < row[0] < 25]   # they hold the commands (sgs126 4.6 deg steep, as before)
    assert max(abs(bank - math.radians(30.0)) for bank in banked) < math.radians(5.0)
    fast = [row[2] for row in jsbsim if 55 < row[0] < 60]
    assert min(fast) > speed + 0.3                            # on its way (the airspeed loops are slow by design)


def test_disengaged_loops_leave_the_surfaces_to_python():
    """Trim and the open-loop tests write the surfaces themselves: until engaged, the system writes nothing."""
    airframe = Airframe("coopsoar-uav")
    trim = trim_glider(airframe, InitialState(800.0, 12.0, 90.0))
    airframe.set_controls(1.0, 0.0, trim.elevator)
    for _ in range(60):
        airframe.run()
    assert math.degrees(airframe.state().bank_rad) > 10.0                  # full right aileron, as written
