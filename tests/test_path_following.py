"""The guidance law JSBSim runs at every step (aircraft/systems/path-following.xml) on real JSBSim flights of both
our aircraft: its bank command is the Python law (sim.guidance.lateral_bank, which the point-mass airframe flies) at the geometry
it works out, and the geometry it carries on between navigation ticks is the path's true geometry seen from where
the aircraft has flown meanwhile.
"""
from __future__ import annotations

import cmath
import math
import random

import pytest

from sim.geodesy import DEFAULT_ORIGIN, LocalFrame
from sim.guidance import PathAhead, circle_geometry, lateral_bank
from sim.jsbsim_io import Airframe, InitialState
from sim.params import load_params
from sim.trim import trim_glider

pytestmark = pytest.mark.flight
AIRCRAFT = [("coopsoar-uav", 12.0), ("sgs126", 19.0)]


def engaged(aircraft: str, speed: float) -> Airframe:
    """Trimmed at 800 m heading east, inner loops and guidance law engaged."""
    airframe = Airframe(aircraft)
    params = load_params(aircraft)
    lat, lon, _ = LocalFrame(*DEFAULT_ORIGIN).to_geodetic(0.0, 0.0)
    trim = trim_glider(airframe, InitialState(800.0, speed, 90.0, lat_deg=lat, lon_deg=lon))
    airframe.engage(params.inner, trim.elevator, airframe.state().pitch_rad, params.guidance)
    return airframe


@pytest.mark.parametrize("aircraft, speed", AIRCRAFT)
def test_the_bank_command_is_the_python_law_at_the_geometry_carried_on(aircraft, speed):
    """Random paths (straight and curved, either side, with GPS velocity errors and a drifting path), one step
    each: JSBSim moves the state on by the step before its flight-control system runs, so the law's geometry is
    the path's moved on by that step's displacement, and the bank is the Python law's there."""
    airframe, gains, rng = engaged(aircraft, speed), load_params(aircraft).guidance, random.Random(7)
    banks = []
    for _ in range(40):
        tangent = cmath.exp(1j * rng.uniform(-math.pi, math.pi))
        curvature = rng.choice([0.0, rng.uniform(-0.04, 0.04)])
        cross, limit = rng.uniform(-30.0, 30.0), math.radians(rng.choice([30.0, 45.0]))
        error, drift = complex(rng.gauss(0, 0.1), rng.gauss(0, 0.1)), complex(rng.gauss(0, 1), rng.gauss(0, 1))
        airframe.follow(PathAhead(tangent, curvature, cross, drift, limit), speed, error)
        airframe.run()
        velocity = airframe.state().ground_velocity + error - drift
        moved = tangent.conjugate() * velocity * airframe.dt          # (along, to the left) of the tangent
        tangent_now = tangent * cmath.exp(1j * curvature * moved.real / max(1.0 - curvature * cross, 0.2))
        cross_now = cross + moved.imag - 0.5 * curvature * moved.real ** 2
        expected = lateral_bank(gains, velocity, tangent_now, curvature, cross_now, limit)
        assert airframe.fdm["ap/guide/bank-rad"] == pytest.approx(expected, abs=1e-12)
        assert airframe.fdm["ap/bank-cmd-rad"] == airframe.fdm["ap/guide/bank-rad"]
        banks.append(expected)
    assert min(banks) < -0.3 and max(banks) > 0.3 and any(abs(b) < 0.2 for b in banks)   # both ways, and unlimited


@pytest.mark.parametrize("aircraft, speed", AIRCRAFT)
@pytest.mark.parametrize("radius", [math.inf, 40.0, -60.0])
def test_the_geometry_carried_on_over_a_tick_is_the_paths_own(aircraft, speed, radius):
    """A path given once (a straight line, or a circle turning left or right, 6 m to the aircraft's right) and
    flown for a whole 10 Hz tick: the cross-track error JSBSim's law works with at each step is the true distance
    from the aircraft (its own position, from JSBSim's latitude and longitude) to the path, within 2 cm."""
    airframe, frame = engaged(aircraft, speed), LocalFrame(*DEFAULT_ORIGIN)

    def position() -> complex:
        state = airframe.state()
        return complex(*frame.to_local(state.lat_deg, state.lon_deg))

    start = position()
    tangent, cross = 1.0 + 0j, -6.0                                   # the path runs east, 6 m north of us
    point = start - 1j * cross
    curvature = 0.0 if math.isinf(radius) else 1.0 / radius
    airframe.follow(PathAhead(tangent, curvature, cross, 0j, math.radians(30.0)), speed)
    for _ in range(12):
        airframe.run()
        here = position()
        if curvature == 0.0:
            true_cross = ((here - point) * tangent.conjugate()).imag
        else:
            centre = point + 1j * tangent / curvature                 # to the left for a left turn
            _, _, true_cross = circle_geometry(here, centre, abs(radius))
            true_cross = true_cross if curvature > 0 else -true_cross
        assert airframe.fdm["ap/guide/error-m"] == pytest.approx(true_cross, abs=0.02)
    assert abs(here - start) > 0.09 * speed                            # it flew the tick


def test_python_bank_commands_pass_through_while_the_law_is_disengaged():
    airframe = Airframe("coopsoar-uav")
    params = load_params("coopsoar-uav")
    trim = trim_glider(airframe, InitialState(800.0, 12.0, 90.0))
    airframe.engage(params.inner, trim.elevator, airframe.state().pitch_rad)
    airframe.command(math.radians(20.0), 12.0)
    airframe.run(3)
    assert airframe.fdm["ap/bank-cmd-rad"] == math.radians(20.0)
