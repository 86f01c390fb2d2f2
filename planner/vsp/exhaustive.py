"""Exhaustive reference: every assignment of waypoints to gliders and every visiting order.

Kept deliberately simple so it can be trusted: each glider's feasible sequences are enumerated depth first
(a prefix that already cannot reach its last point is not extended, since no extension can repair it), the best
order of each exact set is kept, and then every assignment (each waypoint to one glider or to none) is scored
by plain tuple comparison of (minus the score visited in exact units, total distance) — no penalty constants
involved.
"""
from __future__ import annotations

import itertools
import time

from planner.vsp.problem import VisitPlan, VspProblem, infeasible_plan, plan_from_sequences


def best_order_per_set(problem: VspProblem, glider: int) -> dict[frozenset, tuple[float, tuple[int, ...]]]:
    """For every set of waypoints the glider can fly through and still reach its goal: (length, best order)."""
    best: dict[frozenset, tuple[float, tuple[int, ...]]] = {}

    def extend(sequence: tuple[int, ...], travelled: float, budget: float) -> None:
        last = sequence[-1] if sequence else None
        home = problem.start_goal[glider] if last is None else problem.to_goal[glider, last]
        if travelled + home <= budget:
            key = frozenset(sequence)
            if key not in best or travelled + home < best[key][0]:
                best[key] = (float(travelled + home), sequence)
        for j in range(problem.n_wp):
            if j in sequence:
                continue
            leg = problem.from_start[glider, j] if last is None else problem.dist[last, j]
            if travelled + leg <= budget:
                extend(sequence + (j,), travelled + leg, budget + problem.delta[j])

    extend((), 0.0, float(problem.energy[glider]))
    return best


def solve(problem: VspProblem) -> VisitPlan:
    started = time.perf_counter()
    per_glider = [best_order_per_set(problem, g) for g in range(problem.n_v)]
    best_key, best_sequences, assignments = None, None, 0
    for owner in itertools.product(range(-1, problem.n_v), repeat=problem.n_wp):
        assignments += 1
        sets = [frozenset(j for j, o in enumerate(owner) if o == g) for g in range(problem.n_v)]
        if any(s not in table for s, table in zip(sets, per_glider)):
            continue
        routes = [table[s] for s, table in zip(sets, per_glider)]
        key = (-sum(problem.visited_units(s) for s in sets), sum(length for length, _ in routes))
        if best_key is None or key < best_key:
            best_key, best_sequences = key, [seq for _, seq in routes]
    stats = {"time_s": time.perf_counter() - started, "assignments": assignments,
             "sequences": sum(len(t) for t in per_glider)}
    if best_sequences is None:
        return infeasible_plan("exhaustive", problem, stats)
    return plan_from_sequences("exhaustive", problem, best_sequences, stats)
