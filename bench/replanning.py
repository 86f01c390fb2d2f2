"""Replanning benchmark: the section 3.5 layouts with forecast errors (``runs/sweeps/forecast-errors.toml``: thermals
0-100 m off, x0.5-1.2 as strong, 15 % missing, wind 0-3 m/s and up to 30 deg off), every sample flown with
replanning off, on, and on with a shared thermal map. Prints goal rate, interest points passed, arrival margin
above the reserve and replan latency per way of flying.

    python bench/replanning.py [--samples N] [--workers N] [-o DIR]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import tomli_w  # noqa: E402

from soar.batch import read_results, run_batch  # noqa: E402

SWEEP = ROOT / "runs" / "sweeps" / "forecast-errors.toml"
WAYS = (("off", False, False), ("on, alone", True, False), ("on, shared", True, True))


def sweep_file(folder: Path, samples: int) -> Path:
    doc = tomllib.loads(SWEEP.read_text())
    doc["sweep"] |= {"samples": samples, "replan": [True, False], "share_thermals": [True, False],
                     "scenarios": [str((SWEEP.parent / s).resolve()) for s in doc["sweep"]["scenarios"]]}
    path = folder / "forecast-errors.toml"
    path.write_text(tomli_w.dumps(doc))
    return path


def latencies(folder: Path) -> list[float]:
    import json

    return [r["latency_s"] for summary in folder.glob("*/summary.json")
            for r in json.loads(summary.read_text())["replans"]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("-o", "--output", help="batch folder (default: a temporary one)")
    args = parser.parse_args()
    folder = Path(args.output or tempfile.mkdtemp(prefix="replanning-"))
    folder.mkdir(parents=True, exist_ok=True)
    rows = read_results(run_batch(sweep_file(folder, args.samples), folder / "runs", workers=args.workers,
                                  record="none"))
    print(f"{SWEEP.name}: {args.samples} samples x 3 layouts, each flown 3 ways ({len(rows)} glider rows)\n")
    print("| replanning | gliders | at goal | goal rate | goal rate where the first replan was feasible | "
          "interest points passed (mean) | arrival margin m (mean, min at goal) | replans per glider |")
    print("|---|---|---|---|---|---|---|---|")
    for name, replan, share in WAYS:
        mine = [r for r in rows if bool(r["replan"]) == replan and bool(r["share_thermals"]) == share
                and r["outcome"] != "error"]
        if not mine:
            continue
        goal = [r for r in mine if r["outcome"] == "goal"]
        feasible = [r for r in mine if r.get("first_replan_feasible") is True]
        at_goal_feasible = sum(r["outcome"] == "goal" for r in feasible)
        margins = [float(r["arrival_margin_m"]) for r in goal]
        print(f"| {name} | {len(mine)} | {len(goal)} | {len(goal) / len(mine):.0%} | "
              f"{f'{at_goal_feasible}/{len(feasible)}' if feasible else '-'} | "
              f"{statistics.mean(float(r['interest_points_passed']) for r in mine):.2f} | "
              f"{statistics.mean(margins) if margins else float('nan'):.1f}, {min(margins, default=float('nan')):.1f} | "
              f"{statistics.mean(float(r['replans']) for r in mine):.2f} |")
    waits = sorted(latencies(folder / "runs"))
    if waits:
        print(f"\nreplan latency (VSP + EPP, wall s) over {len(waits)} replans: median {statistics.median(waits):.3f}, "
              f"max {waits[-1]:.3f}")
    errors = [r for r in rows if r["outcome"] == "error"]
    if errors:
        print(f"\n{len(errors)} runs failed: {errors[0]['error']}")


if __name__ == "__main__":
    main()
