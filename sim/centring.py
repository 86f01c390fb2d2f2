"""Thermal centring: an extended Kalman filter on the netto variometer, in the spirit of ArduSoar (Tabor, Guilliard
and Kolobov, IROS 2018; ArduPilot ``AP_Soaring/ExtendedKalmanFilter``), written here in plain floats.

State x = [W, R, cx, cy]: a Gaussian thermal of peak W (m/s) and radius R (m) centred at (cx, cy). The glider at
p measures netto z = W exp(-|c - p|^2 / R^2) + noise, with Jacobian

    dz/dW = e,  dz/dR = 2 W d^2 / R^3 e,  dz/dc = -2 W (c - p) / R^2 e,    e = exp(-d^2 / R^2).

Prediction moves the centre by its drift (the thermal's centre at the glider's height moves as the glider climbs
through a column that leans downwind: wind x climb / rise rate) and adds process noise; R stays above a floor
(ArduPilot keeps it above 40 m) and W above zero.

The arithmetic is written out in floats, each sum left to right, not as numpy matrix products, for two reasons
measured here: at four states numpy's per-call cost was most of the filter's time (a predict and update took 44-72
us with numpy, 18-30 us written out, side by side on a loaded machine; an update now takes 5.8 us with the
covariance changed in place, 9.9 us building it anew), and numpy hands ``P @ h`` to BLAS, whose
kernel OpenBLAS picks by CPU and whose sums differed from a left-to-right sum in 17,137 of 20,000 random 4x4 cases.
The filter no longer depends on the BLAS kernel (the plan still does: docs/batches.md).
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
        self.x = [float(prior.strength_mps), float(max(prior.radius_m, gains.min_radius_m)),
                  float(prior.centre.real), float(prior.centre.imag)]
        centre_sd = gains.initial_centre_sd_m if centre_sd_m is None else centre_sd_m
        variances = (gains.initial_strength_sd_mps ** 2, gains.initial_radius_sd_m ** 2, centre_sd ** 2,
                     centre_sd ** 2)
        self.P = [[float(variances[i]) if i == j else 0.0 for j in range(4)] for i in range(4)]
        self.q = [float(sd) ** 2 for sd in (gains.strength_walk_mps, gains.radius_walk_m, gains.centre_walk_m,
                                            gains.centre_walk_m)]
        self.updates = 0

    @property
    def estimate(self) -> ThermalEstimate:
        w, r, x, y = self.x
        return ThermalEstimate(w, r, complex(x, y))

    @property
    def covariance(self) -> np.ndarray:
        """P as a 4x4 array (a copy, for inspection)."""
        return np.array(self.P)

    def predict(self, drift: complex, dt: float) -> None:
        """Move the centre by ``drift`` (m/s) over ``dt`` and grow the uncertainty by the process noise."""
        self.x[2] += drift.real * dt
        self.x[3] += drift.imag * dt
        for i, q in enumerate(self.q):
            self.P[i][i] += q * dt

    def expected(self, position: complex) -> float:
        """The netto the estimate predicts at ``position``."""
        w, r, x, y = self.x
        return w * math.exp(-((x - position.real) ** 2 + (y - position.imag) ** 2) / r ** 2)

    def update(self, position: complex, netto_mps: float) -> None:
        """Fold one netto reading taken at ``position`` into the estimate (a scalar Kalman update: gain
        K = P h / (h' P h + noise^2), x += K (z - h(x)), P -= K (P h)', then P made symmetric again)."""
        w, r, x, y = self.x
        dx, dy = x - position.real, y - position.imag
        d2 = dx * dx + dy * dy
        e = math.exp(-d2 / (r * r))
        h0, h1, h2, h3 = e, 2.0 * w * d2 / r ** 3 * e, -2.0 * w * dx / (r * r) * e, -2.0 * w * dy / (r * r) * e
        P = self.P
        ph = [p0 * h0 + p1 * h1 + p2 * h2 + p3 * h3 for p0, p1, p2, p3 in P]
        innovation_var = (h0 * ph[0] + h1 * ph[1] + h2 * ph[2] + h3 * ph[3]) + self.gains.measurement_noise_mps ** 2
        gain = [v / innovation_var for v in ph]
        innovation = netto_mps - w * e
        self.x = [xi + k * innovation for xi, k in zip(self.x, gain)]
        for i in range(4):              # P - K ph', each pair (i, j) and (j, i) set to the mean of the two, in place
            row, k, v = P[i], gain[i], ph[i]
            row[i] -= k * v
            for j in range(i + 1, 4):
                row[j] = P[j][i] = 0.5 * ((row[j] - k * ph[j]) + (P[j][i] - gain[j] * v))
        self.x[0] = max(self.x[0], 0.0)
        self.x[1] = max(self.x[1], self.gains.min_radius_m)
        self.updates += 1

    def climb_on_circle(self, radius_m: float, circling_sink_mps: float) -> float:
        """The climb the estimate promises on a circle of ``radius_m`` around its centre."""
        w, r = self.x[0], self.x[1]
        return float(w * math.exp(-(radius_m / r) ** 2) - circling_sink_mps)
