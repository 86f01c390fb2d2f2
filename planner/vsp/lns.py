"""Anytime VSP for large missions (20-200 waypoints): adaptive large-neighbourhood search with route local search.

Same problem, feasibility rule and objective as the exact solvers (greatest score, then least distance; thermals
refill range): this solver trades the proof of optimality for scale. Design (after the destroy-and-repair
searches that lead the Team Orienteering Problem literature, and PyVRP's route operators):

* start: every glider that cannot fly straight to its goal first gets the shortest chain of thermals that makes
  it reachable (a best-first search; gliders are tried in turn so that they do not compete for one thermal);
* each iteration removes a few waypoints (at random, the worst score per distance saved, a cluster around a
  random point, or one whole route), re-inserts interest points greedily by score per added distance (with
  noise), adds a thermal where the net range it gives lets more points in, shortens every route (2-opt, or-opt,
  relocate and swap between gliders, costs always read in the direction flown) and inserts again;
* acceptance by simulated annealing on the score, restarting from the best after a stretch without progress;
* a pool of the routes of every plan near the best (``_RoutePool``), recombined by a set-packing MIP after every
  COMBINE_AFTER steps without a new best: a plan made of routes met in different plans, which no single move
  reaches (the route pools of the leading TOP heuristics), becomes the current plan.

``stats["score_bound"]`` is an upper bound on the score of any plan (:mod:`planner.vsp.bound`), so the gap to
it bounds how far from optimal the answer can be. The moves live in :mod:`planner.vsp._lns_kernel`, compiled
by numba (cached on disk after the first run).

Stopping, and reproducibility: the search stops after ``iterations`` steps, or after ``patience`` steps without a
better plan, or at ``time_limit`` seconds of wall time (counted from the first plan, after numba has compiled
or loaded the kernel: ``stats["start_s"]``), whichever comes first. The first two are deterministic: a
run that stops by them is a pure function of the problem and ``seed``. ``stats["stopped_by"]`` says which rule
ended the run; give ``iterations`` (or a ``patience`` that is reached in time) for results that reproduce.
"""
from __future__ import annotations

import heapq
import itertools
import sys
import time

import numpy as np
from scipy import sparse
from scipy.optimize import Bounds, LinearConstraint, linprog, milp

from planner.vsp.bound import score_upper_bound
from planner.vsp.problem import (
    VisitPlan,
    VspProblem,
    infeasible_plan,
    plan_from_sequences,
)

DEFAULT_TIME_LIMIT = 5.0
CHUNK = 16                 # iterations between two looks at the clock
TEMPERATURE = 2.0          # a point of the top score is kept with probability e^-0.5 (restarts from the best bound it)
RESET_AFTER = 1000         # steps without a new best before the search restarts from the best
CHAIN_EXPANSIONS = 20000   # work allowed to the thermal-chain search of one glider
COMBINE_AFTER = 2000       # steps without a new best between two recombinations of the route pool
POOL_GROWTH = 1.2          # ... which it waits for until the pool has grown by this factor
POOL_COLUMNS = 2000        # the routes last added to the pool that a recombination takes


def default_patience(problem: VspProblem) -> int:
    """Steps without progress before stopping: grows with the size, since large missions improve more slowly."""
    return 1000 + 100 * problem.n_wp


def arrays(problem: VspProblem) -> tuple:
    """The problem as the kernel reads it (``delta`` per glider, so that it may differ between gliders; ``legs``
    every leg cost per glider in one table, start as the last row and goal as the last column). Every array is
    writeable, whatever the number of gliders, so that numba compiles (and caches) the kernel for one signature."""
    n_v, n = problem.n_v, problem.n_wp
    delta = np.array(np.broadcast_to(np.atleast_2d(problem.delta), (n_v, n)), dtype=float, order="C")   # not a view
    legs = np.empty((n_v, n + 1, n + 1))
    legs[:, :n, :n] = problem.dist
    legs[:, n, :n] = problem.from_start
    legs[:, :n, n] = problem.to_goal
    legs[:, n, n] = problem.start_goal
    return (np.ascontiguousarray(problem.dist, dtype=float), np.ascontiguousarray(problem.from_start, dtype=float),
            np.ascontiguousarray(problem.to_goal, dtype=float), np.ascontiguousarray(problem.start_goal, dtype=float),
            np.ascontiguousarray(problem.energy, dtype=float), delta,
            np.ascontiguousarray(problem.units, dtype=np.int64), legs)


def empty_solution(problem: VspProblem) -> tuple:
    n_v, n = problem.n_v, problem.n_wp
    return (np.zeros((n_v, n + 1), dtype=np.int64), np.zeros(n_v, dtype=np.int64), np.full(n, -1, dtype=np.int64),
            np.zeros((n_v, n + 2)), np.zeros((n_v, n + 2)), np.zeros((n_v, n + 2)), np.zeros(n_v))


def thermal_chain(problem: VspProblem, glider: int, banned: set[int]) -> tuple[int, ...] | None:
    """Least-distance thermal sequence that lets the glider reach its goal (best-first), or None when none is
    found within CHAIN_EXPANSIONS expansions. Needed only when the goal is out of direct reach."""
    thermals = [t for t in range(problem.n_ip, problem.n_wp) if t not in banned and problem.delta[t] > 0]
    tie = itertools.count()
    open_set = [(0.0, next(tie), (), float(problem.energy[glider]))]
    seen = set()
    for _ in range(CHAIN_EXPANSIONS):
        if not open_set:
            return None
        travelled, _, chain, budget = heapq.heappop(open_set)
        last = chain[-1] if chain else None
        home = problem.start_goal[glider] if last is None else problem.to_goal[glider, last]
        if travelled + home <= budget:
            return chain
        key = (last, frozenset(chain))
        if key in seen:
            continue
        seen.add(key)
        for t in thermals:
            leg = problem.from_start[glider, t] if last is None else problem.dist[last, t]
            if t not in chain and travelled + leg <= budget:
                heapq.heappush(open_set, (travelled + leg, next(tie), chain + (t,), budget + problem.delta[t]))
    return None


def initial_chains(problem: VspProblem) -> list[tuple[int, ...]] | None:
    """A thermal chain per glider (empty when it can fly straight home), no thermal shared; None if not found."""
    for first in range(problem.n_v):
        order = list(range(first, problem.n_v)) + list(range(first))
        chains: dict[int, tuple[int, ...]] = {}
        for g in order:
            chain = thermal_chain(problem, g, {t for c in chains.values() for t in c})
            if chain is None:
                break
            chains[g] = chain
        else:
            return [chains[g] for g in range(problem.n_v)]
    return None


def solve(problem: VspProblem, time_limit: float = DEFAULT_TIME_LIMIT, seed: int = 0,
          iterations: int | None = None, patience: int | None = None) -> VisitPlan:
    started = time.perf_counter()
    chains = initial_chains(problem)
    if chains is None:
        return infeasible_plan("lns", problem, {"time_s": time.perf_counter() - started,
                                                "note": "no thermal chain found that brings every glider home"})
    if problem.n_wp == 0:
        return plan_from_sequences("lns", problem, chains, {"time_s": time.perf_counter() - started})
    from planner.vsp import (
        _lns_kernel as kernel,  # numba: imported (and compiled or loaded) only when used
    )

    _say_if_compiling(kernel)
    P, current = arrays(problem), empty_solution(problem)
    for g, chain in enumerate(chains):
        kernel.refresh(P, current, g)
        for p, t in enumerate(chain):
            kernel.insert(P, current, g, p, t)
    kernel.seed(seed)
    kernel.repair(P, current, 0.0, 3, 1.0)
    kernel.improve(P, current)
    best, trial = [tuple(a.copy() for a in current) for _ in range(2)]
    pool = _RoutePool(P)
    kernel.iterate(P, current, best, trial, 0, TEMPERATURE, RESET_AFTER, 0, pool.buffer)   # compiled (or loaded)
    run = _Run(time.perf_counter(), iterations, patience or default_patience(problem), time_limit)
    while not run.stop():
        steps, before = run.next_chunk(), run.since_best
        run.since_best, found, filled = kernel.iterate(P, current, best, trial, steps, TEMPERATURE, RESET_AFTER,
                                                       run.since_best, pool.buffer)
        pool.add(filled)
        run.done(steps, found)
        if run.since_best // COMBINE_AFTER > before // COMBINE_AFTER and pool.grown():
            routes = pool.combine(best, max(run.time_left(), 0.01))
            if routes is not None and kernel.adopt(P, current, best, *routes):
                run.found_best()
    stats = run.stats(seed) | {"time_s": time.perf_counter() - started, "start_s": run.started - started,
                               "score_bound": score_upper_bound(problem)}
    return plan_from_sequences("lns", problem, _sequences(best), stats)


def _say_if_compiling(kernel) -> None:
    """One line on stderr when numba is about to compile the kernel (a minute of silence otherwise): this process
    has not compiled it and numba's disk cache holds no build of it for this CPU."""
    dispatcher = kernel.iterate
    try:
        machine = dispatcher.targetctx.codegen().magic_tuple()
        cached = any(key[1] == machine for key in dispatcher._cache._cache_file._load_index())
    except AttributeError:              # numba's cache internals moved: plan without the message
        return
    if not dispatcher.signatures and not cached:
        print("compiling the LNS kernel (first use, about a minute; cached afterwards)", file=sys.stderr, flush=True)


def _sequences(solution: tuple) -> list[tuple[int, ...]]:
    seq, length = solution[0], solution[1]
    return [tuple(int(j) for j in seq[g, :length[g]]) for g in range(len(length))]


class _RoutePool:
    """The routes of the plans near the best that the search has met (``kernel.iterate`` says which; the cheapest
    order of each set of waypoints, per class of identical gliders), recombined by a set-packing MIP into the best
    plan they make: the route pools that the leading Team Orienteering Problem heuristics add to their
    destroy-and-repair search, since a plan that no single move reaches is often made of routes met in different
    plans."""

    def __init__(self, P: tuple):
        legs, energy, delta, units = P[7], P[4], P[5], P[6]
        classes: dict = {}
        self.glider_class = np.array([classes.setdefault((legs[g].tobytes(), energy[g], delta[g].tobytes()),
                                                         len(classes)) for g in range(len(energy))])
        self.units, self.routes, self.combined = units, {}, 0
        rows, n = CHUNK * len(energy), len(units)
        self.buffer = (np.zeros((rows, n + 1), dtype=np.int64), np.zeros(rows, dtype=np.int64),
                       np.zeros(rows, dtype=np.int64), np.zeros(rows))

    def add(self, filled: int) -> None:
        """Take the first ``filled`` routes of the kernel's buffer (``kernel.harvest``)."""
        seq, length, glider, cost = self.buffer
        for k in range(filled):
            route = seq[k, :length[k]]
            key = (int(self.glider_class[glider[k]]), np.sort(route).tobytes())
            known = self.routes.get(key)
            if known is None or cost[k] < known[0]:
                self.routes[key] = (float(cost[k]), route.copy())

    def grown(self) -> bool:
        """Whether the pool has grown by POOL_GROWTH since the last recombination, which would find the same
        plan again: each takes 0.01-0.2 s, but up to 2 s when the MIP must run on 2000 routes of 60 points."""
        return len(self.routes) >= POOL_GROWTH * self.combined

    def combine(self, best: tuple, time_limit: float) -> tuple[np.ndarray, np.ndarray] | None:
        """The plan of greatest score, then least distance, made of one route per glider from the POOL_COLUMNS
        routes last added to the pool and the routes of the ``best`` plan (so that there always is one), as
        ``(seq, length)`` for ``kernel.adopt``; None when HiGHS finds none within ``time_limit`` seconds. The
        recent routes are those of the region searched now, and their number bounds the MIP's time."""
        recent = itertools.islice(reversed(self.routes.items()), POOL_COLUMNS)
        columns = [(c, cost, route) for (c, _), (cost, route) in recent]
        columns += [(self.glider_class[g], cost, best[0][g, :m].copy())
                    for g, (m, cost) in enumerate(zip(best[1], best[6]))]
        columns = [(c, int(self.units[route].sum()), cost, route) for c, cost, route in columns]
        self.combined = len(self.routes)
        chosen = _set_packing(*self._model(columns), time_limit)
        return None if chosen is None else self._plan(columns, chosen)

    def _model(self, columns: list) -> tuple:
        """The set packing of ``columns``: objective, a row per waypoint (at most once) and a row per glider class
        (as many routes as gliders), and per route its upper bound (the empty route may serve several)."""
        n, n_class = len(self.units), int(self.glider_class.max()) + 1
        counts = np.bincount(self.glider_class, minlength=n_class)
        rows = [j for _, _, _, route in columns for j in route] + [n + c for c, *_ in columns]
        cols = [k for k, (*_, route) in enumerate(columns) for _ in route] + list(range(len(columns)))
        matrix = sparse.csc_array((np.ones(len(rows)), (rows, cols)), shape=(n + n_class, len(columns)))
        units = np.array([u for _, u, _, _ in columns], dtype=float)
        cost = np.array([c for _, _, c, _ in columns])
        objective = -units + cost / (len(self.glider_class) * (cost.max(initial=0.0) + 1.0))   # cost: ties only
        upper = np.array([1.0 if len(route) else counts[c] for c, _, _, route in columns])
        return objective, matrix[:n], matrix[n:], counts, upper

    def _plan(self, columns: list, chosen: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        seq = np.zeros((len(self.glider_class), len(self.units) + 1), dtype=np.int64)
        length = np.zeros(len(self.glider_class), dtype=np.int64)
        free = {c: list(np.flatnonzero(self.glider_class == c)) for c in set(self.glider_class.tolist())}
        for (c, _, _, route), times in zip(columns, chosen):
            for _ in range(times):
                g = free[c].pop(0)
                seq[g, :len(route)], length[g] = route, len(route)
        return seq, length


def _set_packing(objective: np.ndarray, packing: sparse.csc_array, assign: sparse.csc_array, counts: np.ndarray,
                 upper: np.ndarray, time_limit: float) -> np.ndarray | None:
    """min objective.x s.t. packing.x <= 1, assign.x = counts, 0 <= x <= upper, x integer. The LP relaxation's
    vertex (dual simplex) is mostly integral on these pools and 4 times faster than HiGHS's MIP (0.16 s against
    0.63 s on 3000 routes of 60 points), so the MIP runs only when it is not. Presolve is off: on these set
    packings it took 90 % of the MIP's time and removed nothing."""
    options = {"time_limit": time_limit, "presolve": False}
    relaxed = linprog(objective, A_ub=packing, b_ub=np.ones(packing.shape[0]), A_eq=assign, b_eq=counts,
                      bounds=np.column_stack([np.zeros(len(upper)), upper]), method="highs-ds", options=options)
    if relaxed.x is not None and np.allclose(relaxed.x, np.rint(relaxed.x), atol=1e-6):
        return np.rint(relaxed.x).astype(int)
    result = milp(objective, integrality=np.ones(len(upper)), bounds=Bounds(0.0, upper),
                  constraints=[LinearConstraint(packing, 0.0, 1.0), LinearConstraint(assign, counts, counts)],
                  options=options)
    return None if result.x is None else np.rint(result.x).astype(int)


class _Run:
    """Book-keeping of the stopping rules and of when the best plan was found."""

    def __init__(self, started: float, iterations: int | None, patience: int, time_limit: float):
        self.started, self.iterations, self.patience, self.time_limit = started, iterations, patience, time_limit
        self.count, self.since_best, self.best_at, self.best_time, self.stopped_by = 0, 0, 0, 0.0, ""

    def stop(self) -> bool:
        if self.iterations is not None and self.count >= self.iterations:
            self.stopped_by = "iterations"
        elif self.since_best >= self.patience:
            self.stopped_by = "patience"
        elif time.perf_counter() - self.started >= self.time_limit:
            self.stopped_by = "time-limit"
        return bool(self.stopped_by)

    def next_chunk(self) -> int:
        steps = min(CHUNK, self.patience - self.since_best)
        return steps if self.iterations is None else min(steps, self.iterations - self.count)

    def time_left(self) -> float:
        return self.time_limit - (time.perf_counter() - self.started)

    def done(self, steps: int, found: bool) -> None:
        self.count += steps
        if found:
            self.best_at, self.best_time = self.count - self.since_best, time.perf_counter() - self.started

    def found_best(self) -> None:
        """The pool's recombination gave a new best plan, after the last step."""
        self.since_best = 0
        self.done(0, True)

    def stats(self, seed: int) -> dict:
        return {"time_s": time.perf_counter() - self.started, "iterations": self.count, "seed": seed,
                "stopped_by": self.stopped_by, "best_iteration": self.best_at, "time_to_best_s": self.best_time}
