"""An upper bound on the score any plan can reach: a linear relaxation, for large instances where no exact solver
runs, so that a user knows how far from optimal an anytime answer can be.

Every route of glider g is at least the sum, over the waypoints it visits, of half the cheapest leg into the
point plus half the cheapest leg out of it (``half_legs``; legs read in their direction, so wind-dependent,
asymmetric costs are fine), plus half the cheapest first and last legs. Its length is at most the range plus the
Delta of the thermals it visits, so the score of its interest points is bounded by a knapsack whose capacity is
the range less that fixed part plus every thermal's net gain max(0, Delta_t - its half legs). The relaxation
lets each interest point be shared fractionally between gliders (x_gj >= 0, sum_g x_gj <= 1) and is solved
exactly as a linear programme (scipy's HiGHS). Points out of a glider's reach on their own
(start -> point -> goal beyond range plus all thermals) get no share of it.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from planner.vsp.problem import VspProblem


def half_legs(problem: VspProblem, glider: int) -> tuple[np.ndarray, float]:
    """Per waypoint, half its cheapest leg in plus half its cheapest leg out; and half the cheapest first leg
    plus half the cheapest last leg of the glider's route."""
    dist = problem.dist.astype(float).copy()
    np.fill_diagonal(dist, np.inf)
    into = np.minimum(dist.min(axis=0, initial=np.inf), problem.from_start[glider])
    out = np.minimum(dist.min(axis=1, initial=np.inf), problem.to_goal[glider])
    first = min(problem.start_goal[glider], problem.from_start[glider].min(initial=np.inf))
    last = min(problem.start_goal[glider], problem.to_goal[glider].min(initial=np.inf))
    return (into + out) / 2.0, (first + last) / 2.0


def glider_delta(problem: VspProblem, glider: int) -> np.ndarray:
    return problem.delta[glider] if problem.delta.ndim == 2 else problem.delta


def score_upper_bound(problem: VspProblem) -> float:
    """The LP bound described above, in score (not units)."""
    n_ip, n_v = problem.n_ip, problem.n_v
    if n_ip == 0:
        return 0.0
    weights, capacity, allowed = np.zeros((n_v, n_ip)), np.zeros(n_v), np.zeros((n_v, n_ip), dtype=bool)
    for g in range(n_v):
        half, fixed = half_legs(problem, g)
        delta = glider_delta(problem, g)
        gains = np.maximum(delta[n_ip:] - half[n_ip:], 0.0).sum()
        capacity[g] = problem.energy[g] - fixed + gains
        weights[g] = half[:n_ip]
        reach = problem.from_start[g, :n_ip] + problem.to_goal[g, :n_ip]
        allowed[g] = reach <= problem.energy[g] + delta[n_ip:].sum()
    if (capacity < 0).all():
        return 0.0
    return _solve_lp(problem.score[:n_ip], weights, np.maximum(capacity, 0.0), allowed)


def _solve_lp(score: np.ndarray, weights: np.ndarray, capacity: np.ndarray, allowed: np.ndarray) -> float:
    """max sum score_j x_gj  s.t.  sum_j w_gj x_gj <= c_g,  sum_g x_gj <= 1,  0 <= x_gj <= [allowed]."""
    n_v, n_ip = weights.shape
    knapsacks = np.zeros((n_v, n_v * n_ip))
    for g in range(n_v):
        knapsacks[g, g * n_ip:(g + 1) * n_ip] = weights[g]
    shares = np.tile(np.eye(n_ip), n_v)
    result = linprog(-np.tile(score, n_v), A_ub=np.vstack([knapsacks, shares]),
                     b_ub=np.concatenate([capacity, np.ones(n_ip)]),
                     bounds=[(0.0, 1.0 if ok else 0.0) for ok in allowed.ravel()], method="highs")
    return float(-result.fun) if result.success else float(score.sum())
