"""The point-mass airframe (sim.point_mass): the physics it models (the polar's sink, a coordinated turn, total
energy, the wind), the guidance law it flies, and that the autopilot flies a mission on it as it does on JSBSim.
It is the airframe of the autopilot's decision tests, so its own behaviour is tested here first."""
from __future__ import annotations

import cmath
import math

import pytest

from planner.air import ThermalField
from planner.aircraft import load_polar
from planner.flight_mechanics import G
from planner.glide import GlidePolar
from sim.airframe import AirframeModel
from sim.flight import fly_plan
from sim.geodesy import DEFAULT_ORIGIN, LocalFrame
from sim.guidance import PathAhead
from sim.params import load_params
from sim.point_mass import PointMass, start_point_mass
from soar.mission import flyable_plan

FRAME = LocalFrame(*DEFAULT_ORIGIN)
POLAR = GlidePolar(load_polar("coopsoar-uav"))
GAINS = load_params("coopsoar-uav").guidance


def glider(heading_deg: float = 90.0, airspeed: float = 12.0, wind: complex = 0j) -> PointMass:
    return PointMass(POLAR, GAINS, FRAME, 0j, 800.0, airspeed, heading_deg, wind, 1.0 / 120.0)


def position(airframe: PointMass) -> complex:
    state = airframe.state()
    return complex(*FRAME.to_local(state.lat_deg, state.lon_deg))


def test_it_is_an_airframe_the_flight_can_drive():
    assert isinstance(glider(), AirframeModel)


@pytest.mark.parametrize("airspeed", [10.0, 12.0, 16.0])
def test_a_straight_glide_sinks_at_the_polars_rate_and_goes_where_it_points(airspeed):
    airframe = glider(heading_deg=90.0, airspeed=airspeed)
    airframe.follow(PathAhead(1.0 + 0j, 0.0, 0.0, 0j, math.radians(30.0)), airspeed)
    airframe.run(1200)                                                   # 10 s
    state = airframe.state()
    assert state.climb_mps == pytest.approx(-float(POLAR.sink(airspeed, 0.0)), rel=1e-9)
    assert 800.0 - state.height_m == pytest.approx(10.0 * float(POLAR.sink(airspeed, 0.0)), rel=1e-6)
    assert position(airframe) == pytest.approx(complex(10.0 * airspeed, 0.0), abs=1e-3)
    assert math.degrees(state.heading_rad) == pytest.approx(90.0)


def test_a_circle_is_flown_at_the_coordinated_turns_radius_and_the_turns_sink():
    """Told to follow a circle of 40 m, it settles on it: the bank is atan(V^2 / (g R)) and the sink the polar's in
    that bank."""
    airspeed, radius, centre = 12.0, 40.0, 40j
    airframe = glider(heading_deg=90.0, airspeed=airspeed)                # on the circle, heading along it
    for _ in range(300):                                                  # 30 s of 10 Hz ticks
        here = position(airframe)
        offset = here - centre
        tangent = 1j * offset / abs(offset)
        airframe.follow(PathAhead(tangent, 1.0 / radius, radius - abs(offset), 0j, math.radians(45.0)), airspeed)
        airframe.run(12)
    state = airframe.state()
    bank = math.atan(airspeed ** 2 / (G * radius))
    assert abs(position(airframe) - centre) == pytest.approx(radius, abs=1.0)
    assert -state.bank_rad == pytest.approx(bank, abs=math.radians(2.0))            # left turn: negative bank
    assert -state.climb_mps == pytest.approx(float(POLAR.sink(airspeed, bank)), rel=0.05)


def test_speeding_up_is_paid_in_height_as_total_energy():
    """From 10 to 16 m/s the glider gives (16^2 - 10^2) / 2g of height on top of its sink."""
    airframe = glider(airspeed=10.0)
    airframe.follow(PathAhead(1.0 + 0j, 0.0, 0.0, 0j, math.radians(30.0)), 16.0)
    sunk = 0.0
    for _ in range(3000):                                                 # 25 s: the lag has settled
        airframe.run(1)
        sunk += float(POLAR.sink(airframe.airspeed, 0.0)) * airframe.dt
    assert airframe.airspeed == pytest.approx(16.0, abs=1e-3)
    assert 800.0 - airframe.height_m() - sunk == pytest.approx((16.0 ** 2 - 10.0 ** 2) / (2 * G), abs=0.1)


def test_it_moves_with_the_wind_and_an_updraft_lifts_it():
    """Wings held level (a bank limit of zero), heading north in a 3 m/s westerly: it drifts east with the air;
    following the line north it crabs into the wind and its track is north."""
    airframe = glider(heading_deg=0.0, airspeed=12.0, wind=complex(3.0, 0.0))
    airframe.set_air(1.5, 3.0, 0.0)
    airframe.follow(PathAhead(1j, 0.0, 0.0, 0j, 0.0), 12.0)
    airframe.run(1200)
    state = airframe.state()
    assert complex(state.v_east_mps, state.v_north_mps) == pytest.approx(complex(3.0, 12.0), abs=1e-9)
    assert state.climb_mps == pytest.approx(1.5 - float(POLAR.sink(12.0, 0.0)), abs=1e-9)
    for _ in range(300):
        airframe.follow(PathAhead(1j, 0.0, 30.0 - position(airframe).real, 0j, math.radians(30.0)), 12.0)   # left: west
        airframe.run(12)
    track = airframe.ground_velocity()
    assert track.real == pytest.approx(0.0, abs=0.05) and track.imag == pytest.approx(math.sqrt(12.0 ** 2 - 9.0), abs=0.05)


def test_it_steers_back_onto_a_line_it_is_off():
    """30 m right of an eastward line, the law brings it onto the line, and the line's course, within 40 s."""
    airframe = glider(heading_deg=90.0)
    line = 30j
    for _ in range(400):
        offset = position(airframe) - line                                # cross-track: positive left (north)
        airframe.follow(PathAhead(1.0 + 0j, 0.0, offset.imag, 0j, math.radians(30.0)), 12.0)
        airframe.run(12)
    assert abs((position(airframe) - line).imag) < 0.5
    assert abs(cmath.phase(airframe.ground_velocity())) < math.radians(2.0)


@pytest.mark.parametrize("scenario", ["runs/checks/one_thermal.toml", "runs/thesis/s1.toml"])
def test_the_autopilot_flies_a_mission_on_it_as_the_plan_predicts(scenario):
    """The same plan, the same autopilot: on the point mass each glider climbs its thermals and arrives within
    10 m of what the physical model predicts (JSBSim's own flights are held to the prediction in
    test_energy_model)."""
    scenario, plan = flyable_plan(scenario)
    flights = fly_plan(scenario, plan, ThermalField.actual(scenario), start_airframe=start_point_mass)
    for flight, route in zip(flights, plan.routes.gliders):
        assert flight.outcome == "goal"
        assert all(v.reason == "gain" and v.found for v in flight.thermals)
        if route.prediction is not None:
            assert flight.final_height_m == pytest.approx(route.prediction.arrival_height_m, abs=10.0)
