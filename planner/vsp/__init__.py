"""Visitation sequence planning (thesis chapter 2): which glider visits which waypoints, in what order.

Every solver is a function ``solve(problem) -> VisitPlan``; all of them are exact and must agree on the
objective (unvisited interest points, then total distance).
"""
from __future__ import annotations

from planner.scenario import Scenario
from planner.vsp import blgs, dp, exhaustive, lpa
from planner.vsp.problem import VisitPlan, VspProblem

SOLVERS = {
    "blgs": blgs.solve,
    "blgs-lpa": lpa.solve,
    "exhaustive": exhaustive.solve,
    "dp": dp.solve,
}
#: ``auto`` picks the solver that scales best.
SOLVERS["auto"] = dp.solve


def plan_visits(scenario: Scenario, solver: str = "auto") -> VisitPlan:
    """Solve the VSP of a scenario with the named solver."""
    return SOLVERS[solver](VspProblem.from_scenario(scenario))
