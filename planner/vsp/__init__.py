"""Visitation sequence planning (thesis chapter 2): which glider visits which waypoints, in what order.

Every solver is a function ``solve(problem) -> VisitPlan``; all of them are exact and must agree on the
objective (unvisited interest points, then total distance).
"""
from __future__ import annotations

from planner.scenario import Scenario
from planner.vsp import blgs, dp, exhaustive, lpa
from planner.vsp.guard import ProblemTooLarge, check_size, memory_limit_bytes
from planner.vsp.problem import VisitPlan, VspProblem

__all__ = ["SOLVERS", "ProblemTooLarge", "VisitPlan", "VspProblem", "plan_visits"]

SOLVERS = {
    "blgs": blgs.solve,
    "blgs-lpa": lpa.solve,
    "exhaustive": exhaustive.solve,
    "dp": dp.solve,
}
#: ``auto`` picks the solver that scales best.
SOLVERS["auto"] = dp.solve


def plan_visits(scenario: Scenario, solver: str = "auto") -> VisitPlan:
    """Solve the VSP of a scenario with the named solver (ProblemTooLarge, before any allocation, when it would
    need more memory or time than allowed: see ``planner.vsp.guard``)."""
    problem = VspProblem.from_scenario(scenario)
    check_size(problem, solver, memory_limit_bytes(scenario))
    return SOLVERS[solver](problem)
