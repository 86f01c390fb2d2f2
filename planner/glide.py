"""An aircraft's glide performance from its measured polar (``aircraft/<name>/polar.toml``): sink rate at any
airspeed and bank, and the speed to fly for the best glide over the ground in a wind.

sink(V, phi) = straight sink measured at V (interpolated in the polar's straight table)
               x the parabolic polar's turn factor 1 + c kappa^2 (``turn_sink_coefficient``)
               x the turn table's correction at phi,
where the correction is the ratio of measured to so-predicted sink at each bank of the turn table, interpolated
in bank (1.00 for our model, up to 1.16 for sgs126 at 45 deg, which holds opposite aileron and some slip).
"""
from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np

from planner.flight_mechanics import G, turn_sink_coefficient

SPEED_SAMPLES = 241        # airspeeds tried across the straight table for the speed to fly


class GlidePolar:
    def __init__(self, polar: dict):
        self.polar = polar
        self.table_speeds = np.array([p["speed_mps"] for p in polar["straight"]], dtype=float)
        self.table_sinks = np.array([p["sink_mps"] for p in polar["straight"]], dtype=float)
        self.best_glide_speed_mps = float(polar["best_glide_speed_mps"])
        banks, ratios = [0.0], [1.0]
        for turn in polar["turn"]:
            bank = np.radians(turn["bank_deg"])
            banks.append(bank)
            ratios.append(turn["sink_mps"] / self.uncorrected_sink(turn["speed_mps"], bank))
        self.turn_banks, self.turn_ratios = np.array(banks), np.array(ratios)
        self._speeds = np.linspace(self.table_speeds[0], self.table_speeds[-1], SPEED_SAMPLES)
        self._straight = np.interp(self._speeds, self.table_speeds, self.table_sinks)
        self._tables = (self.table_speeds.tolist(), self.table_sinks.tolist(), self.turn_banks.tolist(),
                        self.turn_ratios.tolist())

    def uncorrected_sink(self, speed: float, bank_rad):
        return self._in_turn(np.interp(speed, self.table_speeds, self.table_sinks), speed, np.tan(bank_rad))

    def _in_turn(self, straight_sink, speed: float, tan_bank):
        """The straight sink times the parabolic polar's turn factor 1 + c kappa^2, kappa = g tan(phi) / V^2
        (numpy's arrays and scalars or plain floats alike)."""
        curvature = G * tan_bank / speed ** 2
        return straight_sink * (1.0 + turn_sink_coefficient(self.polar, speed) * curvature ** 2)

    def sink(self, speed: float, bank_rad):
        """Sink rate (m/s, positive down) at this true airspeed and bank (vectorised over bank). One float speed
        and bank take the same arithmetic in plain floats, in 1.6 us instead of 10-13: the autopilot's netto asks
        once per thermalling tick, and numpy's per-call cost was a quarter of that tick. It equals numpy's bit for
        bit where numpy's tangent is the C library's (numpy's AVX-512 builds have their own)."""
        if isinstance(bank_rad, float) and isinstance(speed, int | float):
            return self._sink_of_floats(float(speed), bank_rad)
        correction = np.interp(np.abs(bank_rad), self.turn_banks, self.turn_ratios)
        return self.uncorrected_sink(speed, bank_rad) * correction

    def _sink_of_floats(self, speed: float, bank_rad: float) -> float:
        speeds, sinks, banks, ratios = self._tables
        uncorrected = self._in_turn(interp_float(speed, speeds, sinks), speed, math.tan(bank_rad))
        return uncorrected * interp_float(abs(bank_rad), banks, ratios)

    def speed_to_fly(self, tailwind_mps: float, crosswind_mps: float = 0.0) -> float:
        """The airspeed of the best glide over the ground along a track with this wind (MacCready with zero
        expected climb, as ArduPilot's SpeedToFly: faster into a headwind, slower downwind): the V of the
        straight table's range that maximises ground speed / sink, the ground speed from the wind triangle."""
        across = min(abs(crosswind_mps), 0.999 * float(self._speeds[-1]))
        ground = tailwind_mps + np.sqrt(np.maximum(self._speeds ** 2 - across ** 2, 0.0))
        ratio = np.where(ground > 0, ground / self._straight, -np.inf)
        return float(self._speeds[int(np.argmax(ratio))])


    def glide_height(self, track: complex, wind: complex, airspeed: float) -> float:
        """Height a straight glide along ``track`` (from here to there, m) needs at this airspeed in ``wind``
        (m/s, the air's motion), counting no lift: the glider crabs into the crosswind, its ground speed along the
        track is the tailwind plus sqrt(V^2 - crosswind^2), and it sinks at the straight sink at V. Infinite when
        the wind beats the glider (a crosswind at or above the airspeed, or no ground speed left along the track)."""
        distance = abs(track)
        if distance == 0.0:
            return 0.0
        relative = wind * (track / distance).conjugate()
        if abs(relative.imag) >= airspeed:
            return math.inf
        ground = relative.real + math.sqrt(airspeed ** 2 - relative.imag ** 2)
        if ground <= 0.0:
            return math.inf
        return distance * float(self.sink(float(airspeed), 0.0)) / ground

    def final_glide(self, track: complex, wind: complex) -> tuple[float, float]:
        """(height m, airspeed m/s) of a final glide along ``track`` in ``wind`` at the speed to fly for the wind's
        components along and across the track (``glide_height`` at ``speed_to_fly``)."""
        if track == 0:
            return 0.0, self.best_glide_speed_mps
        relative = wind * (track / abs(track)).conjugate()
        airspeed = self.speed_to_fly(relative.real, relative.imag)
        return self.glide_height(track, wind, airspeed), airspeed


def interp_float(x: float, xs: list[float], ys: list[float]) -> float:
    """``np.interp(x, xs, ys)`` for one float and a finite table of floats, xs increasing, bit for bit: its one-
    point table, its clamping to the end values, its exact hit on a sample, its formula slope * (x - xs[j]) +
    ys[j], and NaN for NaN."""
    if len(xs) == 1:
        return ys[0]
    if math.isnan(x):
        return x
    if x >= xs[-1]:
        return ys[-1]
    if x < xs[0]:
        return ys[0]
    j = bisect_right(xs, x) - 1
    if xs[j] == x:
        return ys[j]
    slope = (ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j])
    return slope * (x - xs[j]) + ys[j]
