"""The planning pipeline: a scenario in, a typed :class:`~planner.plans.Plan` out (VSP, then EPP), and what
people read of it (the printed summary, the reasons a plan cannot be flown).

Planning runs with the linear-algebra libraries pinned to one thread: SLSQP's matrices are tiny, threads only
contend (EPP took 2.0 s with two BLAS threads and 0.23 s with one), and a multi-threaded BLAS may sum in a
different order, so the plan would depend on the machine's thread settings (a Dask worker pins BLAS to one
thread, a process pool does not). With the pin, the same scenario gives the same plan.json bytes everywhere. The
pin reaches only the BLAS libraries already loaded, so this module imports scipy's optimiser (which brings its
own OpenBLAS) before any planning starts.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from threadpoolctl import threadpool_limits

from planner.aircraft import polar_speed_range
from planner.epp import plan_routes  # loads scipy's own BLAS now, so that the pin below reaches it too
from planner.plans import GliderVisits, Plan, Visits
from planner.prediction import Forecast
from planner.risk import risk_lines, with_risk
from planner.routes import GliderRoute
from planner.scenario import Scenario
from planner.vsp import SOLVERS, plan_visits
from planner.vsp.guard import check_size, memory_limit_bytes
from planner.vsp.heights import solve_in_height
from planner.vsp.problem import ProblemTooLarge, VisitPlan, VspProblem, plan_from_sequences

#: rounds of planning again on what the PH routes showed: under the physical model a glider's reserve raised by
#: what its route falls short of it, under the thesis's bookkeeping each leg flown costing its PH length
TIGHTENING_ROUNDS = 4
#: rounds of planning the routes again at the heights they meet the thermals, and how far (m) a thermal's column
#: may still move between rounds
ROUTE_HEIGHT_ROUNDS = 3
COLUMN_SETTLED_M = 10.0


class InfeasibleScenario(Exception):
    """No joint plan exists, or its routes break a constraint; the message says why (a result, not a crash)."""


def plan(scenario: Scenario, solver: str = "auto", vsp_only: bool = False,
         confirmed: set[str] | frozenset = frozenset()) -> Plan:
    """Plan a scenario: VSP, then EPP unless ``vsp_only``, then the risk: each glider's goal probability
    (``confirmed``: thermals found in flight, which count as certain) and fallbacks, and under ``[planner] risk``
    settings gliders planned again for a higher goal probability (``planner.risk``). Raises InfeasibleScenario
    when no joint visitation plan exists; routes that break a constraint are kept in the plan, flagged (see
    :func:`route_problems`)."""
    beaten = wind_beats_glider(scenario)
    if beaten:
        raise InfeasibleScenario(beaten)
    with threadpool_limits(limits=1, user_api="blas"):
        planned = _planned(scenario, solver, vsp_only)
        return with_risk(scenario, planned, lambda alone: _planned(alone, solver, False), confirmed)


def _planned(scenario: Scenario, solver: str, vsp_only: bool) -> Plan:
    if scenario.planner.energy_model == "physical":
        return _plan_in_the_air(scenario, solver, vsp_only)
    return _plan_by_distance(scenario, solver, vsp_only)


def wind_beats_glider(scenario: Scenario) -> str | None:
    """Why the forecast wind leaves the glider no headway, or None. Below the airspeed a leg in any direction has
    a positive ground speed; at or above it the legs against the wind have none. The thesis's bookkeeping is blind
    to the wind and would call such a plan feasible (a 25 m/s headwind "ok" while the glider is blown back), and
    the physical model's speed to fly goes at most to the polar's fastest measured speed."""
    wind = math.hypot(*scenario.environment.wind_mps)
    if scenario.planner.speed_to_fly:
        airspeed, which = polar_speed_range(scenario.aircraft)[1], "fastest measured airspeed"
    else:
        airspeed, which = scenario.planner.cruise_speed_mps, "cruise airspeed"
    if wind < airspeed:
        return None
    return (f"no feasible plan: the wind of {wind:g} m/s is at or above the glider's {which} of {airspeed:g} m/s, "
            "so no leg against it makes headway")


def _plan_by_distance(scenario: Scenario, solver: str, vsp_only: bool) -> Plan:
    """The thesis's bookkeeping: costs are distances, energies are ranges (height times glide ratio).

    VSP plans on straight legs; a PH route is longer (a loop to a point beside the start, a long chain of a
    survey), and can need more range than the straight plan left. Then each leg flown is given its PH length as
    its cost and each glider short of range is planned again on its own waypoints (the others keep theirs), so
    that a sequence found too long is not chosen again, until every route holds its range, no plan is left at
    the lengths learnt (the last plan is kept, its route flagged) or TIGHTENING_ROUNDS are done. Only the
    routes planned again are optimised again: a team planned afresh would move every chain, and EPP of a
    100-point survey is most of its planning time."""
    visit_plan, problem, routes, known = plan_visits(scenario, solver), VspProblem.from_scenario(scenario), None, {}
    if not visit_plan.feasible:
        raise InfeasibleScenario(explain_infeasible(scenario, problem))
    for _ in range(0 if vsp_only else TIGHTENING_ROUNDS):
        routes = plan_routes(scenario, visit_plan, known=known)
        routes = replace(routes, gliders=tuple(_with_energy_check(scenario, r) for r in routes.gliders))
        if all(r.energy_feasible for r in routes.gliders):
            break
        problem = _with_flown_lengths(problem, visit_plan.sequences, routes.gliders)
        short = [g for g, r in enumerate(routes.gliders) if not r.energy_feasible]
        tighter = _replanned_alone(problem, visit_plan, short, solver)
        if tighter is None:
            break
        visit_plan = tighter
    return Plan(scenario.name, solver, visits_of(scenario, visit_plan, problem, "range"), routes)


def _replanned_alone(problem: VspProblem, visit_plan: VisitPlan, gliders: list[int], solver: str) -> VisitPlan | None:
    """The plan with these gliders planned again, together, on the waypoints they had (None: no plan there)."""
    own = sorted(j for g in gliders for j in visit_plan.sequences[g])       # interest points come first
    index = np.array(own, dtype=int)
    part = VspProblem(sum(j < problem.n_ip for j in own), problem.delta[index], problem.dist[np.ix_(index, index)],
                      problem.from_start[np.ix_(gliders, index)], problem.to_goal[np.ix_(gliders, index)],
                      problem.start_goal[gliders], problem.energy[gliders], problem.score[index])
    answer = SOLVERS[solver](part)
    if not answer.feasible:
        return None
    sequences = list(visit_plan.sequences)
    for g, seq in zip(gliders, answer.sequences):
        sequences[g] = tuple(own[j] for j in seq)
    return plan_from_sequences(visit_plan.solver, problem, sequences, visit_plan.stats)


def _with_flown_lengths(problem: VspProblem, sequences, routes) -> VspProblem:
    """The problem with each leg of these routes costing at least its PH length."""
    dist, from_start, to_goal, start_goal = (a.copy() for a in (problem.dist, problem.from_start, problem.to_goal,
                                                                problem.start_goal))
    for g, (seq, route) in enumerate(zip(sequences, routes)):
        lengths = [leg.arc_length_m for leg in route.legs]
        if not seq:
            start_goal[g] = max(start_goal[g], lengths[0])
            continue
        from_start[g, seq[0]] = max(from_start[g, seq[0]], lengths[0])
        to_goal[g, seq[-1]] = max(to_goal[g, seq[-1]], lengths[-1])
        for a, b, length in zip(seq, seq[1:], lengths[1:-1]):
            dist[a, b] = max(dist[a, b], length)
    return replace(problem, dist=dist, from_start=from_start, to_goal=to_goal, start_goal=start_goal)


def _plan_in_the_air(scenario: Scenario, solver: str, vsp_only: bool) -> Plan:
    """The physical model: VSP in metres of height at settled nominal heights (``planner.vsp.heights``), EPP
    in the forecast air, then the verdict of the full model along the PH routes. A glider whose route dips
    below the reserve somewhere gets its reserve raised by the shortfall and the team is planned again, so a
    plan is called feasible only when its predicted heights hold everywhere."""
    check_size(VspProblem.from_scenario(scenario), solver, memory_limit_bytes(scenario))    # before any allocation
    forecast = Forecast(scenario)
    extra, heights = np.zeros(len(scenario.gliders)), None
    for round_ in range(TIGHTENING_ROUNDS):
        visit_plan, problem, heights = solve_in_height(forecast, SOLVERS[solver], extra, heights)
        if not visit_plan.feasible:
            raise InfeasibleScenario(explain_infeasible(scenario, problem, "in the forecast air"))
        visits = visits_of(scenario, visit_plan, problem, "height")
        if vsp_only:
            return Plan(scenario.name, solver, visits)
        routes, heights = _routes_at_their_heights(scenario, forecast, visit_plan, heights)
        short = np.array([max(scenario.planner.reserve_m - r.prediction.lowest_height_m, 0.0) for r in routes.gliders])
        if not short.any():
            break
        extra += np.where(short > 0, short + 2.0 ** round_, 0.0)      # a growing margin: routes move as plans change
    return Plan(scenario.name, solver, visits, routes)


def _routes_at_their_heights(scenario: Scenario, forecast: Forecast, visit_plan, heights: dict):
    """EPP with each thermal where its column is at the height the PH route meets it.

    VSP's nominal heights come from straight legs; a PH route is longer and turns, so it meets a thermal lower,
    and in wind a column leans by wind x height / rise rate: 65 m lower in 6 m/s over a 3 m/s rise is 130 m
    upwind, a place the glider never finds its lift. The routes are planned again at the heights their own
    prediction meets the thermals at until the columns move less than COLUMN_SETTLED_M (none in still air)."""
    for _ in range(ROUTE_HEIGHT_ROUNDS):
        routes = plan_routes(scenario, visit_plan, forecast, heights)
        routes = replace(routes, gliders=tuple(_with_prediction(scenario, forecast, r) for r in routes.gliders))
        met = {t.id: t.entry_height_m for r in routes.gliders for t in r.prediction.thermals}
        moved = [abs(forecast.centre(k, h) - forecast.centre(k, heights[k])) for k, h in met.items()]
        # settled; or a route that lands before a thermal, which the verdict judges as it is
        if max(moved, default=0.0) <= COLUMN_SETTLED_M or min(met.values(), default=0.0) < 0.0:
            break
        heights = heights | met
    return routes, heights


def _with_prediction(scenario: Scenario, forecast, route: GliderRoute) -> GliderRoute:
    """The route with its predicted heights; energy-feasible when the lowest predicted height, the arrival
    included, is at least the reserve (``margin_m``: height above the reserve on arrival)."""
    prediction = forecast.predict(route, scenario.glider(route.id))
    reserve = scenario.planner.reserve_m
    return replace(route, prediction=prediction, energy_feasible=bool(prediction.lowest_height_m >= reserve),
                   margin_m=prediction.arrival_height_m - reserve)


def visits_of(scenario: Scenario, visit_plan: VisitPlan, problem: VspProblem, unit: str) -> Visits:
    """The solver's index-based answer in the plan's terms (waypoint ids), costs and energies in ``unit``
    (metres of range under the thesis's bookkeeping, of height under the physical model)."""
    waypoints = scenario.waypoints
    gliders = []
    for g, (glider, seq, cost) in enumerate(zip(scenario.gliders, visit_plan.sequences, visit_plan.costs)):
        gain = math.fsum(float(problem.delta[j]) for j in seq)
        gliders.append(GliderVisits(glider.id, tuple(waypoints[j].id for j in seq) + ("goal",), cost,
                                    float(problem.energy[g]), gain))
    return Visits(tuple(gliders), tuple(waypoints[j].id for j in visit_plan.unvisited), visit_plan.total_cost,
                  dict(visit_plan.stats), unit, float(visit_plan.total_score), float(visit_plan.unvisited_score))


def _with_energy_check(scenario: Scenario, route: GliderRoute) -> GliderRoute:
    """The route with the VSP energy rule applied to its PH arc lengths: does the glider reach every point
    within the energy there? (and the range left at the goal)."""
    thermals = {t.id: t.energy_m for t in scenario.thermals}
    budget, travelled, ok = scenario.glider(route.id).energy_m, 0.0, True
    for leg in route.legs:
        travelled += leg.arc_length_m
        ok &= travelled <= budget
        budget += thermals.get(leg.end_id, 0.0)
    return replace(route, energy_feasible=ok, margin_m=budget - travelled)


def explain_infeasible(scenario: Scenario, problem: VspProblem, where: str = "") -> str:
    """Say which gliders make the scenario infeasible and why (``where``: in what air, when it matters).

    A glider is hopeless when no set of thermals brings it home: exactly, from dp's table of every subset, while
    the size guard lets dp's tables be built; past that (a large mission), when the best-first thermal-chain search
    of ``lns`` finds no chain within its budget."""
    from planner.vsp.dp import GliderTable  # local: only needed on the failure path
    from planner.vsp.lns import thermal_chain

    try:
        check_size(problem, "dp", memory_limit_bytes(scenario))
        reaches = [bool((GliderTable(problem, i).length < float("inf")).any()) for i in range(problem.n_v)]
        searched = ""
    except ProblemTooLarge:
        reaches = [thermal_chain(problem, i, set()) is not None for i in range(problem.n_v)]
        searched = " (no chain of thermals found that brings them home)"
    hopeless = [g.id for g, ok in zip(scenario.gliders, reaches) if not ok]
    if hopeless:
        unit = "height" if scenario.planner.energy_model == "physical" else "range"
        short = [f"{g.id} needs {problem.start_goal[i] - problem.energy[i]:.0f} m more {unit} for the direct glide"
                 for i, (g, ok) in enumerate(zip(scenario.gliders, reaches))
                 if not ok and problem.start_goal[i] > problem.energy[i]]
        return (f"no feasible plan: glider(s) {', '.join(hopeless)} cannot reach the goal "
                f"whatever thermals they are given{' ' + where if where else ''}{searched}"
                + (f" ({'; '.join(short)})" if short else ""))
    needy = [g.id for i, g in enumerate(scenario.gliders) if problem.start_goal[i] > problem.energy[i]]
    return (f"no feasible plan: glider(s) {', '.join(needy)} each need a thermal to reach the goal, "
            "and they cannot all have one (a thermal serves one glider)")


def route_problems(plan: Plan) -> list[str]:
    """One line per leg of the routes that violates a constraint (empty when every route is good)."""
    lines = []
    for route in plan.routes.gliders if plan.routes is not None else ():
        for leg in route.legs:
            for v in leg.violations:
                lines.append(f"glider {route.id} leg {leg.start_id} -> {leg.end_id}: {v.constraint} "
                             f"{float(v.value):.6g} exceeds {v.limit:.6g}")
        if not route.energy_feasible:
            lines.append(f"glider {route.id}: PH route of {route.arc_length_m:.1f} m is beyond its energy "
                         f"(short by {-route.margin_m:.1f} m of {plan.visits.unit})")
    return lines


def require_flyable(plan: Plan) -> None:
    """Raise InfeasibleScenario unless the plan has routes and every one meets its constraints."""
    if plan.routes is None:
        raise InfeasibleScenario("the plan has no paths (planned with --vsp-only?)")
    problems = route_problems(plan)
    if problems:
        raise InfeasibleScenario("the plan's routes break constraints: " + "; ".join(problems))


def summary_lines(plan: Plan) -> list[str]:
    """A readable summary of a plan, one line per glider."""
    visits = plan.visits
    lines = [f"scenario {plan.scenario}  solver {plan.solver}  time {visits.stats.get('time_s', 0.0):.3f} s"]
    for g in visits.gliders:
        lines.append(f"  {g.id:>8}: start -> {' -> '.join(g.sequence)}   "
                     f"{g.cost_m:9.1f} m of {g.energy_m + g.thermal_energy_m:9.1f} m (margin {g.margin_m:.1f} m)")
    lines.append(f"  unvisited: {', '.join(visits.unvisited) or 'none'}   total {visits.total_cost_m:.1f} m")
    if plan.routes is not None:
        routes = plan.routes
        lines.append(f"paths (PH quintics, kappa_max {routes.kappa_max:.4f} 1/m)  time {routes.time_s:.3f} s"
                     f"  iterations {routes.iterations}")
        for g in routes.gliders:
            extra = 100.0 * (g.arc_length_m / g.straight_line_m - 1.0) if g.straight_line_m else 0.0
            state = "ok" if g.feasible and g.energy_feasible else "INFEASIBLE"
            lines.append(f"  {g.id:>8}: planned {g.arc_length_m:9.1f} m  straight-line {g.straight_line_m:9.1f} m"
                         f"  (+{extra:.2f} %)  margin {g.margin_m:.1f} m  {state}")
    if plan.risk is not None:
        lines.extend(risk_lines(plan))
    return lines
