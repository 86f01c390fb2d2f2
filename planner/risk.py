"""The risk of a plan: final glides, the safe landing within reach at each waypoint, and the chance each glider
reaches its goal in a forecast that may be wrong.

* A **final glide** is straight, at one airspeed, in the forecast wind, counting no lift (no thermal, no lift met
  on the way): the height it needs is distance x sink / ground speed (the physical model), or distance / glide
  ratio (the thesis's bookkeeping).
* A **fallback** of a waypoint is the safe landing — the glider's goal or a landing field — that a final glide
  from the planned height on arriving there (before any climb) reaches with the most height to spare above the
  reserve. A field is glided to its centre (a landing anywhere within its radius counts, so this is on the safe
  side).
* The **goal probability** is analytic (a product over the climbs the route needs, see
  :func:`goal_probability`), microseconds per route.

:func:`with_risk` is the planning pipeline's last step: it attaches the assessment to the plan and, with
``[planner] risk = "safe"`` or ``min_goal_probability``, plans gliders again alone with fewer interest points.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Callable

from planner.aircraft import autopilot_parameter, load_polar
from planner.energy import planned_gain, start_height_m
from planner.glide import GlidePolar
from planner.plans import Fallback, GliderRisk, Plan, PlanRisk, Visits

if TYPE_CHECKING:
    from planner.routes import GliderRoute
    from planner.scenario import Glider, Scenario

# --- final glide ---------------------------------------------------------------------------------------
def final_glide_height(polar: GlidePolar, here: complex, target: complex, wind: complex, airspeed: float) -> float:
    """Height a straight glide from ``here`` to ``target`` needs at this airspeed in this wind, counting no lift
    (``GlidePolar.glide_height``)."""
    return polar.glide_height(target - here, wind, airspeed)


class FinalGlide:
    """The final glide of one scenario under its energy model: the physical model's (speed to fly along each
    track, or the fixed cruise speed), or the thesis's distance / glide ratio."""

    def __init__(self, scenario: Scenario):
        self.settings = scenario.planner
        self.physical = self.settings.energy_model == "physical"
        self.polar = GlidePolar(load_polar(scenario.aircraft)) if self.physical else None
        self.wind = complex(*scenario.environment.wind_mps)

    def height(self, here: complex, target: complex) -> float:
        if not self.physical:
            return abs(target - here) / self.settings.glide_ratio
        if self.settings.speed_to_fly:
            return self.polar.final_glide(target - here, self.wind)[0]
        return self.polar.glide_height(target - here, self.wind, self.settings.cruise_speed_mps)


# --- the planned heights along a route -------------------------------------------------------------------
@dataclass(frozen=True)
class RouteHeights:
    """A route's planned heights: ``points`` and ``arrivals`` at the start and each leg's end (before any climb
    there), ``lowest`` the lowest height of each leg, ``gains`` the planned climb at each leg's end (0 but at a
    thermal)."""

    ids: tuple[str, ...]
    points: tuple[complex, ...]
    arrivals: tuple[float, ...]
    lowest: tuple[float, ...]
    gains: tuple[float, ...]


def route_heights(scenario: Scenario, route: GliderRoute) -> RouteHeights:
    """The planned heights of a route: the physical model's prediction (computed if the route has none), or the
    thesis's bookkeeping (start height less arc length / glide ratio, each planned gain credited at its thermal)."""
    glider = scenario.glider(route.id)
    points = (complex(route.legs[0].curve.p0),) + tuple(complex(leg.curve.control_points()[-1]) for leg in route.legs)
    ids = (route.id,) + tuple(leg.end_id for leg in route.legs)
    if scenario.planner.energy_model == "physical":
        return _predicted_heights(scenario, route, glider, ids, points)
    thermals = {t.id for t in scenario.thermals}
    height, arrivals, gains = start_height_m(scenario, glider), [start_height_m(scenario, glider)], []
    for leg in route.legs:
        height -= leg.arc_length_m / scenario.planner.glide_ratio
        gain = planned_gain(scenario, leg.end_id) if leg.end_id in thermals else 0.0
        arrivals.append(height)
        gains.append(gain)
        height += gain
    return RouteHeights(ids, points, tuple(arrivals), tuple(arrivals[1:]), tuple(gains))


def _predicted_heights(scenario: Scenario, route: GliderRoute, glider: Glider, ids, points) -> RouteHeights:
    prediction = route.prediction
    if prediction is None:
        from planner.prediction import Forecast  # local: only for a route read without its prediction

        prediction = Forecast(scenario).predict(route, glider)
    climbs = iter(prediction.thermals)
    thermals = {t.id for t in scenario.thermals}
    gains = tuple(next(climbs).gain_m if leg.end_id in thermals else 0.0 for leg in route.legs)
    return RouteHeights(ids, points, (prediction.start_height_m,) + tuple(p.end_height_m for p in prediction.legs),
                        tuple(p.lowest_height_m for p in prediction.legs), gains)


# --- fallbacks -------------------------------------------------------------------------------------------
def landings(scenario: Scenario, glider: Glider) -> list[tuple[str, complex]]:
    """The safe landings of a glider: its goal, then the scenario's landing fields."""
    return [("goal", complex(*glider.goal))] + [(f.id, complex(*f.at)) for f in scenario.landing_fields]


def best_fallback(glide: FinalGlide, here: complex, height: float, reserve: float,
                  places: list[tuple[str, complex]]) -> Fallback | None:
    """The landing a final glide from here reaches with the most height above the reserve (None: none at all)."""
    margins = [(height - reserve - glide.height(here, at), name) for name, at in places]
    margin, name = max(margins, key=lambda m: m[0])
    return Fallback(name, margin) if math.isfinite(margin) else None


def fallbacks(scenario: Scenario, plan: Plan) -> dict[str, tuple[Fallback | None, ...]]:
    """Per glider, the fallback at its start and on arriving at each waypoint of its route (the goal last),
    from the planned height there before any climb, counting no thermal."""
    glide, reserve = FinalGlide(scenario), scenario.planner.reserve_m
    return {route.id: _route_fallbacks(scenario, glide, route_heights(scenario, route), reserve)
            for route in plan.routes.gliders}


def _route_fallbacks(scenario: Scenario, glide: FinalGlide, heights: RouteHeights, reserve: float):
    places = landings(scenario, scenario.glider(heights.ids[0]))
    return tuple(best_fallback(glide, here, height, reserve, places)
                 for here, height in zip(heights.points, heights.arrivals))


# --- goal probability ------------------------------------------------------------------------------------
def search_radius_m(aircraft: str) -> float:
    """How far from a thermal's forecast centre the autopilot's search looks (``centring.search_radius_m``)."""
    return autopilot_parameter(aircraft, "centring", "search_radius_m")


def goal_probability(scenario: Scenario, plan: Plan, glider: str, confirmed: set[str] | frozenset = frozenset()) -> float:
    """The chance the glider reaches its goal with its reserve, estimated analytically.

    A climb is *needed* when, without its gain, the rest of the route (the legs after it, later climbs as
    planned) would fall below the reserve; the route needs the fraction f = 1 - slack / gain of it, where slack is
    how far the rest stays above the reserve (at most the whole gain). A needed climb succeeds with probability

        exists_probability
        x P(the thermal lies within the search radius of its forecast place): the offset is Rayleigh-distributed
          with ``position_sigma_m`` its root-mean-square, so P = 1 - exp(-r^2 / sigma^2)
        x P(its strength factor, normal with mean 1 and sd ``strength_sigma``, is at least f): the gain is taken
          to scale with the strength.

    A confirmed thermal (found in flight; a replan passes them) counts as 1, and so does a climb not needed.

    Assumptions: the thermals' existence, places and strengths are independent of one another; each needed
    climb is judged with every other climb giving its planned gain (no compounding of two weak climbs); the
    route as planned holds its reserve; the search is assumed to have the height and time to reach its radius.
    """
    route = plan.route(glider)
    heights = route_heights(scenario, route)
    thermals = {t.id: t for t in scenario.thermals}
    radius = None
    probability = 1.0
    for k, (leg, gain) in enumerate(zip(route.legs, heights.gains)):
        if gain <= 0.0 or leg.end_id in confirmed:
            continue
        slack = min(heights.lowest[k + 1:], default=math.inf) - scenario.planner.reserve_m
        needed = min(1.0 - slack / gain, 1.0)
        if needed <= 0.0:
            continue
        thermal = thermals[leg.end_id]
        sigma = thermal.position_sigma_m
        if sigma > 0.0 and radius is None:
            radius = search_radius_m(scenario.aircraft)
        found = 1.0 if sigma <= 0.0 else -math.expm1(-(radius / sigma) ** 2)
        probability *= thermal.exists_probability * found * strong_enough(needed, thermal.strength_sigma)
    return probability


def strong_enough(fraction: float, sigma: float) -> float:
    """P(S >= fraction) for a strength factor S normal with mean 1 and standard deviation sigma (sigma 0: S = 1)."""
    if sigma <= 0.0:
        return 1.0 if fraction <= 1.0 else 0.0
    return 0.5 * math.erfc((fraction - 1.0) / (sigma * math.sqrt(2.0)))


def assess(scenario: Scenario, plan: Plan, confirmed: set[str] | frozenset = frozenset(),
           unmet: tuple[str, ...] = ()) -> PlanRisk:
    """The risk of a plan with routes: each glider's goal probability and fallbacks."""
    backs = fallbacks(scenario, plan)
    gliders = tuple(GliderRisk(r.id, goal_probability(scenario, plan, r.id, confirmed), backs[r.id])
                    for r in plan.routes.gliders)
    return PlanRisk(risk_mode(scenario), min_goal_probability(scenario), gliders, unmet)


def risk_mode(scenario: Scenario) -> str:
    return scenario.planner.risk


def min_goal_probability(scenario: Scenario) -> float | None:
    return scenario.planner.min_goal_probability


def risk_lines(plan: Plan) -> list[str]:
    """The plan's risk for people: each glider's goal probability and where it has no safe landing in reach."""
    risk = plan.risk
    floor = "" if risk.min_goal_probability is None else f", min_goal_probability {risk.min_goal_probability:g}"
    lines = [f"risk: {risk.mode}{floor}"]
    for g in risk.gliders:
        route = plan.route(g.id)
        names = ["start"] + [leg.end_id for leg in route.legs]
        short = [name for name, f in zip(names, g.fallbacks) if f is None or not f.in_reach]
        reach = f"no safe landing in final glide with the reserve at {', '.join(short)}" if short else \
            "a safe landing in final glide with the reserve everywhere"
        lines.append(f"  {g.id:>8}: goal probability {g.goal_probability:.3f}   {reach}")
    for glider_id in risk.unmet:
        lines.append(f"  no plan of {glider_id} reaches min_goal_probability {risk.min_goal_probability:g}: it keeps "
                     f"its plan of highest goal probability ({risk.glider(glider_id).goal_probability:.3f})")
    return lines


# --- planning for risk -----------------------------------------------------------------------------------
Replanner = Callable[["Scenario"], "Plan"]


def with_risk(scenario: Scenario, plan: Plan, replan: Replanner, confirmed: set[str] | frozenset = frozenset()) -> Plan:
    """The plan with its risk assessed; under ``risk = "safe"`` or ``min_goal_probability`` each glider is first
    planned again alone (``replan`` plans a scenario without this step) with fewer interest points where that
    gives it a higher goal probability (see :func:`_safer`)."""
    if plan.routes is None:
        return plan
    floor, safe = min_goal_probability(scenario), risk_mode(scenario) == "safe"
    unmet = []
    if safe or floor is not None:
        for glider in scenario.gliders:
            plan, met = _safer(scenario, plan, glider, replan, confirmed)
            if not met:
                unmet.append(glider.id)
    return replace(plan, risk=assess(scenario, plan, confirmed, tuple(unmet)))


def _safer(scenario: Scenario, plan: Plan, glider: Glider, replan: Replanner, confirmed) -> tuple[Plan, bool]:
    """The glider's plan under the risk setting, and whether it meets ``min_goal_probability``.

    Interest points are dropped one at a time, the lowest score first (ties: the one whose removal saves the most
    straight-line distance), and the glider planned again alone on the rest, its teammates' thermals kept in the
    air but giving it no climb. With ``min_goal_probability`` the first plan that meets it is taken; under
    ``risk = "safe"`` the plan of highest goal probability of the whole chain (ties: the most interest points).
    Where none meets ``min_goal_probability`` the plan of highest goal probability is kept."""
    floor, safe = min_goal_probability(scenario), risk_mode(scenario) == "safe"
    best, best_p = plan, goal_probability(scenario, plan, glider.id, confirmed)
    current, p = best, best_p
    while (safe and p < 1.0) or (not safe and p < floor):
        points = _interest_points(scenario, current, glider.id)
        if not points:
            break
        kept = [ip for ip in points if ip.id != _first_to_drop(points, scenario, current, glider).id]
        try:
            current = splice(scenario, current, replan(alone(scenario, current, glider, kept)))
        except ValueError:              # planning's InfeasibleScenario and the scenario's errors alike
            break
        p = goal_probability(scenario, current, glider.id, confirmed)
        if p > best_p:
            best, best_p = current, p
    return best, floor is None or best_p >= floor


def _interest_points(scenario: Scenario, plan: Plan, glider_id: str):
    visited = set(plan.visits.glider(glider_id).waypoints)
    return [ip for ip in scenario.interest_points if ip.id in visited]


def _first_to_drop(points, scenario: Scenario, plan: Plan, glider: Glider):
    """The interest point to drop first: the lowest score; of equal scores the one whose removal shortens the
    straight-line route most."""
    places = {w.id: complex(*w.at) for w in scenario.waypoints} | {"goal": complex(*glider.goal)}
    sequence = (glider.id, *plan.visits.glider(glider.id).sequence)
    places[glider.id] = complex(*glider.start)

    def saving(ip) -> float:
        k = sequence.index(ip.id)
        before, after = places[sequence[k - 1]], places[sequence[k + 1]]
        return abs(places[ip.id] - before) + abs(after - places[ip.id]) - abs(after - before)

    return min(points, key=lambda ip: (ip.score, -saving(ip)))


def alone(scenario: Scenario, plan: Plan, glider: Glider, interest_points) -> Scenario:
    """The scenario of one glider with these interest points; its teammates' thermals stay in the air (they are
    the same air) but give no climb, so it plans none there (a thermal serves one glider)."""
    taken = {w for g in plan.visits.gliders if g.id != glider.id for w in g.waypoints}
    thermals = tuple(replace(t, gain_m=0.0 if t.gain_m is not None else None, energy_m=0.0) if t.id in taken else t
                     for t in scenario.thermals)
    return replace(scenario, gliders=(glider,), interest_points=tuple(interest_points), thermals=thermals)


def splice(scenario: Scenario, plan: Plan, single: Plan) -> Plan:
    """The team's plan with one glider's visits and route taken from its own plan (``single``)."""
    mine, route = single.visits.gliders[0], single.routes.gliders[0]
    old = plan.visits.glider(mine.id)
    gliders = tuple(mine if g.id == mine.id else g for g in plan.visits.gliders)
    visited = {w for g in gliders for w in g.waypoints}
    unvisited = tuple(ip for ip in scenario.interest_points if ip.id not in visited)
    visits = Visits(gliders, tuple(ip.id for ip in unvisited), plan.visits.total_cost_m - old.cost_m + mine.cost_m,
                    plan.visits.stats, plan.visits.unit, math.fsum(ip.score for ip in scenario.interest_points
                                                                  if ip.id in visited),
                    math.fsum(ip.score for ip in unvisited))
    routes = replace(plan.routes, gliders=tuple(route if r.id == mine.id else r for r in plan.routes.gliders),
                     time_s=plan.routes.time_s + single.routes.time_s)
    return replace(plan, visits=visits, routes=routes)
