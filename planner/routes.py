"""The route types: what EPP produces, what plan.json stores and what the flight follows — one definition.

A glider's route is a chain of legs, each a PH quintic from one point of its sequence to the next (the start,
then its waypoints, then ``goal``). Arc length along the whole route, s, is how every later stage (the flight's
progress, the energy models, the recordings) locates a point on it.

A route planned under the physical model carries its prediction (``RoutePrediction``: the heights leg by leg and
thermal by thermal, which ``planner.prediction`` computes and plan.json stores).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planner.ph.quintic import PHQuintic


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
class LegPrediction:
    airspeed_mps: float
    time_s: float
    start_height_m: float
    end_height_m: float
    lowest_height_m: float
    lift_m: float                # height the air's updraft gave on the way (already in end_height_m)

    @property
    def height_loss_m(self) -> float:
        return self.start_height_m - self.end_height_m


@dataclass(frozen=True)
class ThermalPrediction:
    id: str
    entry_height_m: float
    climb_mps: float             # mean achievable climb over the gain (0 when none)
    gain_m: float
    time_s: float
    exit_at: tuple[float, float]  # the drifted centre at the exit height: where the next leg starts

    @property
    def exit_height_m(self) -> float:
        return self.entry_height_m + self.gain_m


@dataclass(frozen=True)
class RoutePrediction:
    start_height_m: float
    legs: tuple[LegPrediction, ...]
    thermals: tuple[ThermalPrediction, ...]
    arrival_height_m: float      # at ARRIVAL_RADIUS_M from the goal
    lowest_height_m: float       # over the whole route, the arrival included
    time_s: float                # cruise and circling
    #: (s, height) along the route, a climb a step at its s; not stored in plan.json (``height_profile``)
    profile: tuple[np.ndarray, np.ndarray] | None = field(default=None, compare=False, repr=False)

    def thermal(self, thermal_id: str) -> ThermalPrediction:
        return next(t for t in self.thermals if t.id == thermal_id)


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
