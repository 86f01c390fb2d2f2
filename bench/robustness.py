"""Robustness benchmark: a forecast-error sweep (default ``runs/sweeps/forecast-errors.toml``) flown four ways —
replanning off, replanning alone (no shared thermal map), replanning with the shared map, and the hindsight plan:
the same derived scenario with its forecast replaced by the air the flight actually meets (planned on the truth,
flown with replanning off). Every run goes through the mission pipeline (``soar.batch.run_task``: plan, JSBSim
flight, summary) on a process pool. Prints per way of flying the gliders at goal, at a field, lost and otherwise,
the interest points passed and the replan latency; the same for the runs whose hindsight plan is feasible; and
the risk picture (goal rate against interest points passed). The sweep's own ``replan`` and ``share_thermals``
lists are ignored: this bench chooses the ways of flying.

    python bench/robustness.py [--sweep PATH] [--samples N] [--workers N] [-o DIR]
"""
from __future__ import annotations

import argparse
import copy
import json
import statistics
import sys
import tempfile
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import tomli_w  # noqa: E402

from planner import ScenarioError  # noqa: E402
from soar.batch import Task, load_sweep, run_task, scenario_name, tasks  # noqa: E402

SWEEP = ROOT / "runs" / "sweeps" / "forecast-errors.toml"
#: (name, run-id label, replan, share_thermals) of the ways flown on the forecast; the hindsight way is derived
#: from the replanning-off runs.
FORECAST_WAYS = (("replanning off", "-noreplan", False, False), ("replanning alone", "-alone", True, False),
                 ("replanning, shared map", "-shared", True, True))
HINDSIGHT = ("hindsight plan (actual air, replanning off)", "-hindsight")
WAYS = [(name, label) for name, label, _, _ in FORECAST_WAYS] + [HINDSIGHT]
THERMAL_PHYSICS = ("w_star_mps", "peak_mps", "zi_m", "radius_m")


# --- the runs ------------------------------------------------------------------------------------------------
def forecast_tasks(sweep_path: Path, samples: int | None, out: Path) -> tuple[dict, list[Task]]:
    """The sweep and every run of it flown each of the forecast ways (their derived scenarios written under
    ``out``)."""
    sweep = load_sweep(sweep_path)
    sweep["modes"] = [(replan, share) for _, _, replan, share in FORECAST_WAYS]
    if samples is not None:
        sweep["samples"] = samples
    return sweep, tasks(sweep, out, "none")


def hindsight_document(doc: dict, path: Path) -> dict:
    """The derived scenario with its forecast replaced by its actual air: each thermal where it was actually met
    and as strong, the missing ones gone, the actual-only ones (``[[actual_thermal]]``) added with the median
    planned gain of the forecast's thermals, and the actual wind and sink; no actual tables left."""
    doc = copy.deepcopy(doc)
    thermals = []
    for thermal in doc.get("thermal", []):
        actual = thermal.pop("actual", {})
        if actual.get("exists", True) is False:
            continue
        if "at" in actual:
            thermal["at"] = actual["at"]
        elif "offset_m" in actual:
            thermal["at"] = [thermal["at"][0] + actual["offset_m"][0], thermal["at"][1] + actual["offset_m"][1]]
        thermal |= {k: actual[k] for k in THERMAL_PHYSICS if k in actual}
        thermals.append(thermal)
    extra = doc.pop("actual_thermal", [])
    if extra:
        gains = [t["gain_m"] for t in doc.get("thermal", []) if "gain_m" in t]
        if not gains:
            raise ScenarioError(path, "actual_thermal", len(extra),
                                "needs forecast thermals with gain_m to plan the actual-only thermals in hindsight")
        thermals += [dict(t, gain_m=statistics.median(gains)) for t in extra]
    doc["thermal"] = thermals
    environment = doc.get("environment", {})
    environment |= environment.pop("actual", {})
    return doc


def hindsight_task(task: Task, out: Path) -> Task:
    """The replanning-off run ``task`` planned on its actual air instead, with the same sensors' seed."""
    run_id = task.run_id.replace("-noreplan", HINDSIGHT[1])
    folder = out / run_id
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "scenario.toml"
    derived = Path(task.scenario_path)
    doc = hindsight_document(tomllib.loads(derived.read_text(encoding="utf-8")), derived)
    doc["scenario"]["name"] = scenario_name(run_id)
    path.write_text(tomli_w.dumps(doc), encoding="utf-8")
    return replace(task, run_id=run_id, scenario_path=str(path), folder=str(folder), key="")


def fly(task: Task) -> tuple[list[dict], list[float]]:
    """One run through the mission pipeline: its rows (one per glider, or one saying infeasible or error) and
    the latency of each of its replans."""
    rows = run_task(task)
    summary = Path(task.folder) / "summary.json"
    latencies = ([r["latency_s"] for r in json.loads(summary.read_text())["replans"]]
                 if rows[0]["outcome"] not in ("infeasible", "error") and summary.exists() else [])
    return rows, latencies


def fly_all(all_tasks: list[Task], workers: int, progress: bool) -> tuple[list[dict], list[tuple[str, str, float]]]:
    """Every task on a pool of ``workers`` processes: the rows, each with its way of flying, and every replan's
    (way, sample, latency); a line per finished run when ``progress``."""
    rows, latencies, started = [], [], time.monotonic()
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(fly, t): t for t in all_tasks}
        try:
            for k, future in enumerate(as_completed(futures), 1):
                run_rows, run_latencies = future.result()
                for row in run_rows:
                    row["way"] = way_of(row["run_id"])
                rows += run_rows
                latencies += [(run_rows[0]["way"], sample_of(run_rows[0]["run_id"]), s) for s in run_latencies]
                if progress:
                    outcomes = ", ".join(f"{r['glider'] or 'run'} {r['outcome']}" for r in run_rows)
                    print(f"[{k}/{len(all_tasks)} {time.monotonic() - started:5.0f} s] {futures[future].run_id}: "
                          f"{outcomes}", file=sys.stderr, flush=True)
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
    return rows, latencies


def way_of(run_id: str) -> str:
    return next(label for _, label in WAYS if label in run_id)


def sample_of(run_id: str) -> str:
    """The run's sample (layout, aircraft, model, sample, seed): its id without the way of flying."""
    return run_id.replace(way_of(run_id), "")


# --- the tables ----------------------------------------------------------------------------------------------
COLUMNS = ("way", "runs", "runs infeasible", "runs failed", "gliders", "at goal", "at a field", "lost", "other",
           "interest points passed (mean)", "replans", "replan latency s (median, max)")


def way_row(name: str, rows: list[dict], latencies: list[float]) -> list[str]:
    gliders = [r for r in rows if r["glider"]]
    count = {outcome: sum(r["outcome"] == outcome for r in gliders) for outcome in ("goal", "landed_at_field",
                                                                                 "landed_out")}
    other = len(gliders) - sum(count.values())
    share = (lambda n: f"{n} ({n / len(gliders):.0%})") if gliders else str
    passed = statistics.mean(float(r["interest_points_passed"]) for r in gliders) if gliders else float("nan")
    waits = f"{statistics.median(latencies):.3f}, {max(latencies):.3f}" if latencies else "-"
    return [name, str(len({r["run_id"] for r in rows})), str(sum(r["outcome"] == "infeasible" for r in rows)),
            str(sum(r["outcome"] == "error" for r in rows)), str(len(gliders)), share(count["goal"]),
            share(count["landed_at_field"]), share(count["landed_out"]), str(other), f"{passed:.2f}",
            str(len(latencies)), waits]


def print_table(header: tuple[str, ...], lines: list[list[str]]) -> None:
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for line in lines:
        print("| " + " | ".join(line) + " |")


def outcome_table(rows: list[dict], latencies: list[tuple[str, str, float]], samples: set[str]) -> None:
    print_table(COLUMNS, [way_row(name, [r for r in rows if r["way"] == label and sample_of(r["run_id"]) in samples],
                                  [s for way, sample, s in latencies if way == label and sample in samples])
                          for name, label in WAYS])


def risk_picture(rows: list[dict], samples: set[str]) -> None:
    """Goal rate against interest points passed per way, over all runs and over those feasible in hindsight."""
    lines = []
    for name, label in WAYS:
        line = [name]
        for chosen in (None, samples):
            gliders = [r for r in rows if r["way"] == label and r["glider"]
                       and (chosen is None or sample_of(r["run_id"]) in chosen)]
            rate = sum(r["outcome"] == "goal" for r in gliders) / len(gliders) if gliders else float("nan")
            passed = sum(int(r["interest_points_passed"]) for r in gliders)
            line += [f"{rate:.0%}", f"{passed / len(gliders) if gliders else float('nan'):.2f} ({passed})"]
        lines.append(line)
    print_table(("way", "goal rate", "interest points passed per glider (total)", "goal rate, feasible in hindsight",
                 "interest points passed, feasible in hindsight"), lines)


def report(rows: list[dict], latencies: list[tuple[str, str, float]], sweep: Path, samples: int) -> None:
    everything = {sample_of(r["run_id"]) for r in rows}
    infeasible = {sample_of(r["run_id"]) for r in rows if r["way"] == HINDSIGHT[1] and r["outcome"] == "infeasible"}
    feasible = everything - infeasible
    print(f"{sweep.name}: {len(everything)} runs ({samples} samples per layout), each flown 4 ways, JSBSim\n")
    print("All runs:\n")
    outcome_table(rows, latencies, everything)
    print(f"\nRuns with a feasible plan in hindsight ({len(feasible)}; excluded: {len(infeasible)} runs whose "
          "hindsight plan is infeasible):\n")
    outcome_table(rows, latencies, feasible)
    print("\nRisk picture:\n")
    risk_picture(rows, feasible)
    errors = [r for r in rows if r["outcome"] == "error"]
    if errors:
        print(f"\n{len(errors)} runs failed, the first: {errors[0]['run_id']}: {errors[0]['error']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sweep", type=Path, default=SWEEP, help="the forecast-error sweep file")
    parser.add_argument("--samples", type=int, help="samples per layout (default: the sweep's)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("-o", "--output", type=Path, help="folder of the runs (default: a temporary one)")
    args = parser.parse_args()
    out = args.output or Path(tempfile.mkdtemp(prefix="robustness-"))
    try:
        sweep, forecast = forecast_tasks(args.sweep, args.samples, out)
        hindsight = [hindsight_task(t, out) for t in forecast if not t.replan]
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        sys.exit(2)
    started = time.monotonic()
    rows, latencies = fly_all(forecast + hindsight, args.workers, sys.stderr.isatty())
    report(rows, latencies, args.sweep, sweep["samples"])
    print(f"\n{len(forecast) + len(hindsight)} runs in {time.monotonic() - started:.0f} s on {args.workers} workers")


if __name__ == "__main__":
    main()
