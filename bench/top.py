"""The Team Orienteering Problem benchmark (Chao, Golden and Wasil 1996): our anytime solver against the published
best-known scores, and on a sample against OR-Tools routing and PyVRP with the same time limit.

    python bench/top.py [--time-limit 10] [--every 1] [--compare 12] [--out results.json]

Each instance becomes a VspProblem in TOP units (no thermals; the points ``soar import-top`` keeps) and is solved
by ``lns`` for ``--time-limit`` seconds of search (no patience stop, so the whole limit is used; numba's start-up
is not counted); one process, one core. ``--every K`` takes every K-th instance of each set (a stratified sample; 1
= all 387). Per set: the instances at the best-known score, the mean ratio to it (an instance whose best-known
score is 0 counts 1) and the mean time to our best; an instance below its best-known score with at most DP_POINTS
points within reach is solved exactly by ``dp``, to tell a score the file cannot reach from a miss of the search.
``--compare N`` also runs, on N instances spread over the sets, OR-Tools (optional points as disjunctions with the
score as penalty, a distance dimension with per-vehicle capacity = tmax, guided local search) and PyVRP
(prize-collecting: optional clients with prizes, per-vehicle max_distance), each with the same limit; both need
integer distances, so legs are rounded to 10^-3 TOP units and every route they return is re-checked with exact
distances (a route over tmax scores 0). Needs ``pip install -e '.[bench]'``.
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from planner import TopInstance, read_best_known, read_top  # noqa: E402
from planner.vsp import VspProblem, dp, lns  # noqa: E402

DATA = ROOT.parent / "shared" / "data" / "top"
UNIT = 1000          # integer distance units per TOP unit, for OR-Tools and PyVRP
DP_POINTS = 18       # dp proves the optimum of instances with at most this many points within reach (2 s at most)


def instances(every: int) -> list[Path]:
    chosen = []
    for folder in sorted(DATA.glob("Set_*")):
        files = sorted(folder.glob("p*.txt"), key=lambda f: [int(p) if p.isdigit() else p for p in f.stem.split(".")])
        chosen += files[::every]
    return chosen


def top_problem(instance: TopInstance, within_reach: bool = False) -> VspProblem:
    """The instance as a VspProblem in TOP units, exactly (no scenario in between: set 7 starts and ends every
    route at one depot, which a scenario refuses as a leg shorter than 1 m); ``within_reach``: only the points
    that some route start -> point -> end within tmax can visit."""
    dist, scores, clients = geometry(instance)
    goal = len(dist) - 1
    if within_reach:
        clients = [i for i in clients if dist[0, i] + dist[i, goal] <= instance.tmax]
    m = instance.n_vehicles
    return VspProblem(n_ip=len(clients), delta=np.zeros(len(clients)), dist=dist[np.ix_(clients, clients)],
                      from_start=np.tile(dist[0, clients], (m, 1)), to_goal=np.tile(dist[clients, goal], (m, 1)),
                      start_goal=np.full(m, dist[0, goal]), energy=np.full(m, instance.tmax), score=scores[clients])


def ours(instance: TopInstance, time_limit: float, seed: int) -> dict:
    problem = top_problem(instance)
    plan = lns.solve(problem, time_limit=time_limit, seed=seed, patience=10**12)
    stats = plan.stats         # a plan without search (no point, or no feasible route at all) has no search stats
    return {"score": plan.total_score, "time_to_best_s": stats.get("time_to_best_s", 0.0),
            "iterations": stats.get("iterations", 0), "bound": stats.get("score_bound", 0.0)}


def file_optimum(instance: TopInstance) -> float | None:
    """The optimal score of the instance as distributed, by ``dp`` over the points within reach, when they are
    at most DP_POINTS; None otherwise. It tells a best-known score that the file cannot reach (the m = 3 and 4
    files round tmax to one decimal, e.g. p1.3.h's 40/3 to 13.3) from a miss of the search."""
    problem = top_problem(instance, within_reach=True)
    return dp.solve(problem).total_score if problem.n_ip <= DP_POINTS else None


def geometry(instance: TopInstance) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Exact distances, scores, and the client points (interior, score > 0) of an instance."""
    xy = np.array([(x, y) for x, y, _ in instance.points])
    scores = np.array([s for _, _, s in instance.points])
    clients = [i for i in range(1, len(xy) - 1) if scores[i] > 0]
    return np.linalg.norm(xy[:, None] - xy[None, :], axis=-1), scores, clients


def exact_score(instance: TopInstance, routes: list[list[int]]) -> float:
    """Score of routes (point indices between start and end) that keep to tmax with exact distances."""
    dist, scores, _ = geometry(instance)
    total = 0.0
    for route in routes:
        path = [0, *route, len(dist) - 1]
        if sum(dist[a, b] for a, b in itertools.pairwise(path)) <= instance.tmax + 1e-9:
            total += float(scores[route].sum())
    return total


def score_weight(instance: TopInstance) -> int:
    """Integer weight of one score point: more than all the distance the vehicles may fly, so the score decides
    (TOP scores are integers)."""
    return instance.n_vehicles * math.ceil(instance.tmax * UNIT) + 1


def pyvrp_score(instance: TopInstance, time_limit: float, seed: int) -> float:
    from pyvrp import Model
    from pyvrp.stop import MaxRuntime

    dist, scores, clients = geometry(instance)
    model = Model()
    locations = [model.add_location(x, y) for x, y, _ in instance.points]
    start, end = model.add_depot(locations[0]), model.add_depot(locations[-1])
    model.add_vehicle_type(num_available=instance.n_vehicles, start_depot=start, end_depot=end,
                           max_distance=math.floor(instance.tmax * UNIT))
    for i in clients:
        model.add_client(locations[i], prize=int(scores[i]) * score_weight(instance), required=False)
    for a in range(len(locations)):
        for b in range(len(locations)):
            model.add_edge(locations[a], locations[b], distance=int(np.rint(dist[a, b] * UNIT)))
    result = model.solve(stop=MaxRuntime(time_limit), seed=seed, display=False)
    # a client activity's idx is the client's number, in the order added
    routes = [[clients[a.idx] for a in route if a.is_client()] for route in result.best.routes()]
    return exact_score(instance, routes)


def ortools_score(instance: TopInstance, time_limit: float) -> float:
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    dist, scores, clients = geometry(instance)
    nodes = [0, *clients, len(dist) - 1]
    legs = np.rint(dist[np.ix_(nodes, nodes)] * UNIT).astype(int).tolist()
    m = instance.n_vehicles
    manager = pywrapcp.RoutingIndexManager(len(nodes), m, [0] * m, [len(nodes) - 1] * m)
    routing = pywrapcp.RoutingModel(manager)
    transit = routing.RegisterTransitCallback(lambda i, j: legs[manager.IndexToNode(i)][manager.IndexToNode(j)])
    routing.SetArcCostEvaluatorOfAllVehicles(transit)
    routing.AddDimension(transit, 0, math.floor(instance.tmax * UNIT), True, "distance")
    for k in range(1, len(nodes) - 1):
        routing.AddDisjunction([manager.NodeToIndex(k)], int(scores[nodes[k]]) * score_weight(instance))
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    params.time_limit.FromMilliseconds(int(time_limit * 1000))
    solution = routing.SolveWithParameters(params)
    if solution is None:
        return 0.0
    routes = []
    for v in range(m):
        index, route = solution.Value(routing.NextVar(routing.Start(v))), []
        while not routing.IsEnd(index):
            route.append(nodes[manager.IndexToNode(index)])
            index = solution.Value(routing.NextVar(index))
        routes.append(route)
    return exact_score(instance, routes)


def ratio(score: float, best: float) -> float:
    return 1.0 if best == 0 else score / best


def set_table(rows: list[dict]) -> list[str]:
    lines = ["| set | instances | at best-known | below it, optimal for the file (dp) | mean ratio | min ratio "
             "| mean time to best (s) |", "|---|---|---|---|---|---|---|"]
    groups: dict[str, list[dict]] = {}
    for row in rows:
        groups.setdefault(row["name"].split(".")[0], []).append(row)
    for name in [*sorted(groups), "all"]:
        group = rows if name == "all" else groups[name]
        at = sum(r["score"] >= r["best_known"] - 1e-9 for r in group)
        optimal = sum(r.get("optimum") is not None and r["score"] >= r["optimum"] - 1e-9 for r in group)
        ratios = [ratio(r["score"], r["best_known"]) for r in group]
        lines.append(f"| {name} | {len(group)} | {at} ({100 * at / len(group):.1f} %) | {optimal} "
                     f"| {statistics.mean(ratios):.4f} | {min(ratios):.4f} "
                     f"| {statistics.mean(r['time_to_best_s'] for r in group):.2f} |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time-limit", type=float, default=10.0)
    parser.add_argument("--every", type=int, default=1, help="every K-th instance of each set (1 = all)")
    parser.add_argument("--compare", type=int, default=12, help="instances also run with OR-Tools and PyVRP")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", help="write every row as JSON here")
    parser.add_argument("--resume", action="store_true", help="keep the rows already in --out, run the rest")
    args = parser.parse_args()
    best_known = read_best_known(DATA / "chao-best-known.txt")
    files = instances(args.every)
    compare = set(files[:: max(1, len(files) // args.compare)][: args.compare]) if args.compare else set()
    rows = json.loads(Path(args.out).read_text()) if args.resume and Path(args.out).exists() else []
    done = {r["name"] for r in rows}
    for k, path in enumerate(files):
        if path.stem in done:
            continue
        instance = read_top(path)
        row = {"name": path.stem, "best_known": best_known[path.stem], **ours(instance, args.time_limit, args.seed)}
        if row["score"] < row["best_known"]:
            row["optimum"] = file_optimum(instance)
        if path in compare:
            row["pyvrp"] = pyvrp_score(instance, args.time_limit, args.seed)
            row["ortools"] = ortools_score(instance, args.time_limit)
        rows.append(row)
        print(f"[{k + 1}/{len(files)}] {row}", flush=True)
        if args.out:
            Path(args.out).write_text(json.dumps(rows, indent=1))
    print(f"\nTOP, lns with {args.time_limit:g} s per instance, seed {args.seed}, {len(files)} instances\n")
    print("\n".join(set_table(rows)))
    sample = [r for r in rows if "pyvrp" in r]
    if sample:
        print(f"\nSample, {args.time_limit:g} s each\n")
        print("| instance | best-known | lns | PyVRP | OR-Tools |\n|---|---|---|---|---|")
        for r in sample:
            print(f"| {r['name']} | {r['best_known']:g} | {r['score']:g} | {r['pyvrp']:g} | {r['ortools']:g} |")
        print(f"\nlns >= PyVRP on {sum(r['score'] >= r['pyvrp'] for r in sample)}/{len(sample)}, "
              f">= OR-Tools on {sum(r['score'] >= r['ortools'] for r in sample)}/{len(sample)}")


if __name__ == "__main__":
    main()
