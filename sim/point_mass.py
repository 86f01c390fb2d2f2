"""A point-mass airframe: the glider as its polar and a coordinated turn, in the flight's local frame, flown by the
same guidance law as JSBSim's. It stands in for JSBSim where what is tested is the autopilot's decisions (centring,
search, replanning, tactics), not the aircraft: a flight of several minutes takes a fraction of a second.

What it models, in steps of at most ``MAX_SUBSTEP_S`` (the lags are slower than that): the bank and the true
airspeed reach their commands with first-order lags (``BANK_TIME_S``, ``AIRSPEED_TIME_S``; the roll rate limited
to ``MAX_ROLL_RATE_DEG_S``); the heading turns at g tan(bank) / V (a coordinated turn, no sideslip); the air sinks
the glider at its polar's rate for the airspeed and bank, the updraft lifts it, and a change of airspeed is paid in
height (total energy is kept: dh = -V dV / g); the glider moves with the wind. The guidance law
(``sim.guidance.lateral_bank``) steers on the measured velocity relative to the path's motion, the path's geometry
carried on between navigation ticks by the displacement since the tick, as ``aircraft/systems/path-following.xml``
does. Pitch, angle of attack and the inner loops are not modelled: its state reads them as zero.
"""
from __future__ import annotations

import cmath
import math

from planner import G, GlidePolar, Glider, Scenario, ThermalField, load_polar, start_height_m
from sim.geodesy import LocalFrame
from sim.guidance import PathAhead, lateral_bank
from sim.jsbsim_io import State
from sim.params import AircraftParams, GuidanceGains

BANK_TIME_S = 0.5              # the bank's time constant to its command (the inner loops settle in about 1 s)
AIRSPEED_TIME_S = 2.0          # the airspeed's, held by pitch
MAX_ROLL_RATE_DEG_S = 30.0
MAX_SUBSTEP_S = 0.05           # the integration step: a navigation tick (0.1 s) in two


class PointMass:
    """One glider as a point mass (see the module docstring); an airframe of ``sim.airframe.AirframeModel``."""

    def __init__(self, polar: GlidePolar, guidance: GuidanceGains, frame: LocalFrame, position: complex,
                 height_m: float, airspeed_mps: float, heading_deg: float, wind: complex, dt: float):
        self.polar, self.gains, self.frame, self.dt = polar, guidance, frame, dt
        self.position, self.height, self.airspeed = position, height_m, airspeed_mps
        self.heading = math.radians(heading_deg)              # compass, as JSBSim's psi
        self.bank, self.climb, self.wind, self.updraft, self.time_s = 0.0, 0.0, wind, 0.0, 0.0
        self.path = PathAhead(cmath.exp(1j * (math.pi / 2 - self.heading)), 0.0, 0.0, 0j, 0.0)
        self.airspeed_command, self.velocity_error, self.moved = airspeed_mps, 0j, 0j
        self._geodetic = _inverse_of(frame)

    # --- reading ---------------------------------------------------------------------------------------
    def ground_velocity(self) -> complex:
        return self.airspeed * cmath.exp(1j * (math.pi / 2 - self.heading)) + self.wind

    def state(self) -> State:
        lat, lon = self._geodetic(self.position)
        ground = self.ground_velocity()
        return State(self.time_s, lat, lon, self.height, self.airspeed, self.climb, self.bank, 0.0, self.heading,
                     0.0, 0.0, ground.real, ground.imag, 0.0, 0.0)

    def height_m(self) -> float:
        return self.height

    # --- writing ---------------------------------------------------------------------------------------
    def follow(self, path: PathAhead, airspeed_mps: float, velocity_error: complex = 0j) -> None:
        self.path, self.airspeed_command, self.velocity_error, self.moved = path, airspeed_mps, velocity_error, 0j

    def set_air(self, updraft_mps: float, wind_east_mps: float = 0.0, wind_north_mps: float = 0.0) -> None:
        self.updraft, self.wind = updraft_mps, complex(wind_east_mps, wind_north_mps)

    def set_updraft(self, updraft_mps: float) -> None:
        self.updraft = updraft_mps

    # --- flying ----------------------------------------------------------------------------------------
    def run(self, steps: int = 1) -> None:
        """Fly ``steps`` physics steps of ``dt``, integrated in substeps of at most ``MAX_SUBSTEP_S``."""
        span = steps * self.dt
        substeps = max(1, math.ceil(span / MAX_SUBSTEP_S - 1e-9))
        for _ in range(substeps):
            self._step(span / substeps)

    def _step(self, dt: float) -> None:
        ground = self.ground_velocity()
        self.bank += _limited(self._bank_command(ground, dt) - self.bank, dt / BANK_TIME_S,
                              math.radians(MAX_ROLL_RATE_DEG_S) * dt)
        speed_change = (self.airspeed_command - self.airspeed) * min(dt / AIRSPEED_TIME_S, 1.0)
        sink = float(self.polar.sink(self.airspeed, abs(self.bank)))
        self.climb = self.updraft - sink - self.airspeed * speed_change / (G * dt)
        self.heading = (self.heading + G * math.tan(self.bank) / self.airspeed * dt) % (2 * math.pi)
        self.airspeed += speed_change
        self.position += ground * dt
        self.height += self.climb * dt
        self.time_s += dt

    def _bank_command(self, ground: complex, dt: float) -> float:
        """The guidance law on the path carried on by the displacement since the tick (relative to its motion)."""
        path = self.path
        velocity = ground + self.velocity_error - path.drift
        self.moved += velocity * dt
        along_left = path.tangent.conjugate() * self.moved          # (along, to the left) of the tangent
        turn = path.curvature / max(1.0 - path.curvature * path.cross_track, 0.2)
        tangent = path.tangent * cmath.exp(1j * turn * along_left.real)
        cross = path.cross_track + along_left.imag - 0.5 * path.curvature * along_left.real ** 2
        return lateral_bank(self.gains, velocity, tangent, path.curvature, cross, path.bank_limit_rad)


def _inverse_of(frame: LocalFrame):
    """Local position -> (lat, lon), the inverse of ``frame.to_local`` (what the flight loop reads positions with)
    by Newton's method on its affine part: 0.1 us of arithmetic where pymap3d's exact conversion takes 0.6 ms, and
    the flight reads back the position it was given to well under a millimetre."""
    lat0, lon0 = frame.lat0, frame.lon0
    step = 1e-3                                                  # degrees
    xa, ya = frame.to_local(lat0 + step, lon0)
    xb, yb = frame.to_local(lat0, lon0 + step)
    det = xa * yb - xb * ya
    inverse = (yb * step / det, -xb * step / det, -ya * step / det, xa * step / det)     # d(lat, lon) / d(x, y)

    def geodetic(position: complex) -> tuple[float, float]:
        lat, lon = lat0, lon0
        x, y = position.real, position.imag
        for _ in range(3):
            fx, fy = frame.to_local(lat, lon)
            dx, dy = x - fx, y - fy
            lat, lon = lat + inverse[0] * dx + inverse[1] * dy, lon + inverse[2] * dx + inverse[3] * dy
        return lat, lon

    return geodetic


def _limited(change: float, fraction: float, largest: float) -> float:
    """A first-order lag's step (``fraction`` of the way), at most ``largest`` either way."""
    step = change * min(fraction, 1.0)
    return max(-largest, min(largest, step))


def start_point_mass(scenario: Scenario, glider: Glider, params: AircraftParams, air: ThermalField,
                     frame: LocalFrame, airspeed_mps: float, dt: float) -> PointMass:
    """A point mass at the glider's start (``sim.airframe.AirframeStart``), moving with the wind at the airspeed."""
    wind = complex(float(air.wind[0]), float(air.wind[1]))
    return PointMass(GlidePolar(load_polar(scenario.aircraft)), params.guidance, frame, complex(*glider.start),
                     start_height_m(scenario, glider), airspeed_mps, glider.heading_deg, wind, dt)
