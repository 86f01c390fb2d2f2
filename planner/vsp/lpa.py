"""BLGS with the LPA*-modified lower level of thesis section 2.5 (Koenig, Likhachev and Furcy's Lifelong
Planning A*, pseudo code of figure 2.3).

Each glider's lower-level graph spans sequences over *all* waypoints; edges into a waypoint not assigned to the
glider cost infinity. When the upper level assigns waypoint j to glider l, the child copies the parent's graph of
glider l, the edges into j drop from infinity to their length (UpdateVertex on their heads) and
ComputeShortestPath repairs the g/rhs values instead of searching from scratch.

Choices where the thesis is silent:

* The many goal nodes of Gamma_L (sequences ending at the goal) feed one virtual vertex ``SUPER`` through an edge
  costing P * (score of the assigned interest points the sequence misses, in exact units), so LPA*'s
  single-goal form applies; assigning an interest point raises those edge costs, which LPA* handles as ordinary cost increases.
* P is the P_L of the glider with every thermal assigned (it must only exceed any feasible route length), so that
  assigning a thermal changes no edge cost into SUPER.
* A (glider, assigned set) met again elsewhere in the upper graph reuses the graph already repaired for it, as
  BLGS memoises its A* results; only new sets cost LPA* work.
* The heuristic is E_min over all waypoints, start and goal for sequence vertices and 0 for goal vertices:
  consistent and independent of the assignment, which LPA* needs because keys are kept across searches.
"""
from __future__ import annotations

import heapq
import itertools
import math

from planner.vsp.blgs import LowerResult, direct_result, upper_search
from planner.vsp.problem import VisitPlan, VspProblem

GOAL = -1
SUPER = ("super",)
INF = math.inf


class LpaGraph:
    """LPA* state of one glider's lower-level graph for one upper-level node."""

    def __init__(self, lower: "LpaLowerLevel", glider: int):
        self.lower, self.glider = lower, glider
        self.assigned: frozenset = frozenset()
        self.assigned_units = 0
        self.g: dict = {}
        self.rhs: dict = {(): 0.0}                       # Initialize(), lines {02}-{05}
        self.goal_terms: dict = {}     # goal vertex -> g - P * score on it (SUPER's rhs, less a constant)
        self.goal_heap: list = []
        self.queued: dict = {}
        self.heap: list = []
        self._insert(())

    def copy(self) -> "LpaGraph":
        other = object.__new__(LpaGraph)
        other.lower, other.glider, other.assigned = self.lower, self.glider, self.assigned
        other.assigned_units = self.assigned_units
        other.g, other.rhs = dict(self.g), dict(self.rhs)
        other.goal_terms, other.goal_heap = dict(self.goal_terms), list(self.goal_heap)
        other.queued, other.heap = dict(self.queued), list(self.heap)
        return other

    # --- graph -------------------------------------------------------------------------------------------
    def cost(self, u: tuple, v: tuple) -> float:
        """Edge cost c(u, v) under the current assignment (feasibility pruning of Algorithm 1 included)."""
        gl = self.glider
        if v is SUPER:
            return self.lower.penalty[gl] * (self.assigned_units - self.lower.visited_units(u))
        j = v[-1]
        if j != GOAL and j not in self.assigned:
            return INF
        dist, from_start, to_goal, start_goal = self.lower.tables
        last = u[-1] if u else None
        if j == GOAL:
            leg = start_goal[gl] if last is None else to_goal[gl][last]
        else:
            leg = from_start[gl][j] if last is None else dist[last][j]
        travelled, budget = self.lower.prefix(gl, u)
        return leg if travelled + leg <= budget else INF

    def successors(self, u: tuple) -> list[tuple]:
        if u is SUPER:
            return []
        if u and u[-1] == GOAL:
            return [SUPER]
        return [u + (j,) for j in sorted(self.assigned) if j not in u] + [u + (GOAL,)]

    def heuristic(self, u: tuple) -> float:
        return 0.0 if u is SUPER or (u and u[-1] == GOAL) else self.lower.e_min[self.glider]

    # --- LPA* (figure 2.3) -------------------------------------------------------------------------------
    def key(self, u: tuple) -> tuple[float, float]:                                     # {01}
        best = min(self.g.get(u, INF), self.rhs.get(u, INF))
        return (best + self.heuristic(u), best)

    def _insert(self, u: tuple) -> None:
        entry = self.key(u) + (next(self.lower.tie),)
        self.queued[u] = entry
        heapq.heappush(self.heap, entry + (u,))

    def _top(self):
        while self.heap and self.queued.get(self.heap[0][3]) != self.heap[0][:3]:
            heapq.heappop(self.heap)
        return self.heap[0] if self.heap else None

    def update_vertex(self, u: tuple) -> None:                                          # {06}-{08}
        if u is SUPER:
            best = self._best_goal()
            self.rhs[u] = INF if best is None else self.goal_terms[best] + self._penalty * self.assigned_units
        elif u != ():
            self.rhs[u] = self.g.get(u[:-1], INF) + self.cost(u[:-1], u)
        self.queued.pop(u, None)
        if self.g.get(u, INF) != self.rhs.get(u, INF):
            self._insert(u)

    @property
    def _penalty(self) -> float:
        return self.lower.penalty[self.glider]

    def _set_g(self, u: tuple, value: float) -> None:
        """Set g(u), keeping the goal vertices' terms of rhs(SUPER) in step."""
        self.g[u] = value
        if u is not SUPER and u and u[-1] == GOAL:
            if value < INF:
                self.goal_terms[u] = value - self._penalty * self.lower.visited_units(u)
                heapq.heappush(self.goal_heap, (self.goal_terms[u], next(self.lower.tie), u))
            else:
                self.goal_terms.pop(u, None)

    def _best_goal(self) -> tuple | None:
        """Goal vertex of least g + c(v, SUPER) (a lazy heap: stale entries are dropped on the way)."""
        heap = self.goal_heap
        while heap and self.goal_terms.get(heap[0][2]) != heap[0][0]:
            heapq.heappop(heap)
        return heap[0][2] if heap else None

    def compute_shortest_path(self) -> None:                                            # {09}-{16}
        while True:
            top = self._top()
            goal_key = self.key(SUPER)
            if not ((top is not None and top[:2] < goal_key) or self.rhs.get(SUPER, INF) != self.g.get(SUPER, INF)):
                return
            if top is None:
                return
            heapq.heappop(self.heap)
            u = top[3]
            del self.queued[u]
            self.lower.expanded += 1
            if self.g.get(u, INF) > self.rhs.get(u, INF):
                self._set_g(u, self.rhs[u])
                for s in self.successors(u):
                    self.update_vertex(s)
            else:
                self._set_g(u, INF)
                for s in self.successors(u) + [u]:
                    self.update_vertex(s)

    def assign(self, waypoint: int) -> None:
        """Edges into ``waypoint`` become finite ({21}-{23}); an interest point also raises SUPER's edges."""
        self.assigned = self.assigned | {waypoint}
        self.assigned_units += int(self.lower.problem.units[waypoint])
        for u in [v for v, gv in self.g.items() if gv < INF and v is not SUPER]:
            if (not u or u[-1] != GOAL) and waypoint not in u:
                self.update_vertex(u + (waypoint,))
        if waypoint < self.lower.problem.n_ip:
            self.update_vertex(SUPER)
        self.compute_shortest_path()

    def result(self) -> LowerResult:
        p = self.lower.problem
        if self.g.get(SUPER, INF) == INF:
            return direct_result(p, self.glider, self.assigned_units)
        best = self._best_goal()
        seq = best[:-1]
        return LowerResult(seq, self.g[best], self.assigned_units - self.lower.visited_units(seq))


class LpaLowerLevel:
    """Lower level of BLGS kept incremental with LPA*; counts vertex expansions like Algorithm 1."""

    def __init__(self, problem: VspProblem):
        self.problem = problem
        self.expanded = 0
        self.tie = itertools.count()
        self.penalty = [float(problem.energy[g] + problem.delta.sum() + 1.0) for g in range(problem.n_v)]
        self.e_min = [problem.min_separation(g, range(problem.n_wp)) for g in range(problem.n_v)]
        self._prefix: dict = {}
        self.tables = (problem.dist.tolist(), problem.from_start.tolist(), problem.to_goal.tolist(),
                       problem.start_goal.tolist())
        self.memo: dict[tuple[int, frozenset], tuple[LowerResult, LpaGraph]] = {}
        self.memo_hits = 0

    def prefix(self, glider: int, seq: tuple) -> tuple[float, float]:
        """(distance flown, energy available) at the end of ``seq``; geometry only, so shared by all graphs."""
        key = (glider, seq)
        if key not in self._prefix:
            if not seq:
                self._prefix[key] = (0.0, float(self.problem.energy[glider]))
            else:
                dist, from_start, _, _ = self.tables
                last = seq[-1]
                travelled, budget = self.prefix(glider, seq[:-1])
                leg = from_start[glider][last] if len(seq) == 1 else dist[seq[-2]][last]
                self._prefix[key] = (travelled + leg, budget + float(self.problem.delta[last]))
        return self._prefix[key]

    def visited_units(self, seq: tuple) -> int:
        """Score of the interest points on a sequence, in exact units (GOAL, -1, scores nothing)."""
        return self.problem.visited_units(j for j in seq if j != GOAL)

    def root(self, glider: int):
        graph = LpaGraph(self, glider)
        graph.compute_shortest_path()
        return graph.result(), graph

    def assign(self, glider, state: LpaGraph, assigned, waypoint):
        """Carry the parent's graph to the child; a (glider, set) met before reuses its repaired graph."""
        key = (glider, assigned)
        if key in self.memo:
            self.memo_hits += 1
        else:
            graph = state.copy()
            graph.assign(waypoint)
            self.memo[key] = (graph.result(), graph)
        return self.memo[key]


def solve(problem: VspProblem) -> VisitPlan:
    return upper_search(problem, LpaLowerLevel(problem), "blgs-lpa")
