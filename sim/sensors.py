"""What the autopilot measures: GPS position and velocity, airspeed, a total-energy variometer and its netto
reading, and a wind estimate. The physics' state is exact; each sensor adds seeded noise, so ``--seed`` changes
the flight and the same seed repeats it bit for bit.

Noise models (one standard deviation each, per aircraft: ``[sensors]`` in ``aircraft/NAME/params.toml``):

* GPS position: a first-order Gauss-Markov error per axis (``gps_error_m``, correlation time
  ``gps_correlation_s``): a GPS's error wanders slowly rather than jumping at every fix.
* GPS velocity: white noise per axis (``gps_velocity_noise_mps``).
* airspeed: white noise (``airspeed_noise_mps``).
* variometer: the total-energy climb d(h + V^2 / 2g)/dt plus white noise (``vario_noise_mps``); netto adds the
  polar's sink at the measured airspeed and bank, so it reads the air's own vertical motion (ArduPilot's
  ``Variometer``).
* wind: GPS ground velocity minus the air velocity (measured airspeed along the heading), low-passed over
  ``wind_filter_s``.

Height and attitude are read exactly: a barometric altimeter and an AHRS are far better than what thermal
centring needs.
"""
from __future__ import annotations

import cmath
import math
from typing import NamedTuple

import numpy as np

from planner import G, GlidePolar
from sim.jsbsim_io import State
from sim.params import SensorNoise

NORMALS_BLOCK = 4096        # standard normals drawn at a time (one numpy call instead of six per reading)


class Reading(NamedTuple):
    """One set of measurements, at the navigation rate (10 Hz)."""

    t: float
    position: complex           # GPS, local x + iy, m
    ground_velocity: complex    # GPS, m/s
    airspeed_mps: float
    height_m: float
    bank_rad: float
    vario_mps: float            # total-energy climb
    wind: complex               # the running wind estimate, m/s (east + i north)


class Sensors:
    """One glider's sensors, their noise drawn from a generator seeded with (seed, glider index)."""

    def __init__(self, noise: SensorNoise, polar: GlidePolar, seed: int, glider_index: int, dt: float):
        self.noise, self.polar, self.dt = noise, polar, dt
        self._rng = np.random.default_rng([seed, glider_index])
        self._normals, self._next = self._rng.standard_normal(NORMALS_BLOCK).tolist(), 0
        self._gps_error = complex(self._normal(), self._normal()) * noise.gps_error_m
        self._gps_keep = math.exp(-dt / noise.gps_correlation_s)
        self._gps_walk = math.sqrt(1.0 - self._gps_keep ** 2) * noise.gps_error_m     # keeps the error's variance
        self._wind_keep = math.exp(-dt / noise.wind_filter_s)
        self._airspeed = self._wind = None
        self._vario_sum, self._airspeed_sum, self._count = 0.0, 0.0, 0

    def _normal(self) -> float:
        if self._next == NORMALS_BLOCK:
            self._normals, self._next = self._rng.standard_normal(NORMALS_BLOCK).tolist(), 0
        self._next += 1
        return self._normals[self._next - 1]

    def read(self, state: State, position: complex) -> Reading:
        """Measure the true state (``position`` its local x + iy); call once per ``dt``."""
        n, normal = self.noise, self._normal
        self._gps_error = self._gps_keep * self._gps_error + self._gps_walk * complex(normal(), normal())
        ground = state.ground_velocity + n.gps_velocity_noise_mps * complex(normal(), normal())
        airspeed = state.airspeed_mps + n.airspeed_noise_mps * normal()
        true_speed = state.airspeed_mps
        previous = self._airspeed if self._airspeed is not None else true_speed
        self._airspeed = true_speed
        vario = state.climb_mps + true_speed * (true_speed - previous) / (G * self.dt) + n.vario_noise_mps * normal()
        air = airspeed * cmath.exp(1j * (math.pi / 2 - state.heading_rad))      # compass heading to the math frame
        measured_wind = ground - air
        self._wind = measured_wind if self._wind is None else (
            self._wind_keep * self._wind + (1.0 - self._wind_keep) * measured_wind)
        self._vario_sum += vario
        self._airspeed_sum += airspeed
        self._count += 1
        return Reading(state.t, position + self._gps_error, ground, airspeed, state.height_m, state.bank_rad, vario,
                       self._wind)

    def netto_since_last(self, bank_rad: float) -> float:
        """The netto reading averaged since the last call (or ``restart_netto``): the mean vario plus the polar's
        sink at the mean airspeed and this bank (the air's vertical motion where the glider flew meanwhile);
        NaN when nothing was read since."""
        if not self._count:
            return math.nan
        vario, airspeed = self._vario_sum / self._count, self._airspeed_sum / self._count
        self.restart_netto()
        return vario + float(self.polar.sink(airspeed, abs(bank_rad)))

    def restart_netto(self) -> None:
        """Start the netto average afresh (on entering a thermal: the cruise before it is not its lift)."""
        self._vario_sum, self._airspeed_sum, self._count = 0.0, 0.0, 0
