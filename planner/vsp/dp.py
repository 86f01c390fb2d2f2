"""Exact VSP by subset dynamic programming (ours; scales far past BLGS).

Per glider, ``reach[mask, last]`` is the least distance flown from the start through exactly the waypoints of
``mask``, ending at ``last``, with every point reached within the energy available there. Less distance is
always at least as good (the energy available depends only on which thermals were visited, i.e. on ``mask``),
so this one number per state is exact — the energy resource needs no extra dimension. Layers of equal mask size
are computed as whole numpy arrays.

The gliders are then combined over disjoint masks: a subset-minimum transform for the first glider, a sweep over
each next glider's feasible masks, scored by ``distance - P_U * score visited`` (eq. 2.4.11's penalty times the
score in exact units, so a higher score always wins). Reported costs are recomputed exactly from the sequences.
"""
from __future__ import annotations

import math
import time

import numpy as np

from planner.vsp.problem import ProblemTooLarge, VisitPlan, VspProblem, infeasible_plan, plan_from_sequences

#: ``dp`` refuses instances whose estimate exceeds these (bytes of memory, seconds on one core of our machine).
MEMORY_LIMIT = 4 * 2**30
TIME_LIMIT = 600.0
#: seconds per (mask, last, next) step of the tables and per (mask, submask) step of the combination, measured
#: with bench/vsp.py-style missions on this machine (2 gliders x 16 waypoints 0.7 s, 3 x 16 5.6 s, 4 x 14 1.1 s)
TABLE_STEP_S = 2e-8
COMBINE_STEP_S = 1.1e-7


def estimate(problem: VspProblem) -> tuple[float, float]:
    """(bytes, seconds) ``solve`` needs: the tables grow as n_v 2^n n, the widest layer of the DP as C(n, n/2) n^2,
    and the combination of three or more gliders as 3^n per middle glider."""
    n, n_v = problem.n_wp, problem.n_v
    table = 2.0**n * n * 8
    memory = 3 * table + n_v * table + math.comb(n, n // 2) * n * n * 8 + 6 * 2.0**n * 8
    seconds = TABLE_STEP_S * n_v * 2.0**n * n * n + COMBINE_STEP_S * max(n_v - 2, 0) * 3.0**n
    return memory, seconds


def check_size(problem: VspProblem, memory_limit: float = MEMORY_LIMIT, time_limit: float = TIME_LIMIT) -> None:
    """Raise ProblemTooLarge, with a one-line reason, when the estimate is past either limit."""
    memory, seconds = estimate(problem)
    if memory > memory_limit or seconds > time_limit:
        raise ProblemTooLarge(f"dp: {problem.n_v} gliders and {problem.n_wp} waypoints need about "
                              f"{memory / 2**30:.3g} GiB and {seconds:.3g} s (limits {memory_limit / 2**30:.3g} GiB, "
                              f"{time_limit:.3g} s); use --solver lns (or auto) for large missions")


def _mask_sums(masks: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Sum of ``weights[b]`` over the bits b of each mask (integer weights stay exact)."""
    total = np.zeros(len(masks), dtype=weights.dtype)
    for b, w in enumerate(weights):
        total += ((masks >> b) & 1) * w
    return total


class GliderTable:
    """Subset DP of one glider: least route length for each exact set of visited waypoints."""

    def __init__(self, problem: VspProblem, glider: int):
        self.problem, self.glider = problem, glider
        n = problem.n_wp
        masks = np.arange(1 << n, dtype=np.int64)
        bits = (masks[:, None] >> np.arange(n)) & 1
        self.budget = problem.energy[glider] + bits @ problem.delta   # energy after visiting the mask
        self.reach = np.full((1 << n, n), np.inf)
        self._fill(masks, _mask_sums(masks, np.ones(n, dtype=np.int64)))
        home = self.reach + problem.to_goal[glider][None, :]
        home[home > self.budget[:, None]] = np.inf
        self.length = home.min(axis=1, initial=np.inf)                 # start -> mask -> goal
        direct = problem.start_goal[glider]
        self.length[0] = direct if direct <= problem.energy[glider] else np.inf

    def _fill(self, masks: np.ndarray, sizes: np.ndarray) -> None:
        p, g, n = self.problem, self.glider, self.problem.n_wp
        first = p.from_start[g] <= p.energy[g]
        self.reach[1 << np.arange(n)[first], np.arange(n)[first]] = p.from_start[g][first]
        for size in range(1, n):
            layer = masks[sizes == size]
            best_in = np.min(self.reach[layer][:, :, None] + p.dist[None, :, :], axis=1)   # (m, next)
            ok = (best_in <= self.budget[layer][:, None]) & ((layer[:, None] >> np.arange(n)) & 1 == 0)
            rows, nxt = np.nonzero(ok)
            self.reach[layer[rows] | (1 << nxt), nxt] = best_in[rows, nxt]

    def sequence(self, mask: int) -> tuple[int, ...]:
        """Recover the visiting order of a feasible mask by walking the DP back from the goal."""
        p, g = self.problem, self.glider
        if mask == 0:
            return ()
        home = self.reach[mask] + p.to_goal[g]
        last = int(np.argmin(np.where(home <= self.budget[mask], home, np.inf)))
        order = [last]
        while mask != (1 << last):
            prev = mask ^ (1 << last)
            arrive = self.reach[prev] + p.dist[:, last]
            last = int(np.argmin(np.where(np.isclose(arrive, self.reach[mask, last], rtol=1e-12, atol=1e-9),
                                          self.reach[prev], np.inf)))
            order.append(last)
            mask = prev
        return tuple(reversed(order))


def _subset_minimum(score: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """best[M] = min over submasks m of score[m], with the argmin mask (zeta transform over bits)."""
    best, arg = score.copy(), np.arange(len(score), dtype=np.int64)
    masks = np.arange(len(score), dtype=np.int64)
    for b in range(n):
        has = masks[(masks >> b) & 1 == 1]
        better = best[has ^ (1 << b)] < best[has]
        best[has[better]] = best[has[better] ^ (1 << b)]
        arg[has[better]] = arg[has[better] ^ (1 << b)]
    return best, arg


def _supersets(mask: int, n: int) -> np.ndarray:
    """All masks of n bits that contain ``mask``."""
    free = np.array([b for b in range(n) if not (mask >> b) & 1], dtype=np.int64)
    subs = ((np.arange(1 << len(free), dtype=np.int64)[:, None] >> np.arange(len(free))) & 1) @ (1 << free)
    return subs | mask


def _combine(scores: list[np.ndarray], n: int) -> list[int] | None:
    """Choose disjoint masks, one per glider, minimising the summed score; None when nothing is feasible.

    ``best[M]`` is the best score of the gliders so far using only waypoints of M. Each middle glider costs a sweep
    over its feasible masks and their supersets (3^n at worst); the last glider needs ``best`` only on the full set,
    which is one vectorised pass.
    """
    full = (1 << n) - 1
    best, choice = _subset_minimum(scores[0], n)
    choices = [choice]                       # choices[k][M]: mask of glider k in the best plan within M
    for score in scores[1:-1]:
        new_best, new_choice = np.full_like(best, np.inf), np.zeros_like(choice)
        for m in np.flatnonzero(np.isfinite(score)):
            sup = _supersets(int(m), n)
            candidate = score[m] + best[sup ^ m]
            better = candidate < new_best[sup]
            new_best[sup[better]] = candidate[better]
            new_choice[sup[better]] = m
        best = new_best
        choices.append(new_choice)
    if len(scores) > 1:
        masks = np.arange(1 << n, dtype=np.int64)
        total = scores[-1] + best[full ^ masks]
        last = int(np.argmin(total))
        best = np.full_like(best, np.inf)
        best[full] = total[last]
        choices.append(np.full_like(choice, last))
    if not np.isfinite(best[full]):
        return None
    masks, rest = [], full
    for k in range(len(scores) - 1, -1, -1):
        m = int(choices[k][rest])
        masks.append(m)
        rest ^= m
    return masks[::-1]


def solve(problem: VspProblem) -> VisitPlan:
    check_size(problem)
    started = time.perf_counter()
    n = problem.n_wp
    tables = [GliderTable(problem, g) for g in range(problem.n_v)]
    masks = np.arange(1 << n, dtype=np.int64)
    units = _mask_sums(masks, problem.units)
    scores = [t.length - problem.penalty * units for t in tables]
    chosen = _combine(scores, n)
    stats = {"time_s": time.perf_counter() - started, "states": problem.n_v * (1 << n) * n,
             "feasible_sets": int(sum(np.isfinite(t.length).sum() for t in tables))}
    if chosen is None:
        return infeasible_plan("dp", problem, stats)
    return plan_from_sequences("dp", problem, [t.sequence(m) for t, m in zip(tables, chosen)], stats)
