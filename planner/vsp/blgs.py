"""Bi-Level Graph Search (thesis section 2.4): uniform-cost search over waypoint assignments (Algorithm 2)
over an A* search over one glider's visiting sequences (Algorithm 1).

The upper level is written once and takes its lower level as a :class:`LowerLevel` object, so the LPA*
variant of section 2.5 (``planner.vsp.lpa``) differs only in how a glider's best sequence is recomputed.

Choices where the thesis is silent:

* A glider whose assigned waypoints admit no feasible route to its goal (possible when it needs a thermal it
  has not been given yet) carries the cost |start - goal| (a lower bound on any route) at inner nodes; a goal
  node with such a glider is not a solution and is never queued.
* Interest points carry scores: both penalties (P_L, P_U) multiply the score left unvisited, in exact units
  (``VspProblem.units``; 1 per point by default, which is the thesis), while the heuristic zeta still counts
  points (each one left is either flown to, at least E_min, or penalised, at least P_L > E_min).
* Lower-level results are memoised per (glider, assigned set) in :class:`AStarLowerLevel`: the thesis notes that
  the same assignment always gives the same lower-level answer, and the upper level reaches one set many times.
"""
from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass
from typing import Protocol

from planner.vsp.problem import VisitPlan, VspProblem, infeasible_plan, plan_from_sequences


@dataclass(frozen=True)
class LowerResult:
    """Best sequence of one glider over its assigned waypoints: lambda-hat, T_L and k-hat of Algorithm 1."""

    sequence: tuple[int, ...] | None    # None: no feasible route to the goal yet
    cost: float                         # T_L, or the start-goal lower bound when infeasible
    unvisited: int                      # score of the assigned interest points left out, in exact units

    @property
    def feasible(self) -> bool:
        return self.sequence is not None


class LowerLevel(Protocol):
    expanded: int

    def root(self, glider: int) -> tuple[LowerResult, object]:
        """Result and search state of a glider with nothing assigned."""

    def assign(self, glider: int, state: object, assigned: frozenset, waypoint: int) -> tuple[LowerResult, object]:
        """Result and state after ``waypoint`` joins the glider's ``assigned`` set (which already holds it)."""


def direct_result(problem: VspProblem, glider: int, assigned_units: int) -> LowerResult:
    """Fallback for a glider that cannot reach its goal over its assigned waypoints."""
    return LowerResult(None, float(problem.start_goal[glider]), assigned_units)


class AStarLowerLevel:
    """Algorithm 1: A* over sequences with heuristic zeta (eq. 2.4.6) and penalty P_L (eq. 2.4.5)."""

    def __init__(self, problem: VspProblem):
        self.problem = problem
        self.expanded = 0
        self.memo: dict[tuple[int, frozenset], LowerResult] = {}
        self.memo_hits = 0
        # plain lists: the inner loop of A* runs far faster on them than on numpy scalars
        self.tables = (problem.dist.tolist(), problem.from_start.tolist(), problem.to_goal.tolist(),
                       problem.delta.tolist())

    def root(self, glider: int) -> tuple[LowerResult, object]:
        return self.search(glider, frozenset()), None

    def assign(self, glider, state, assigned, waypoint):
        return self.search(glider, assigned), None

    def search(self, glider: int, assigned: frozenset) -> LowerResult:
        key = (glider, assigned)
        if key in self.memo:
            self.memo_hits += 1
            return self.memo[key]
        result = self.memo[key] = self._astar(glider, sorted(assigned))
        return result

    def _astar(self, glider: int, assigned: list[int]) -> LowerResult:
        p = self.problem
        dist, from_start, to_goal, delta = self.tables
        is_ip = [j < p.n_ip for j in range(p.n_wp)]
        units = p.units.tolist()
        n_ip = sum(1 for j in assigned if is_ip[j])
        n_units = p.visited_units(assigned)
        e_min = p.min_separation(glider, assigned)
        penalty = float(p.energy[glider]) + sum(delta[j] for j in assigned) + 1.0  # P_L, eq. 2.4.5
        start_goal, home = float(p.start_goal[glider]), to_goal[glider]
        tie = itertools.count()
        # entries: (V_L + zeta, tie, T_L, sequence, energy when leaving the last point, unvisited IPs,
        #           their score, at goal)
        open_set = [(e_min * (n_ip + 1), next(tie), 0.0, (), float(p.energy[glider]), n_ip, n_units, False)]
        while open_set:
            _, _, travelled, seq, budget, remaining_ip, remaining_units, at_goal = heapq.heappop(open_set)
            self.expanded += 1
            if at_goal:
                return LowerResult(seq, travelled, remaining_units)
            legs = from_start[glider] if not seq else dist[seq[-1]]
            to_home = travelled + (start_goal if not seq else home[seq[-1]])
            if to_home <= budget:                                              # Algorithm 1, line 13
                value = to_home + remaining_units * penalty                    # eq. 2.4.4, zeta = 0
                heapq.heappush(open_set, (value, next(tie), to_home, seq, budget, remaining_ip, remaining_units,
                                          True))
            for mu in assigned:
                if mu in seq:
                    continue
                cost = travelled + legs[mu]                                    # T_L, eq. 2.4.3
                if cost > budget:                                              # Algorithm 1, line 13
                    continue
                left = remaining_ip - is_ip[mu]
                zeta = e_min * (left + 1)                                      # eq. 2.4.6
                heapq.heappush(open_set, (cost + zeta, next(tie), cost, seq + (mu,), budget + delta[mu], left,
                                          remaining_units - units[mu], False))
        return direct_result(p, glider, n_units)


@dataclass
class _UpperNode:
    owner: tuple[int, ...]                 # tau: glider index + 1 per waypoint, 0 = unassigned
    results: tuple[LowerResult, ...]
    states: tuple[object, ...]


def upper_search(problem: VspProblem, lower: LowerLevel, solver: str) -> VisitPlan:
    """Algorithm 2: uniform-cost search over assignment vectors tau with goal penalty P_U (eqs. 2.4.9-2.4.11)."""
    started = time.perf_counter()
    penalty = problem.penalty
    roots = [lower.root(g) for g in range(problem.n_v)]
    root = _UpperNode((0,) * problem.n_wp, tuple(r for r, _ in roots), tuple(s for _, s in roots))
    generated = {root.owner}
    tie = itertools.count()
    open_set = [(_value(root, penalty), next(tie), root)] if math.isfinite(_value(root, penalty)) else []
    expanded = 0
    while open_set:
        value, _, node = heapq.heappop(open_set)
        expanded += 1
        if 0 not in node.owner:
            sequences = [r.sequence for r in node.results]
            return plan_from_sequences(solver, problem, sequences, _stats(started, expanded, len(generated), lower))
        for j, glider in itertools.product(range(problem.n_wp), range(problem.n_v)):
            if node.owner[j] != 0:
                continue
            owner = node.owner[:j] + (glider + 1,) + node.owner[j + 1:]
            if owner in generated:                                   # "V_U(tau') = infinity" of Algorithm 2
                continue
            generated.add(owner)
            assigned = frozenset(i for i, o in enumerate(owner) if o == glider + 1)
            result, state = lower.assign(glider, node.states[glider], assigned, j)
            child = _UpperNode(owner, _replace(node.results, glider, result), _replace(node.states, glider, state))
            child_value = _value(child, penalty)
            if math.isfinite(child_value):
                heapq.heappush(open_set, (child_value, next(tie), child))
    return infeasible_plan(solver, problem, _stats(started, expanded, len(generated), lower))


def _replace(values: tuple, index: int, value) -> tuple:
    return values[:index] + (value,) + values[index + 1:]


def _value(node: _UpperNode, penalty: float) -> float:
    """V_U of eq. 2.4.10; a completed assignment with an infeasible glider is no solution at all."""
    total = math.fsum(r.cost for r in node.results)                     # T_U, eq. 2.4.9
    if 0 in node.owner:
        return total
    if not all(r.feasible for r in node.results):
        return math.inf
    return total + penalty * sum(r.unvisited for r in node.results)


def _stats(started: float, expanded: int, generated: int, lower: LowerLevel) -> dict:
    stats = {"time_s": time.perf_counter() - started, "upper_expanded": expanded,
             "upper_generated": generated, "lower_expanded": lower.expanded}
    if hasattr(lower, "memo_hits"):
        stats["lower_memo_hits"] = lower.memo_hits
    return stats


def solve(problem: VspProblem) -> VisitPlan:
    return upper_search(problem, AStarLowerLevel(problem), "blgs")
