"""Thermal centring: an extended Kalman filter on the netto variometer, in the spirit of ArduSoar (Tabor, Guilliard
and Kolobov, IROS 2018; ArduPilot ``AP_Soaring/ExtendedKalmanFilter``), written here with numpy.

State x = [W, R, cx, cy]: a Gaussian thermal of peak W (m/s) and radius R (m) centred at (cx, cy). The glider at
p measures netto z = W exp(-|c - p|^2 / R^2) + noise, with Jacobian

    dz/dW = e,  dz/dR = 2 W d^2 / R^3 e,  dz/dc = -2 W (c - p) / R^2 e,    e = exp(-d^2 / R^2).

Prediction moves the centre by its drift (the thermal's centre at the glider's height moves as the glider climbs
through a column that leans downwind: wind x climb / rise rate) and adds process noise; R stays above a floor
(ArduPilot keeps it above 40 m) and W above zero.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from sim.params import CentringGains


class ThermalEstimate(NamedTuple):
    strength_mps: float          # peak W of the Gaussian model
    radius_m: float              # R
    centre: complex              # x + iy, m


class ThermalEKF:
    """The estimate of one thermal, from a prior (forecast or where lift was felt) and netto readings."""

    def __init__(self, gains: CentringGains, prior: ThermalEstimate, centre_sd_m: float | None = None):
        self.gains = gains
        self.x = np.array([prior.strength_mps, max(prior.radius_m, gains.min_radius_m), prior.centre.real,
                           prior.centre.imag])
        centre_sd = gains.initial_centre_sd_m if centre_sd_m is None else centre_sd_m
        self.P = np.diag([gains.initial_strength_sd_mps ** 2, gains.initial_radius_sd_m ** 2, centre_sd ** 2,
                          centre_sd ** 2])
        self.q = np.array([gains.strength_walk_mps, gains.radius_walk_m, gains.centre_walk_m,
                           gains.centre_walk_m]) ** 2
        self.updates = 0

    @property
    def estimate(self) -> ThermalEstimate:
        w, r, x, y = self.x.tolist()
        return ThermalEstimate(w, r, complex(x, y))

    def predict(self, drift: complex, dt: float) -> None:
        """Move the centre by ``drift`` (m/s) over ``dt`` and grow the uncertainty by the process noise."""
        self.x[2] += drift.real * dt
        self.x[3] += drift.imag * dt
        self.P[np.diag_indices(4)] += self.q * dt

    def expected(self, position: complex) -> float:
        """The netto the estimate predicts at ``position``."""
        w, r, x, y = self.x.tolist()
        return w * math.exp(-((x - position.real) ** 2 + (y - position.imag) ** 2) / r ** 2)

    def update(self, position: complex, netto_mps: float) -> None:
        """Fold one netto reading taken at ``position`` into the estimate (a scalar Kalman update)."""
        w, r, x, y = self.x.tolist()
        dx, dy = x - position.real, y - position.imag
        d2 = dx * dx + dy * dy
        e = math.exp(-d2 / (r * r))
        h = np.array([e, 2.0 * w * d2 / r ** 3 * e, -2.0 * w * dx / (r * r) * e, -2.0 * w * dy / (r * r) * e])
        ph = self.P @ h
        innovation_var = float(h @ ph) + self.gains.measurement_noise_mps ** 2
        gain = ph / innovation_var
        self.x += gain * (netto_mps - w * e)
        self.P -= np.outer(gain, ph)
        self.P = 0.5 * (self.P + self.P.T)
        self.x[0] = max(self.x[0], 0.0)
        self.x[1] = max(self.x[1], self.gains.min_radius_m)
        self.updates += 1

    def climb_on_circle(self, radius_m: float, circling_sink_mps: float) -> float:
        """The climb the estimate promises on a circle of ``radius_m`` around its centre."""
        w, r = self.x[0], self.x[1]
        return float(w * math.exp(-(radius_m / r) ** 2) - circling_sink_mps)
