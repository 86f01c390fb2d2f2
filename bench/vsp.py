"""VSP solver comparison (thesis sections 2.5.2 and 2.6.2), measured side by side in one run.

    python bench/vsp.py [--instances N] [--skip-largest]

For each size (interest points, thermals, gliders): the median wall time and expansions of every solver over the
same seeded instances, the ratios between them, and a check that all objectives agree. Then the largest number
of waypoints ``dp`` solves exactly within 10 s for 2 and for 3 gliders.
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from instances import random_mission  # noqa: E402

from planner.vsp import SOLVERS, VspProblem  # noqa: E402

SIZES = [(3, 3, 2), (4, 3, 2), (4, 4, 2), (5, 4, 2), (6, 4, 2), (4, 3, 3)]
ORDER = ["exhaustive", "blgs", "blgs-lpa", "dp"]
#: solvers too slow to run beyond this many waypoints in a benchmark run
LIMIT = {"exhaustive": 10, "blgs": 10, "blgs-lpa": 9, "dp": 99}


def expansions(stats: dict) -> int | None:
    if "lower_expanded" in stats:
        return stats["upper_expanded"] + stats["lower_expanded"]
    return None


def measure(size: tuple[int, int, int], n_instances: int) -> dict:
    n_ip, n_t, n_v = size
    times = {s: [] for s in ORDER}
    work = {s: [] for s in ORDER}
    agree = True
    for seed in range(n_instances):
        problem = VspProblem.from_scenario(random_mission(seed, n_v, n_ip, n_t))
        objectives = []
        for solver in ORDER:
            if n_ip + n_t > LIMIT[solver]:
                continue
            started = time.perf_counter()
            plan = SOLVERS[solver](problem)
            times[solver].append(time.perf_counter() - started)
            work[solver].append(expansions(plan.stats))
            objectives.append(plan.objective())
        agree &= all(o[0] == objectives[0][0] and math.isclose(o[1], objectives[0][1], rel_tol=1e-6)
                     for o in objectives)
    return {"times": times, "work": work, "agree": agree}


def fmt_time(values: list[float]) -> str:
    return f"{statistics.median(values):9.4f}" if values else "        -"


def comparison_table(n_instances: int) -> None:
    print(f"median over {n_instances} seeded instances; time in s; expansions = upper + lower vertices\n")
    head = "| IP, T, gliders | " + " | ".join(f"{s} s" for s in ORDER)
    head += " | blgs exp | lpa exp | exh/blgs | lpa/blgs | blgs/dp | agree |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for size in SIZES:
        r = measure(size, n_instances)
        med = {s: statistics.median(v) if v else math.nan for s, v in r["times"].items()}
        exp = {s: statistics.median([w for w in v if w is not None]) if any(v) else math.nan
               for s, v in r["work"].items()}
        print(f"| {size[0]}, {size[1]}, {size[2]} | " + " | ".join(fmt_time(r["times"][s]) for s in ORDER)
              + f" | {exp['blgs']:.0f} | {exp['blgs-lpa']:.0f} | {med['exhaustive'] / med['blgs']:.2f}"
              + f" | {med['blgs-lpa'] / med['blgs']:.2f} | {med['blgs'] / med['dp']:.0f} | {r['agree']} |")


def largest_dp(n_gliders: int, budget_s: float = 10.0) -> None:
    n_wp, last_ok = 10, None
    while True:
        n_ip = n_wp * 2 // 3
        problem = VspProblem.from_scenario(random_mission(0, n_gliders, n_ip, n_wp - n_ip))
        started = time.perf_counter()
        plan = SOLVERS["dp"](problem)
        elapsed = time.perf_counter() - started
        print(f"  dp, {n_gliders} gliders, {n_wp} waypoints ({n_ip} IP + {n_wp - n_ip} T): {elapsed:7.2f} s, "
              f"unvisited {plan.objective()[0]}")
        if elapsed > budget_s:
            break
        last_ok, n_wp = n_wp, n_wp + 1
    print(f"largest exact dp within {budget_s:.0f} s for {n_gliders} gliders: {last_ok} waypoints")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--instances", type=int, default=7)
    parser.add_argument("--skip-largest", action="store_true")
    args = parser.parse_args()
    comparison_table(args.instances)
    if not args.skip_largest:
        print()
        for n_gliders in (2, 3):
            largest_dp(n_gliders)


if __name__ == "__main__":
    main()
