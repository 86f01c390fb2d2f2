"""The flight benchmark on a scenario of the user's own: a bad file or a mission that cannot be flown gets the
CLI's one-line error and exit code, not a traceback (a reviewer runs ``bench/flight.py`` on scenarios we have not
seen)."""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ONE_THERMAL = (ROOT / "runs" / "checks" / "one_thermal.toml").read_text()


def changed(text: str, *replacements: tuple[str, str]) -> str:
    """``text`` with each (old, new) replaced, every old present (else the bench would fly the whole benchmark)."""
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    return text


def flight_bench(scenario: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "bench" / "flight.py"), str(scenario)], capture_output=True,
                          text=True, timeout=300)


def test_a_bad_scenario_is_one_line_naming_the_file_and_field(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(changed(ONE_THERMAL, ("glide_ratio = 20.0", 'glide_ratio = "steep"')))
    run = flight_bench(path)
    assert run.returncode == 2 and run.stdout == ""
    assert run.stderr.count("\n") == 1 and "bad.toml" in run.stderr and "planner.glide_ratio" in run.stderr
    assert "steep" in run.stderr and "Traceback" not in run.stderr


def test_a_mission_that_cannot_reach_its_goal_is_reported_infeasible(tmp_path):
    path = tmp_path / "low.toml"
    path.write_text(changed(ONE_THERMAL, ("altitude_m = 150.0", "altitude_m = 40.0"), ("gain_m = 150.0", "gain_m = 5.0")))
    run = flight_bench(path)
    assert run.returncode == 3 and run.stderr.startswith("infeasible: ") and "g1" in run.stderr
    assert "Traceback" not in run.stderr


def table_rows(text: str, heading: str) -> dict[str, dict[str, str]]:
    """The rows of the markdown table after ``heading`` in a bench's output, by their first cell, each by column."""
    lines = text[text.index(heading):].splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("| "))
    header = [cell.strip() for cell in lines[start].strip("|").split("|")]
    rows = {}
    for line in lines[start + 2:]:
        if not line.startswith("| "):
            break
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        rows[cells[0]] = dict(zip(header, cells))
    return rows


def count(cell: str) -> int:
    return int(cell.split()[0])


@pytest.mark.slow
@pytest.mark.flight
def test_the_robustness_bench_flies_each_way_and_its_counts_add_up(tmp_path):
    from soar.formats.cup import load_scenario

    sweep_text = (ROOT / "runs" / "sweeps" / "forecast-errors.toml").read_text()
    sweep = tmp_path / "tiny.toml"
    sweep.write_text(changed(sweep_text, ("samples = 10", "samples = 1"),
                             ('scenarios = ["../thesis/s1.toml", "../thesis/s2.toml", "../thesis/s3.toml"]',
                              f'scenarios = ["{ROOT / "runs" / "thesis" / "s2.toml"}"]')))
    run = subprocess.run([sys.executable, str(ROOT / "bench" / "robustness.py"), "--sweep", str(sweep), "-o",
                          str(tmp_path / "runs")], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""                                    # no progress lines when not on a terminal
    ways = ("replanning off", "replanning alone", "replanning, shared map", "hindsight plan (actual air, replanning off)")
    everything = table_rows(run.stdout, "All runs:")
    feasible_runs, excluded = map(int, re.search(r"feasible plan in hindsight \((\d+); excluded: (\d+) runs",
                                                  run.stdout).groups())
    assert feasible_runs + excluded == 1
    feasible = table_rows(run.stdout, "Runs with a feasible plan")
    for table, runs in ((everything, 1), (feasible, feasible_runs)):
        assert list(table) == list(ways)
        for row in table.values():
            assert count(row["runs"]) == runs
            flown = runs - count(row["runs infeasible"]) - count(row["runs failed"])
            assert count(row["gliders"]) == 2 * flown              # s2 has two gliders
            assert count(row["gliders"]) == sum(count(row[k]) for k in ("at goal", "at a field", "lost", "other"))
    for way, label in zip(ways, ("noreplan", "alone", "shared", "hindsight")):    # every replan the flights logged
        logged = [json.loads(f.read_text())["replans"] for f in (tmp_path / "runs").glob(f"*-{label}-*/summary.json")]
        assert count(everything[way]["replans"]) == sum(map(len, logged))
        assert (everything[way]["replan latency s (median, max)"] == "-") == (not any(logged))
    assert count(everything["replanning off"]["replans"]) == 0 == count(everything[ways[3]]["replans"])
    risk = table_rows(run.stdout, "Risk picture:")
    assert list(risk) == list(ways)
    for way, row in everything.items():
        if count(row["gliders"]):
            assert risk[way]["goal rate"] == f"{count(row['at goal']) / count(row['gliders']):.0%}"

    derived = load_scenario(next((tmp_path / "runs").glob("*-noreplan-s000-*/scenario.toml")))
    hindsight = load_scenario(next((tmp_path / "runs").glob("*-hindsight-s000-*/scenario.toml")))
    actual = {t.id: (t.at, t.strength_mps) for t in derived.actual_air.thermals}
    assert actual != {t.id: (t.at, t.strength_mps) for t in derived.thermals}    # the sweep's errors were drawn
    assert {t.id: (t.at, t.strength_mps) for t in hindsight.thermals} == actual
    assert hindsight.environment.wind_mps == derived.actual_air.environment.wind_mps and hindsight.actual is None
