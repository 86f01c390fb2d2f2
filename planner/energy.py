"""The plan's energy models along a route, for comparison with the flown height.

* :class:`PlanEnergyModel` — the thesis's bookkeeping: a straight glide at the planned glide ratio over the
  planned arc length, with each planned thermal gain credited at its waypoint.
* :class:`TurnAwareModel` — ours: the measured polar's sink at the bank each PH curve's curvature needs,
  integrated along the curve.
"""
from __future__ import annotations

import bisect

import numpy as np

from planner.conversions import height_of_range
from planner.flight_mechanics import G
from planner.glide import GlidePolar
from planner.ph.quintic import PHQuintic
from planner.routes import GliderRoute
from planner.scenario import Glider, Scenario


def start_height_m(scenario: Scenario, glider: Glider) -> float:
    """Height above ground at the start: altitude_m, or the height a range of energy_m needs at the planned
    glide ratio, on top of the reserve."""
    if glider.altitude_m is not None:
        return glider.altitude_m
    return height_of_range(glider.energy_m, scenario.planner.reserve_m, scenario.planner.glide_ratio)


def planned_gain(scenario: Scenario, thermal_id: str) -> float:
    """Height the plan expects at a thermal: gain_m, or its range over the glide ratio."""
    t = next(t for t in scenario.thermals if t.id == thermal_id)
    return t.gain_m if t.gain_m is not None else t.energy_m / scenario.planner.glide_ratio


class PlanEnergyModel:
    """Predicted height loss as a function of the arc length s flown along the planned route."""

    def __init__(self, scenario: Scenario, route: GliderRoute):
        self.glide_ratio = scenario.planner.glide_ratio
        thermals = {t.id for t in scenario.thermals}
        self.gain_at: list[float] = []          # arc length of each planned thermal (sorted)
        self.gains: list[float] = []            # cumulative gain credited from that arc length on
        s, total = 0.0, 0.0
        for leg in route.legs:
            s += leg.arc_length_m
            if leg.end_id in thermals:
                total += planned_gain(scenario, leg.end_id)
                self.gain_at.append(s)
                self.gains.append(total)
        self.arc_length_m = route.arc_length_m

    def gained_by(self, s: float) -> float:
        k = bisect.bisect_right(self.gain_at, s + 1e-6)
        return self.gains[k - 1] if k else 0.0

    def predicted_loss_at(self, s: float) -> float:
        return s / self.glide_ratio - self.gained_by(s)

    @property
    def predicted_loss(self) -> float:
        return self.predicted_loss_at(self.arc_length_m)


class TurnAwareModel:
    """Sink at the planned cruise speed and at the bank that the PH curve's curvature needs (the polar's
    ``GlidePolar.sink``), integrated along the curve, from the measured polar. A test holds the model to the
    polar's straight and turn tables. The bank of a coordinated turn on curvature kappa is atan(V^2 kappa / g).
    """

    def __init__(self, polar: dict, cruise_speed_mps: float, samples_per_leg: int = 400):
        self.glide = GlidePolar(polar)
        self.samples = samples_per_leg
        self.speed = cruise_speed_mps

    def sink(self, bank_rad):
        return self.glide.sink(self.speed, bank_rad)

    def bank_for(self, curvature):
        return np.arctan(self.speed ** 2 * np.abs(curvature) / G)

    def leg_profile(self, curve: PHQuintic) -> tuple[np.ndarray, np.ndarray]:
        """(s, cumulative height loss) along one PH leg, by the trapezoidal rule on its own parameter."""
        t = np.linspace(0.0, 1.0, self.samples + 1)
        s = curve.arc_length_at(t)
        loss_per_metre = self.sink(self.bank_for(curve.curvature(t))) / self.speed
        loss = np.concatenate([[0.0], np.cumsum(0.5 * (loss_per_metre[1:] + loss_per_metre[:-1]) * np.diff(s))])
        return s, loss

    def leg_loss(self, curve: PHQuintic) -> float:
        return float(self.leg_profile(curve)[1][-1])

    def route_profile(self, route: GliderRoute) -> tuple[np.ndarray, np.ndarray]:
        """(s, cumulative cruise loss) along a whole route."""
        s_parts, loss_parts, s0, loss0 = [], [], 0.0, 0.0
        for leg in route.legs:
            s, loss = self.leg_profile(leg.curve)
            s_parts.append(s0 + s)
            loss_parts.append(loss0 + loss)
            s0, loss0 = s0 + leg.arc_length_m, loss0 + loss[-1]
        return np.concatenate(s_parts), np.concatenate(loss_parts)

    def straight_loss_per_metre(self) -> float:
        return float(self.sink(0.0)) / self.speed
