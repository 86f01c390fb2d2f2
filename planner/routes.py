"""The route types: what EPP produces, what plan.json stores and what the flight follows — one definition.

A glider's route is a chain of legs, each a PH quintic from one point of its sequence to the next (the start,
then its waypoints, then ``goal``). Arc length along the whole route, s, is how every later stage (the flight's
progress, the energy models, the recordings) locates a point on it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from planner.ph.quintic import PHQuintic

if TYPE_CHECKING:
    from planner.prediction import RoutePrediction


@dataclass(frozen=True)
class Violation:
    constraint: str      # "curvature", "end_point" or "curvature_continuity"
    value: float
    limit: float


@dataclass(frozen=True)
class Leg:
    start_id: str
    end_id: str
    curve: PHQuintic
    straight_line_m: float
    max_curvature: float          # certified upper bound of |kappa| over the whole leg
    violations: tuple[Violation, ...] = ()
    airspeed_mps: float | None = None    # the airspeed the leg is planned for (None: the cruise speed)

    @property
    def arc_length_m(self) -> float:
        return self.curve.arc_length()

    @property
    def feasible(self) -> bool:
        return not self.violations


@dataclass(frozen=True)
class GliderRoute:
    """One glider's PH route, with the planning pipeline's verdict on its energy: under the thesis's bookkeeping
    the VSP rule on the PH arc lengths (``margin_m``: range left at the goal), under the physical model the
    predicted heights (``prediction``; ``margin_m``: height above the reserve on arrival)."""

    id: str
    legs: tuple[Leg, ...]
    iterations: int
    message: str
    energy_feasible: bool = True
    margin_m: float = math.nan
    prediction: RoutePrediction | None = None

    @property
    def arc_length_m(self) -> float:
        return math.fsum(leg.arc_length_m for leg in self.legs)

    @property
    def straight_line_m(self) -> float:
        return math.fsum(leg.straight_line_m for leg in self.legs)

    @property
    def feasible(self) -> bool:
        return all(leg.feasible for leg in self.legs)

    def leg_starts(self) -> list[float]:
        """Arc length of the route at the start of each leg."""
        starts, s = [], 0.0
        for leg in self.legs:
            starts.append(s)
            s += leg.arc_length_m
        return starts


@dataclass(frozen=True)
class RoutePlan:
    gliders: tuple[GliderRoute, ...]
    kappa_max: float
    time_s: float
    energy_model: str = "thesis"

    @property
    def iterations(self) -> int:
        return sum(g.iterations for g in self.gliders)

    @property
    def feasible(self) -> bool:
        return all(g.feasible for g in self.gliders)

    def glider(self, glider_id: str) -> GliderRoute:
        return next(g for g in self.gliders if g.id == glider_id)
