"""Energy-model fidelity: predicted against flown arrival height on the section 3.5 layouts (s1-s3) in winds of
0-6 m/s from the four quarters and thermals of w* 1.2-3 m/s, under the thesis's bookkeeping and the physical
model, flown in JSBSim; and the surprise landouts of ``runs/sweeps/thermal-strength.toml`` under each model.

    python bench/fidelity.py [--quick] [--workers N]

Every flight flies its first plan (no replanning: the bench measures whether the plan's promise holds).
A surprise landout is a glider that lands out although its plan was called feasible (a plan the model calls
infeasible is not flown: it counts as "infeasible", the scenario's answer, not as a landout).
"""
from __future__ import annotations

import argparse
import itertools
import sys
import tempfile
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from planner import InfeasibleScenario  # noqa: E402
from soar.mission import run_mission  # noqa: E402

LAYOUTS = ("s1", "s2", "s3")
WIND_SPEEDS = (0.0, 2.0, 4.0, 6.0)
WIND_FROM = (0.0, 90.0, 180.0, 270.0)
STRENGTHS = (1.2, 2.0, 3.0)
MODELS = ("thesis", "physical")


def cases(quick: bool) -> list[tuple]:
    winds = [(0.0, 0.0)] + [(v, d) for v in WIND_SPEEDS[1:] for d in WIND_FROM]
    grid = list(itertools.product(MODELS, LAYOUTS, winds, STRENGTHS))
    return grid[::9] if quick else grid


def scenario_text(layout: str, model: str, wind: tuple[float, float], w_star: float) -> str:
    import tomli_w

    doc = tomllib.loads((ROOT / "runs" / "thesis" / f"{layout}.toml").read_text())
    doc["planner"]["energy_model"] = model
    if model == "physical":                 # each leg at its speed to fly, not the thesis's fixed 12 m/s
        doc["planner"].pop("cruise_speed_mps")
    doc["environment"] = {"wind": {"from_deg": wind[1], "speed_mps": wind[0]}}
    for t in doc["thermal"]:
        t["w_star_mps"] = w_star
    return tomli_w.dumps(doc)


def fly_case(case: tuple) -> list[dict]:
    model, layout, wind, w_star = case
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"{layout}.toml"
        path.write_text(scenario_text(layout, model, wind, w_star))
        base = {"model": model, "layout": layout, "wind_mps": wind[0], "from_deg": wind[1], "w_star": w_star}
        try:
            result = run_mission(path, Path(folder) / "run", record="none", replan=False)    # the plan as made
        except InfeasibleScenario:
            return [{**base, "glider": "-", "outcome": "infeasible"}]
        return [{**base, "glider": g.id, "outcome": g.outcome, "flown": g.final_height_m,
                 "predicted": g.predicted_arrival_height_m, "ips": len(g.interest_points_reached),
                 "reserve": result.scenario.planner.reserve_m} for g in result.summary.gliders]


def error_table(rows: list[dict], model: str) -> list[str]:
    """Mean |predicted - flown| (max) of the gliders at their goal, by wind speed and direction."""
    lines = [f"\n{model}: |predicted - flown arrival height| in m, mean (max) over gliders at their goal\n",
             "| wind m/s | " + " | ".join(f"from {d:.0f}°" for d in WIND_FROM) + " |", "|---|" + "---|" * len(WIND_FROM)]
    for speed in WIND_SPEEDS:
        cells = []
        for d in WIND_FROM if speed else (0.0,):
            e = [abs(r["predicted"] - r["flown"]) for r in rows if r["model"] == model and r["wind_mps"] == speed
                 and r["from_deg"] == d and r["outcome"] == "goal"]
            cells.append(f"{np.mean(e):.1f} ({np.max(e):.1f})" if e else "-")
        lines.append(f"| {speed:.0f} | " + " | ".join(cells + ["(still air)"] * (len(WIND_FROM) - len(cells))) + " |")
    return lines


def summary_table(rows: list[dict]) -> list[str]:
    lines = ["\n| model | gliders flown | at goal | within 10 m | within 20 m | max error m | surprise landouts | "
             "infeasible plans | IPs visited |", "|---|---|---|---|---|---|---|---|---|"]
    for model in MODELS:
        mine = [r for r in rows if r["model"] == model]
        flown = [r for r in mine if r["outcome"] != "infeasible"]
        goal = [r for r in flown if r["outcome"] == "goal"]
        errors = np.array([abs(r["predicted"] - r["flown"]) for r in goal])
        lines.append(f"| {model} | {len(flown)} | {len(goal)} | {np.mean(errors <= 10):.0%} | {np.mean(errors <= 20):.0%} | "
                     f"{errors.max():.1f} | {sum(r['outcome'] == 'landed_out' for r in flown)} | "
                     f"{sum(r['outcome'] == 'infeasible' for r in mine)} | {sum(r.get('ips', 0) for r in flown)} |")
    return lines


def sweep_landouts(workers: int) -> list[str]:
    """runs/sweeps/thermal-strength.toml flown under each model (every sample both ways)."""
    from soar.batch import read_results, run_batch

    lines = ["\nruns/sweeps/thermal-strength.toml (20 samples x 2 gliders), each sample under both models\n",
             "| model | gliders flown | landed out (surprise) | runs infeasible | at goal |", "|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as folder:
        sweep = Path(folder) / "sweep.toml"
        text = (ROOT / "runs" / "sweeps" / "thermal-strength.toml").read_text()
        text = text.replace('base = "../thesis/s1.toml"', f'base = "{ROOT / "runs" / "thesis" / "s1.toml"}"')
        sweep.write_text(text.replace("[vary]", 'energy_model = ["thesis", "physical"]\nreplan = [false]\n[vary]'))
        rows = read_results(run_batch(sweep, Path(folder) / "out", workers=workers, record="none", progress=False))
    for model in MODELS:
        mine = [r for r in rows if f"-{model}-" in r["run_id"]]
        flown = [r for r in mine if r["outcome"] != "error"]
        lines.append(f"| {model} | {len(flown)} | {sum(r['outcome'] == 'landed_out' for r in flown)} | "
                     f"{len({r['run_id'] for r in mine if r['outcome'] == 'error'})} | "
                     f"{sum(r['outcome'] == 'goal' for r in flown)} |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one case in nine, and no sweep")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = [r for case_rows in pool.map(fly_case, cases(args.quick)) for r in case_rows]
    print("\n".join(summary_table(rows)))
    for model in MODELS:
        print("\n".join(error_table(rows, model)))
    if not args.quick:
        print("\n".join(sweep_landouts(args.workers)))


if __name__ == "__main__":
    main()
