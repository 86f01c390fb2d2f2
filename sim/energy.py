"""The plan's energy model along a route, for comparison with the flown height: a straight glide at the
planned glide ratio over the planned arc length, with each planned thermal gain credited at its waypoint."""
from __future__ import annotations

import bisect

from planner.scenario import Scenario


def planned_gain(scenario: Scenario, thermal_id: str) -> float:
    """Height the plan expects at a thermal: gain_m, or its range over the glide ratio."""
    t = next(t for t in scenario.thermals if t.id == thermal_id)
    return t.gain_m if t.gain_m is not None else t.energy_m / scenario.planner.glide_ratio


class PlanEnergyModel:
    """Predicted height loss as a function of the arc length s flown along the planned route."""

    def __init__(self, scenario: Scenario, epp_glider: dict):
        self.glide_ratio = scenario.planner.glide_ratio
        thermals = {t.id for t in scenario.thermals}
        self.gain_at: list[float] = []          # arc length of each planned thermal (sorted)
        self.gains: list[float] = []            # cumulative gain credited from that arc length on
        s, total = 0.0, 0.0
        for leg in epp_glider["legs"]:
            s += leg["arc_length_m"]
            if leg["to"] in thermals:
                total += planned_gain(scenario, leg["to"])
                self.gain_at.append(s)
                self.gains.append(total)
        self.arc_length_m = epp_glider["arc_length_m"]

    def gained_by(self, s: float) -> float:
        k = bisect.bisect_right(self.gain_at, s + 1e-6)
        return self.gains[k - 1] if k else 0.0

    def predicted_loss_at(self, s: float) -> float:
        return s / self.glide_ratio - self.gained_by(s)

    @property
    def predicted_loss(self) -> float:
        return self.predicted_loss_at(self.arc_length_m)
