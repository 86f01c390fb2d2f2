"""The visitation sequence planning problem in array form, and the plan every solver returns.

Semantics (chapter 2 of the thesis, made precise): each glider flies start -> distinct waypoints -> goal.
Reaching each next point, the goal included, is feasible when the cumulative straight-line distance so far is
at most the glider's range epsilon plus the Delta of the thermals it visited strictly before that point. Each
waypoint serves at most one glider. Objective: the greatest total score of the interest points visited (every
point scores 1 unless the scenario says otherwise), then the least total distance.

Scores are compared exactly, as integers: ``score_units`` expresses each score in steps of 10^-6 of the smallest
score (or of 10^-12 of the largest, when they span more than that), divided by their greatest common divisor: equal
scores are 1 unit each, so the thesis objective (the count of points visited) is unchanged, and scores 1 and 3 are
1 and 3 units. Scores closer than that step are the same score.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from functools import reduce

import numpy as np

from planner.scenario import Scenario

SCORE_STEPS = 10**6
MAX_STEPS = 10**12      # largest score in units, so that sums over thousands of points stay far inside int64


class ProblemTooLarge(ValueError):
    """A solver refuses an instance past its size limit (the message names the size and what to use instead)."""


def score_units(score: np.ndarray) -> np.ndarray:
    """Scores as exact integers (see the module docstring); thermals (score 0) stay 0."""
    positive = score[score > 0]
    if len(positive) == 0:
        return np.zeros(len(score), dtype=np.int64)
    step = max(float(positive.min()) / SCORE_STEPS, float(positive.max()) / MAX_STEPS)
    steps = np.rint(score / step).astype(np.int64)
    steps[(score > 0) & (steps == 0)] = 1
    return steps // max(reduce(math.gcd, steps.tolist(), 0), 1)


@dataclass(frozen=True)
class VspProblem:
    """Distances and energies of a scenario, indexed by waypoint number (interest points first)."""

    n_ip: int
    delta: np.ndarray          # (n_wp,) range added by each waypoint (0 for interest points)
    dist: np.ndarray           # (n_wp, n_wp) waypoint-to-waypoint distance
    from_start: np.ndarray     # (n_v, n_wp) distance from each glider's start
    to_goal: np.ndarray        # (n_v, n_wp) distance to each glider's goal
    start_goal: np.ndarray     # (n_v,) direct distance start -> goal
    energy: np.ndarray         # (n_v,) range epsilon of each glider
    score: np.ndarray | None = None   # (n_wp,) score of each waypoint (0 for thermals); None: 1 per interest point
    units: np.ndarray = field(init=False, repr=False)   # (n_wp,) the scores as exact integers

    def __post_init__(self):
        if self.score is None:
            object.__setattr__(self, "score", (np.arange(self.n_wp) < self.n_ip).astype(float))
        object.__setattr__(self, "units", score_units(self.score))

    @property
    def n_wp(self) -> int:
        return self.dist.shape[0]

    @property
    def n_v(self) -> int:
        return len(self.energy)

    @property
    def penalty(self) -> float:
        """P_U of eq. 2.4.11: more than all the energy the team could ever have."""
        return float(self.energy.sum() + self.delta.sum() + 1.0)

    def visited_units(self, waypoints) -> int:
        """Total score, in exact units, of these waypoints."""
        return int(sum(int(self.units[j]) for j in waypoints))

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> "VspProblem":
        wp = np.array([w.at for w in scenario.waypoints], dtype=float).reshape(-1, 2)
        starts = np.array([g.start for g in scenario.gliders], dtype=float)
        goals = np.array([g.goal for g in scenario.gliders], dtype=float)
        delta = np.array([0.0] * len(scenario.interest_points) + [t.energy_m for t in scenario.thermals])
        score = np.array([p.score for p in scenario.interest_points] + [0.0] * len(scenario.thermals))
        return cls(
            n_ip=len(scenario.interest_points),
            delta=delta,
            dist=np.linalg.norm(wp[:, None, :] - wp[None, :, :], axis=-1),
            from_start=np.linalg.norm(starts[:, None, :] - wp[None, :, :], axis=-1),
            to_goal=np.linalg.norm(goals[:, None, :] - wp[None, :, :], axis=-1),
            start_goal=np.linalg.norm(starts - goals, axis=-1),
            energy=np.array([g.energy_m for g in scenario.gliders], dtype=float),
            score=score,
        )

    def min_separation(self, glider: int, waypoints) -> float:
        """E_min of eq. 2.4.6: the least cost between any two of these waypoints, the start and the goal (in
        either direction: costs in wind are not symmetric)."""
        waypoints = list(waypoints)
        values = [self.start_goal[glider]]
        values += [self.from_start[glider, j] for j in waypoints] + [self.to_goal[glider, j] for j in waypoints]
        values += [min(self.dist[a, b], self.dist[b, a]) for a, b in itertools.combinations(waypoints, 2)]
        return float(min(values))

    def route_length(self, glider: int, sequence: tuple[int, ...]) -> float | None:
        """Length of start -> sequence -> goal, or None when some point of it cannot be reached."""
        budget = float(self.energy[glider])
        travelled, last = 0.0, None
        for j in sequence:
            travelled += self.from_start[glider, j] if last is None else self.dist[last, j]
            if travelled > budget:
                return None
            budget += self.delta[j]
            last = j
        travelled += self.start_goal[glider] if last is None else self.to_goal[glider, last]
        return None if travelled > budget else float(travelled)


@dataclass(frozen=True)
class VisitPlan:
    """A solver's answer: one waypoint sequence per glider (goal implied), or infeasible."""

    solver: str
    sequences: tuple[tuple[int, ...], ...] | None
    costs: tuple[float, ...] | None
    n_ip: int
    stats: dict = field(default_factory=dict)
    score: tuple[float, ...] = ()      # per waypoint, as in the problem
    units: tuple[int, ...] = ()        # per waypoint, exact (VspProblem.units)

    @property
    def feasible(self) -> bool:
        return self.sequences is not None

    @property
    def unvisited(self) -> tuple[int, ...]:
        visited = {j for seq in self.sequences or () for j in seq}
        return tuple(j for j in range(self.n_ip) if j not in visited)

    @property
    def total_cost(self) -> float:
        return math.fsum(self.costs) if self.costs else math.inf

    @property
    def visited(self) -> tuple[int, ...]:
        return tuple(j for seq in self.sequences or () for j in seq)

    @property
    def total_score(self) -> float:
        return math.fsum(self.score[j] for j in self.visited)

    @property
    def unvisited_score(self) -> float:
        return math.fsum(self.score[j] for j in self.unvisited)

    def objective(self) -> tuple[int, float]:
        """(minus the total score in exact units, total distance), compared lexicographically."""
        if not self.feasible:
            return (1, math.inf)
        return (-sum(self.units[j] for j in self.visited), self.total_cost)

    def check(self, problem: VspProblem) -> None:
        """Raise AssertionError unless every route is feasible, waypoints are disjoint and costs are right."""
        if not self.feasible:
            return
        used = [j for seq in self.sequences for j in seq]
        assert len(used) == len(set(used)), f"waypoint served twice: {self.sequences}"
        for glider, (seq, cost) in enumerate(zip(self.sequences, self.costs)):
            length = problem.route_length(glider, seq)
            assert length is not None, f"glider {glider} route {seq} is infeasible"
            assert math.isclose(length, cost, rel_tol=1e-9, abs_tol=1e-6), (length, cost)


def infeasible_plan(solver: str, problem: VspProblem, stats: dict) -> VisitPlan:
    return VisitPlan(solver, None, None, problem.n_ip, stats, tuple(problem.score.tolist()),
                     tuple(problem.units.tolist()))


def plan_from_sequences(solver: str, problem: VspProblem, sequences, stats: dict) -> VisitPlan:
    """Build a plan from per-glider sequences, recomputing each cost exactly from the problem."""
    sequences = tuple(tuple(int(j) for j in seq) for seq in sequences)
    costs = tuple(problem.route_length(g, seq) for g, seq in enumerate(sequences))
    if any(c is None for c in costs):
        raise AssertionError(f"{solver} produced an infeasible route: {sequences}")
    return VisitPlan(solver, sequences, costs, problem.n_ip, stats, tuple(problem.score.tolist()),
                     tuple(problem.units.tolist()))
