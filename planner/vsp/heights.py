"""VSP under the physical model: costs in metres of height, predicted in the forecast air.

The exact solvers take a :class:`VspProblem` of fixed leg costs and fixed thermal gains; here they are built
from ``planner.prediction.Forecast`` — each leg's cost is the height a straight glide from the last point to the
next loses at its speed to fly in the wind, with the updraft met on the way (clamped at zero, so that a leg
through lift never counts as a gain: the solvers' searches need costs >= 0, and the clamp only errs on the
safe side); each thermal's gain is its predicted climb. The energy of a glider is its start height less the
reserve: "the height at every point, goal included, is at least the reserve" is the VSP energy rule.

The approximation (the solvers stay exact for the costs they are given): where a climb starts and ends, and
how much it gives, depend on the height at which the thermal is met, which depends on the sequence. The costs
are built at nominal heights — each waypoint's predicted arrival height along the last solution's straight
legs (a waypoint serves one glider, so one height each); the problem is rebuilt and solved again until the
heights settle (within ``SETTLED_M``) or ``MAX_ROUNDS``. The final verdict is made on the full model along the
final PH routes (``planner.planning``).

The costs are then closed under the triangle inequality (a leg costs no more than any chain of legs between the
same points): predicted heights can break it (a chain through a thermal's core meets lift the direct leg does
not), and BLGS and LPA* are exact only on costs that keep it, as the thesis's distances do — their upper-level
values must not fall when a waypoint is added. dp and exhaustive need no such thing; with the closure all four
solve the same cost model exactly. The closure only lowers costs, so where it errs it is optimistic; the final
verdict along the PH routes catches that.
"""
from __future__ import annotations

import math

import numpy as np

from planner.energy import start_height_m
from planner.prediction import Forecast
from planner.vsp.problem import VisitPlan, VspProblem

SETTLED_M = 1.0
MAX_ROUNDS = 5


class HeightCosts:
    """The VSP problem of a scenario in metres of height, at given nominal waypoint heights."""

    def __init__(self, forecast: Forecast, heights: dict[str, float], extra_reserve: np.ndarray):
        scenario = self.scenario = forecast.scenario
        self.forecast, self.heights = forecast, heights
        waypoints, n_ip = scenario.waypoints, len(scenario.interest_points)
        climbs = {w.id: forecast.climb(w.id, heights[w.id]) for w in waypoints[n_ip:]}
        self.entry = [complex(*w.at) if j < n_ip else forecast.centre(w.id, heights[w.id])
                      for j, w in enumerate(waypoints)]
        self.exit = [self.entry[j] if j < n_ip else complex(*climbs[w.id].exit_at) for j, w in enumerate(waypoints)]
        self.exit_height = [heights[w.id] if j < n_ip else climbs[w.id].exit_height_m for j, w in enumerate(waypoints)]
        self.gain = np.array([0.0 if j < n_ip else climbs[w.id].gain_m for j, w in enumerate(waypoints)])
        self.start = [start_height_m(scenario, g) for g in scenario.gliders]
        self.budget = np.array(self.start) - scenario.planner.reserve_m - extra_reserve

    def loss(self, a: complex, b: complex, height: float) -> float:
        """Height lost on the straight glide a -> b from this height (inf when the wind allows no progress)."""
        return self.forecast.straight_loss(a, b, height)

    def problem(self) -> VspProblem:
        scenario, n = self.scenario, len(self.entry)
        gliders = scenario.gliders
        dist = np.array([[0.0 if i == j else self.loss(self.exit[i], self.entry[j], self.exit_height[i])
                          for j in range(n)] for i in range(n)]).reshape(n, n)
        starts = [complex(*g.start) for g in gliders]
        goals = [complex(*g.goal) for g in gliders]
        from_start = np.array([[self.loss(s, self.entry[j], h) for j in range(n)]
                               for s, h in zip(starts, self.start)]).reshape(len(gliders), n)
        to_goal = np.array([[self.loss(self.exit[j], goal, self.exit_height[j]) for j in range(n)]
                            for goal in goals]).reshape(len(gliders), n)
        start_goal = np.array([self.loss(s, goal, h) for s, goal, h in zip(starts, goals, self.start)])
        clamp = lambda a: np.maximum(a, 0.0)  # noqa: E731
        score = np.array([p.score for p in scenario.interest_points] + [0.0] * len(scenario.thermals))
        return close_triangles(VspProblem(len(scenario.interest_points), self.gain, clamp(dist), clamp(from_start),
                                          clamp(to_goal), clamp(start_goal), self.budget, score))

    def arrival_heights(self, plan: VisitPlan) -> dict[str, float]:
        """Each visited waypoint's predicted arrival height along the plan's straight legs."""
        waypoints, n_ip = self.scenario.waypoints, len(self.scenario.interest_points)
        out = {}
        for g, seq in enumerate(plan.sequences):
            place, height = complex(*self.scenario.gliders[g].start), self.start[g]
            for j in seq:
                height -= self.loss(place, self.entry[j], height)
                out[waypoints[j].id] = height
                if j >= n_ip:
                    climb = self.forecast.climb(waypoints[j].id, height)
                    height, place = climb.exit_height_m, complex(*climb.exit_at)
                else:
                    place = self.entry[j]
        return out


def close_triangles(problem: VspProblem) -> VspProblem:
    """The same problem with every leg cost lowered to the cheapest chain of legs between its ends (Floyd-Warshall
    over the waypoints, then through them from the starts and to the goals)."""
    from dataclasses import replace

    dist = problem.dist.copy()
    for k in range(problem.n_wp):
        dist = np.minimum(dist, dist[:, k:k + 1] + dist[k:k + 1, :])
    if problem.n_wp == 0:
        return replace(problem, dist=dist)
    from_start = np.minimum(problem.from_start, (problem.from_start[:, :, None] + dist[None]).min(axis=1))
    to_goal = np.minimum(problem.to_goal, (dist[None] + problem.to_goal[:, None, :]).min(axis=2))
    start_goal = np.minimum(problem.start_goal, (from_start + to_goal).min(axis=1))
    return replace(problem, dist=dist, from_start=from_start, to_goal=to_goal, start_goal=start_goal)


def initial_heights(forecast: Forecast) -> dict[str, float]:
    """Before any sequence is known: each waypoint at the height of the highest direct arrival from a start."""
    scenario = forecast.scenario
    out = {}
    for w in scenario.waypoints:
        arrivals = []
        for g in scenario.gliders:
            h = start_height_m(scenario, g)
            arrivals.append(h - forecast.straight_loss(complex(*g.start), complex(*w.at), h))
        out[w.id] = max(max(arrivals), 0.0) if all(math.isfinite(a) for a in arrivals) else 0.0
    return out


def solve_in_height(forecast: Forecast, solve, extra_reserve: np.ndarray,
                    heights: dict[str, float] | None = None) -> tuple[VisitPlan, VspProblem, dict[str, float]]:
    """Solve the VSP in metres of height, rebuilding the costs at the solution's own heights until they settle;
    returns the plan, the problem it solves, and the waypoint heights along it (for the routes)."""
    heights = dict(heights or initial_heights(forecast))
    for _ in range(MAX_ROUNDS):
        costs = HeightCosts(forecast, heights, extra_reserve)
        problem = costs.problem()
        plan = solve(problem)
        if not plan.feasible:
            return plan, problem, heights
        arrived = costs.arrival_heights(plan)
        settled = all(abs(h - heights[k]) <= SETTLED_M for k, h in arrived.items())
        heights.update({k: max(h, 0.0) for k, h in arrived.items()})
        if settled:
            break
    return plan, problem, heights
