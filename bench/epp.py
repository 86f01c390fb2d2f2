"""EPP benchmark: time and optimiser iterations to plan the PH routes, and planned arc length against the
straight-line VSP estimate.

    python bench/epp.py

Rows: the section 3.5 scenarios (2 gliders, 4 interest points, 3 thermals, routes from the dp VSP plan), the
demo, and larger synthetic teams of 3 gliders with 6 legs each (4 interest points and 1 thermal per glider).
Then the large survey ``runs/checks/survey-100.toml`` (4 gliders, 100 waypoints) planned as ``soar plan`` does
(``planner.plan``, solver lns with its defaults, the physical model): the time of VSP and of EPP, separately.
"""
from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from planner import load_scenario  # noqa: E402
from planner.epp import RouteProblem, compass_to_complex, kappa_max, optimise_route, plan_routes  # noqa: E402
from planner.vsp import plan_visits  # noqa: E402

REPEATS = 3


def scenario_row(path: Path) -> tuple:
    scenario = load_scenario(path)
    visits = plan_visits(scenario)
    times, plan = [], None
    for _ in range(REPEATS):
        started = time.perf_counter()
        plan = plan_routes(scenario, visits)
        times.append(time.perf_counter() - started)
    legs = sum(len(g.legs) for g in plan.gliders)
    return (scenario.name, len(plan.gliders), legs, statistics.median(times), plan.iterations,
            sum(g.arc_length_m for g in plan.gliders), sum(g.straight_line_m for g in plan.gliders), plan.feasible)


def synthetic_team(seed: int) -> list[RouteProblem]:
    """3 gliders crossing 6 km west to east through 5 points each (the third one a thermal)."""
    rng = np.random.default_rng(seed)
    problems = []
    for g in range(3):
        y0 = 2000.0 * g
        xs = np.linspace(0.0, 6000.0, 7)
        ys = y0 + np.concatenate([[0.0], rng.uniform(-600.0, 600.0, 5), [0.0]])
        points = tuple(complex(x, y) for x, y in zip(xs, ys))
        ids = (f"g{g}",) + tuple(f"w{g}{k}" for k in range(5)) + ("goal",)
        problems.append(RouteProblem(ids, points, (True, True, False, True, True), compass_to_complex(90.0), None,
                                     kappa_max(30.0, 12.0)))
    return problems


def synthetic_row(seed: int) -> tuple:
    problems = synthetic_team(seed)
    started = time.perf_counter()
    routes = [optimise_route(p) for p in problems]
    elapsed = time.perf_counter() - started
    return (f"synthetic-{seed}", 3, sum(p.n_legs for p in problems), elapsed, sum(r.iterations for r in routes),
            sum(r.arc_length_m for r in routes), sum(r.straight_line_m for r in routes), all(r.feasible for r in routes))


def survey_row() -> None:
    """Time ``planner.plan`` on the 100-waypoint survey, EPP (every call of ``plan_routes``) apart from the rest."""
    import planner
    import planner.planning as planning

    scenario = load_scenario(ROOT / "runs" / "checks" / "survey-100.toml")
    epp_times, inner = [], planning.plan_routes

    def timed(*args, **kwargs):
        started = time.perf_counter()
        routes = inner(*args, **kwargs)
        epp_times.append(time.perf_counter() - started)
        return routes

    planning.plan_routes = timed
    try:
        started = time.perf_counter()
        plan = planner.plan(scenario, "lns")
        total = time.perf_counter() - started
    finally:
        planning.plan_routes = inner
    routes = plan.routes
    legs = [len(g.legs) for g in routes.gliders]
    thermals = {t.id for t in scenario.thermals}
    at_thermals = [sum(leg.end_id in thermals for leg in g.legs) for g in routes.gliders]
    print(f"\n{scenario.name}: {len(scenario.gliders)} gliders, {len(scenario.waypoints)} waypoints; "
          f"visited {len(scenario.interest_points) - len(plan.visits.unvisited)} of {len(scenario.interest_points)} "
          f"interest points; legs per glider {legs}, thermals per glider {at_thermals}")
    print(f"  total {total:.1f} s = VSP {total - sum(epp_times):.1f} s + EPP {sum(epp_times):.1f} s "
          f"({len(epp_times)} EPP round(s): {', '.join(f'{t:.1f}' for t in epp_times)} s; "
          f"{routes.iterations} SLSQP iterations); feasible {routes.feasible}, "
          f"energy-feasible {all(g.energy_feasible for g in routes.gliders)}")


def main() -> None:
    rows = [scenario_row(ROOT / "runs" / "thesis" / f"s{k}.toml") for k in (1, 2, 3)]
    rows.append(scenario_row(ROOT / "runs" / "demo.toml"))
    rows += [synthetic_row(seed) for seed in range(3)]
    print(f"EPP (SLSQP, analytic gradients); time = median of {REPEATS} for scenarios, one run for synthetic\n")
    print("| scenario | gliders | legs | time s | iterations | planned m | straight-line m | planned / straight | feasible |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, gliders, legs, elapsed, iterations, planned, straight, feasible in rows:
        print(f"| {name} | {gliders} | {legs} | {elapsed:.3f} | {iterations} | {planned:.1f} | {straight:.1f} | "
              f"{planned / straight:.4f} | {feasible} |")
    survey_row()


if __name__ == "__main__":
    main()
