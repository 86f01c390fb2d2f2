"""Soaring tactics: the rules a glider flies by when the air is not what was forecast, in one place, used by the
autopilot (``sim.autopilot``) and the replanner (``sim.replanning``). They are the rules real pilots fly by
(XCSoar's final-glide calculator and its landables in reach; ArduSoar's exit rules in ``AP_Soaring``):

* keep a safe landing — the goal, or a landing field — in final-glide reach with the reserve;
* *search* a thermal only down to the height at which the best such landing stops being in reach with the
  reserve; where none is in reach, down to the reserve;
* *keep going home* while the goal is in reach above the ground, even when the plan's prediction dips below the
  reserve, rather than divert to a thermal nobody has confirmed;
* *land out* at the best field in reach when neither the goal nor any thermal ahead is.

A final glide is a straight glide in the measured wind at the polar's speed to fly for it
(``planner.GlidePolar.final_glide``: MacCready with no climb expected), counting no thermal.
Nothing here reads JSBSim or the actual air: a rule is given a position, a height and a wind, and answers.
"""
from __future__ import annotations

from dataclasses import dataclass

from planner import GlidePolar, Glider, Scenario


@dataclass(frozen=True)
class SafeLanding:
    """The goal or a landing field: where a glider may land safely, and the circle that counts as over it."""

    id: str
    at: complex
    radius_m: float
    is_goal: bool = False


@dataclass(frozen=True)
class Reach:
    """A safe landing as seen from here: the height a final glide to it needs, and what is left above the
    reserve (negative: out of reach with the reserve)."""

    landing: SafeLanding
    needed_m: float
    margin_m: float


class Tactics:
    """One glider's rules: its polar, its reserve, its goal and the scenario's landing fields."""

    def __init__(self, polar: GlidePolar, reserve_m: float, goal: SafeLanding, fields: tuple[SafeLanding, ...] = ()):
        self.polar, self.reserve_m, self.goal, self.fields = polar, reserve_m, goal, fields

    @classmethod
    def of(cls, scenario: Scenario, glider: Glider, polar: GlidePolar, capture_radius_m: float) -> Tactics:
        goal = SafeLanding("goal", complex(*glider.goal), capture_radius_m, is_goal=True)
        fields = tuple(SafeLanding(f.id, complex(*f.at), f.radius_m) for f in scenario.landing_fields)
        return cls(polar, scenario.planner.reserve_m, goal, fields)

    # --- final glides --------------------------------------------------------------------------------------
    def needed_m(self, here: complex, there: complex, wind: complex) -> float:
        """The height a final glide from here to there needs in this wind (no reserve)."""
        return self.polar.final_glide(there - here, wind)[0]

    def reach(self, landing: SafeLanding, here: complex, height_m: float, wind: complex) -> Reach:
        needed = self.needed_m(here, landing.at, wind)
        return Reach(landing, needed, height_m - needed - self.reserve_m)

    def best_fallback(self, here: complex, height_m: float, wind: complex) -> Reach | None:
        """The safe landing with the most height to spare, if one is in reach with the reserve (the goal wins a
        tie: it is where the glider is going)."""
        reaches = [self.reach(landing, here, height_m, wind) for landing in (self.goal, *self.fields)]
        best = max(reaches, key=lambda r: r.margin_m)
        return best if best.margin_m >= 0.0 else None

    def goal_in_reach(self, here: complex, height_m: float, wind: complex, with_reserve: bool = True) -> bool:
        """Is the goal in final-glide reach, with the reserve (or, ``with_reserve`` off, above the ground)?"""
        spare = height_m - self.needed_m(here, self.goal.at, wind)
        return spare >= (self.reserve_m if with_reserve else 0.0)

    # --- the rules -----------------------------------------------------------------------------------------
    def search_floor(self, here: complex, height_m: float, wind: complex) -> float:
        """The height a thermal's search must not go below: where the best safe landing in reach stops being in
        reach with the reserve; the reserve itself when none is in reach (the thermal is the only way on, and a
        search down to the reserve is its best chance)."""
        best = self.best_fallback(here, height_m, wind)
        return self.reserve_m + (best.needed_m if best is not None else 0.0)

    def outlanding(self, here: complex, height_m: float, wind: complex, thermals_ahead: list[complex]) -> SafeLanding | None:
        """The field to land at, when neither the goal nor any thermal ahead is in reach above the ground: the one
        in reach with the most height to spare (None: keep going, or no field is in reach)."""
        if self.goal_in_reach(here, height_m, wind, with_reserve=False):
            return None
        if any(self.needed_m(here, at, wind) <= height_m for at in thermals_ahead):
            return None
        return self.best_field(here, height_m, wind)

    def best_field(self, here: complex, height_m: float, wind: complex) -> SafeLanding | None:
        """The field in final-glide reach above the ground with the most height to spare (None: none)."""
        reaches = [self.reach(field, here, height_m, wind) for field in self.fields]
        reachable = [r for r in reaches if r.margin_m + self.reserve_m >= 0.0]
        return max(reachable, key=lambda r: r.margin_m).landing if reachable else None

    def over(self, landing: SafeLanding, here: complex) -> bool:
        return abs(here - landing.at) <= landing.radius_m


def field_at(fields: tuple[SafeLanding, ...], here: complex) -> SafeLanding | None:
    """The field whose circle the glider is in (the nearest, where circles overlap)."""
    inside = [f for f in fields if abs(here - f.at) <= f.radius_m]
    return min(inside, key=lambda f: abs(here - f.at)) if inside else None
