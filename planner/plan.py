"""The plan document: what the planner hands to the harness (``plan.json``) and to people (the summary).

Kept separate from the solvers so that they return plain result types and never format anything.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from planner.epp import GliderRoute, Leg, RoutePlan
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
    """The ``vsp`` section of plan.json (of a feasible plan: ``plan_scenario`` checks)."""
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
        "total_score": plan.total_score,
        "unvisited_score": plan.unvisited_score,
        "total_cost_m": plan.total_cost,
        "stats": plan.stats,
    }


def _energy_check(scenario: Scenario, route: GliderRoute) -> tuple[bool, float]:
    """Does the glider reach every point of its PH route within the energy there (same rule as VSP, with arc
    length in place of straight-line distance)? Returns (feasible, margin at the goal in metres of range)."""
    thermals = {t.id: t.energy_m for t in scenario.thermals}
    budget, travelled, ok = scenario.glider(route.id).energy_m, 0.0, True
    for leg in route.legs:
        travelled += leg.arc_length_m
        ok &= travelled <= budget
        budget += thermals.get(leg.end_id, 0.0)
    return ok, budget - travelled


def _leg_entry(leg: Leg) -> dict:
    return {
        "from": leg.start_id, "to": leg.end_id,
        "control_points": [[p.real, p.imag] for p in leg.curve.control_points()],
        "arc_length_m": leg.arc_length_m,
        "max_curvature": leg.max_curvature,
        "straight_line_m": leg.straight_line_m,
        "feasible": leg.feasible,
        "violations": [{"constraint": v.constraint, "value": v.value, "limit": v.limit} for v in leg.violations],
    }


def epp_section(scenario: Scenario, routes: RoutePlan) -> dict:
    """The ``epp`` section of plan.json: one leg per entry of each glider's VSP sequence."""
    gliders = []
    for route in routes.gliders:
        energy_ok, margin = _energy_check(scenario, route)
        gliders.append({"id": route.id, "arc_length_m": route.arc_length_m, "straight_line_m": route.straight_line_m,
                        "feasible": route.feasible, "energy_feasible": energy_ok, "margin_m": margin,
                        "legs": [_leg_entry(leg) for leg in route.legs]})
    return {"gliders": gliders, "kappa_max": routes.kappa_max, "feasible": routes.feasible,
            "energy_model": scenario.planner.energy_model,
            "stats": {"time_s": routes.time_s, "iterations": routes.iterations}}


def plan_scenario(scenario: Scenario, solver: str = "auto", vsp_only: bool = False) -> dict:
    """Plan a scenario (VSP, then EPP unless ``vsp_only``) into its plan document; raises InfeasibleScenario
    when no joint visitation plan exists. Routes that break a constraint are left in the document, flagged."""
    from planner.epp import plan_routes
    from planner.vsp import plan_visits

    visit_plan = plan_visits(scenario, solver)
    if not visit_plan.feasible:
        raise InfeasibleScenario(explain_infeasible(scenario))
    routes = None if vsp_only else plan_routes(scenario, visit_plan)
    return plan_document(scenario, visit_plan, solver, routes)


def require_flyable(document: dict) -> None:
    """Raise InfeasibleScenario unless every route of the document meets its constraints."""
    problems = route_problems_in(document)
    if problems:
        raise InfeasibleScenario("the plan's routes break constraints: " + "; ".join(problems))


def plan_document(scenario: Scenario, plan: VisitPlan, solver: str, routes: RoutePlan | None = None) -> dict:
    document = {"scenario": scenario.name, "solver": solver, "vsp": vsp_section(scenario, plan)}
    if routes is not None:
        document["epp"] = epp_section(scenario, routes)
    return document


def route_problems_in(document: dict) -> list[str]:
    """One line per leg of the EPP section that violates a constraint (empty when every route is good)."""
    lines = []
    for glider in document.get("epp", {}).get("gliders", []):
        for leg in glider["legs"]:
            for v in leg["violations"]:
                lines.append(f"glider {glider['id']} leg {leg['from']} -> {leg['to']}: {v['constraint']} "
                             f"{float(v['value']):.6g} exceeds {v['limit']:.6g}")
        if not glider["energy_feasible"]:
            lines.append(f"glider {glider['id']}: PH route of {glider['arc_length_m']:.1f} m is beyond its energy "
                         f"(short by {-glider['margin_m']:.1f} m of range)")
    return lines


def finite_or_null(value):
    """Strict JSON has no infinity: an unbounded value (a cusp's curvature, say) is written as null."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_null(v) for k, v in value.items()}
    if isinstance(value, list):
        return [finite_or_null(v) for v in value]
    return value


def write_plan(document: dict, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(finite_or_null(document), indent=2, allow_nan=False) + "\n", encoding="utf-8")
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
    if "epp" in document:
        epp = document["epp"]
        lines.append(f"paths (PH quintics, kappa_max {epp['kappa_max']:.4f} 1/m)  time {epp['stats']['time_s']:.3f} s"
                     f"  iterations {epp['stats']['iterations']}")
        for g in epp["gliders"]:
            extra = 100.0 * (g["arc_length_m"] / g["straight_line_m"] - 1.0) if g["straight_line_m"] else 0.0
            state = "ok" if g["feasible"] and g["energy_feasible"] else "INFEASIBLE"
            lines.append(f"  {g['id']:>8}: planned {g['arc_length_m']:9.1f} m  straight-line {g['straight_line_m']:9.1f} m"
                         f"  (+{extra:.2f} %)  margin {g['margin_m']:.1f} m  {state}")
    return lines


def load_plan(path: str | Path, scenario: Scenario) -> dict:
    """Read a plan.json for a scenario, checking that it names only the scenario's gliders and waypoints."""
    from planner.scenario import ScenarioError

    path = Path(path)
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise ScenarioError(path, "file", str(path), f"not a readable plan ({exc})") from None
    if "epp" not in document:
        raise ScenarioError(path, "epp", None, "the plan has no paths (planned with --vsp-only?)")
    known = {w.id for w in scenario.waypoints} | {"goal"}
    gliders = {g.id for g in scenario.gliders}
    for k, glider in enumerate(document["vsp"]["gliders"]):
        if glider["id"] not in gliders:
            raise ScenarioError(path, f"vsp.gliders[{k}].id", glider["id"], "unknown glider id")
        for step in glider["sequence"]:
            if step not in known:
                raise ScenarioError(path, f"vsp.gliders[{k}].sequence", step, "unknown waypoint id")
    return document
