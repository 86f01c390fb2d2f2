"""The airframe a flight flies: what the flight loop needs of the physics (:class:`AirframeModel`), and how each
kind is started at a glider's start. JSBSim (``sim.jsbsim_io.Airframe``) is the physics the harness checks plans
against; the point-mass model (``sim.point_mass``) flies the same autopilot in a fraction of the time, for tests
of its decisions.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Protocol, runtime_checkable

from planner import Glider, Scenario, ThermalField, start_height_m
from sim.geodesy import LocalFrame
from sim.guidance import PathAhead
from sim.jsbsim_io import Airframe, InitialState, State
from sim.params import AircraftParams
from sim.trim import trim_glider


@runtime_checkable
class AirframeModel(Protocol):
    """The physics of one glider, as the flight loop drives it, in SI."""

    time_s: float

    def state(self) -> State: ...

    def height_m(self) -> float: ...

    def follow(self, path: PathAhead, airspeed_mps: float, velocity_error: complex = 0j) -> None: ...

    def set_air(self, updraft_mps: float, wind_east_mps: float = 0.0, wind_north_mps: float = 0.0) -> None: ...

    def set_updraft(self, updraft_mps: float) -> None: ...

    def run(self, steps: int = 1) -> None: ...


#: (scenario, glider, its parameters, the actual air, the local frame, the first leg's airspeed, physics step)
#: -> the airframe at the glider's start, flying and engaged
AirframeStart = Callable[[Scenario, Glider, AircraftParams, ThermalField, LocalFrame, float, float], AirframeModel]


def start_jsbsim(scenario: Scenario, glider: Glider, params: AircraftParams, air: ThermalField, frame: LocalFrame,
                 airspeed_mps: float, dt: float) -> Airframe:
    """A JSBSim instance of the scenario's aircraft at the glider's start: trimmed at the airspeed in the air
    mass, then moving with the wind, its inner loops and guidance law engaged."""
    lat, lon, _ = frame.to_geodetic(*glider.start)
    airframe = Airframe(scenario.aircraft, dt)
    height = start_height_m(scenario, glider)
    wind_east, wind_north = float(air.wind[0]), float(air.wind[1])
    airframe.set_air(air.updraft_at(*glider.start, height), wind_east, wind_north)
    start = InitialState(height, airspeed_mps, glider.heading_deg, lat_deg=lat, lon_deg=lon)
    trim = trim_glider(airframe, start)                      # in the air mass: the wind changes nothing
    if wind_east or wind_north:                              # then moving with the air
        airframe.start(replace(start, gamma_deg=trim.gamma_deg), trim.alpha_deg, (wind_east, wind_north))
    airframe.engage(params.inner, trim.elevator, airframe.state().pitch_rad, params.guidance)
    return airframe
