"""The plan document: what the planner hands to the harness (``plan.json``) and to people (the summary).

Kept separate from the solvers so that they return plain result types and never format anything.
"""
from __future__ import annotations

import json
from pathlib import Path

from planner.scenario import Scenario
from planner.vsp.problem import VisitPlan, VspProblem


class InfeasibleScenario(Exception):
    """No joint plan exists; the message names the gliders concerned (a result, not a crash)."""


def explain_infeasible(scenario: Scenario) -> str:
    """Say which gliders make the scenario infeasible and why."""
    from planner.vsp.dp import GliderTable   # local: only needed on the failure path

    problem = VspProblem.from_scenario(scenario)
    hopeless = [g.id for i, g in enumerate(scenario.gliders)
                if not (GliderTable(problem, i).length < float("inf")).any()]
    if hopeless:
        return (f"no feasible plan: glider(s) {', '.join(hopeless)} cannot reach the goal "
                "whatever thermals they are given")
    needy = [g.id for i, g in enumerate(scenario.gliders) if problem.start_goal[i] > problem.energy[i]]
    return (f"no feasible plan: glider(s) {', '.join(needy)} each need a thermal to reach the goal, "
            "and they cannot all have one (a thermal serves one glider)")


def vsp_section(scenario: Scenario, plan: VisitPlan) -> dict:
    """The ``vsp`` section of plan.json."""
    if not plan.feasible:
        raise InfeasibleScenario(explain_infeasible(scenario))
    waypoints = scenario.waypoints
    gliders = []
    for glider, seq, cost in zip(scenario.gliders, plan.sequences, plan.costs):
        gain = sum(waypoints[j].energy_m for j in seq if j >= len(scenario.interest_points))
        gliders.append({
            "id": glider.id,
            "sequence": [waypoints[j].id for j in seq] + ["goal"],
            "cost_m": cost,
            "energy_m": glider.energy_m,
            "thermal_energy_m": gain,
            "margin_m": glider.energy_m + gain - cost,
        })
    return {
        "gliders": gliders,
        "unvisited": [waypoints[j].id for j in plan.unvisited],
        "total_cost_m": plan.total_cost,
        "stats": plan.stats,
    }


def plan_document(scenario: Scenario, plan: VisitPlan, solver: str) -> dict:
    return {"scenario": scenario.name, "solver": solver, "vsp": vsp_section(scenario, plan)}


def write_plan(document: dict, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")
    return path


def summary_lines(document: dict) -> list[str]:
    """A readable summary of a plan document, one line per glider."""
    vsp = document["vsp"]
    lines = [f"scenario {document['scenario']}  solver {document['solver']}  "
             f"time {vsp['stats'].get('time_s', 0.0):.3f} s"]
    for g in vsp["gliders"]:
        lines.append(f"  {g['id']:>8}: start -> {' -> '.join(g['sequence'])}   "
                     f"{g['cost_m']:9.1f} m of {g['energy_m'] + g['thermal_energy_m']:9.1f} m "
                     f"(margin {g['margin_m']:.1f} m)")
    lines.append(f"  unvisited: {', '.join(vsp['unvisited']) or 'none'}   total {vsp['total_cost_m']:.1f} m")
    return lines
