"""Visitation sequence planning (thesis chapter 2): which glider visits which waypoints, in what order.

Every solver is a function ``solve(problem) -> VisitPlan``. The exact ones (``dp``, ``blgs``, ``blgs-lpa``,
``exhaustive``) agree on the objective (greatest score visited, then least total distance); ``lns`` is the anytime
solver for large missions, and ``auto`` picks ``dp`` while its estimated memory and time are small, ``lns``
otherwise, recording its choice and the reason in ``stats["auto"]``.
"""
from __future__ import annotations

import contextlib
import contextvars

from planner.scenario import Scenario
from planner.vsp import blgs, dp, exhaustive, lns, lpa
from planner.vsp.guard import check_size, memory_limit_bytes
from planner.vsp.problem import ProblemTooLarge, VisitPlan, VspProblem

__all__ = ["SOLVERS", "ProblemTooLarge", "VisitPlan", "VspProblem", "lns_options", "plan_visits"]

#: ``auto`` takes ``dp`` while its estimate is within these (bytes, seconds).
AUTO_MEMORY = 2**30
AUTO_SECONDS = 5.0          # the default time limit of lns: past it, dp is the slower answer

#: Options of the anytime solver (time_limit, seed, iterations, patience), set by :func:`lns_options`.
_LNS_OPTIONS: contextvars.ContextVar[dict | None] = contextvars.ContextVar("lns_options", default=None)


@contextlib.contextmanager
def lns_options(**options):
    """Run the enclosed planning with these options for ``lns`` (and ``auto`` when it picks ``lns``); the plan
    pipeline above the solvers need not know them."""
    token = _LNS_OPTIONS.set({k: v for k, v in options.items() if v is not None})
    try:
        yield
    finally:
        _LNS_OPTIONS.reset(token)


def solve_lns(problem: VspProblem) -> VisitPlan:
    return lns.solve(problem, **(_LNS_OPTIONS.get() or {}))


def choose(problem: VspProblem) -> tuple[str, str]:
    """The solver ``auto`` takes for this problem, and why."""
    memory, seconds = dp.estimate(problem)
    sizes = f"{problem.n_v} gliders, {problem.n_wp} waypoints: dp needs about {memory / 2**20:.3g} MiB, {seconds:.3g} s"
    if memory <= AUTO_MEMORY and seconds <= AUTO_SECONDS:
        return "dp", f"{sizes}, within {AUTO_MEMORY / 2**20:.0f} MiB and {AUTO_SECONDS:g} s: exact dp"
    return "lns", f"{sizes}, beyond {AUTO_MEMORY / 2**20:.0f} MiB or {AUTO_SECONDS:g} s: anytime lns"


def solve_auto(problem: VspProblem) -> VisitPlan:
    name, reason = choose(problem)
    plan = SOLVERS[name](problem)
    plan.stats["auto"] = {"chose": name, "why": reason}
    return plan


SOLVERS = {
    "blgs": blgs.solve,
    "blgs-lpa": lpa.solve,
    "exhaustive": exhaustive.solve,
    "dp": dp.solve,
    "lns": solve_lns,
    "auto": solve_auto,
}


def plan_visits(scenario: Scenario, solver: str = "auto") -> VisitPlan:
    """Solve the VSP of a scenario with the named solver (ProblemTooLarge, before any allocation, when it would
    need more memory or time than allowed: see ``planner.vsp.guard``)."""
    problem = VspProblem.from_scenario(scenario)
    check_size(problem, solver, memory_limit_bytes(scenario))
    return SOLVERS[solver](problem)
