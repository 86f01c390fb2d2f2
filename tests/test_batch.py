"""Batches: the same rows from the process pool and a Dask LocalCluster, resume after a kill, failures as rows."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from soar.batch import read_results, results_path
from soar.cli import main

SMOKE = Path(__file__).resolve().parent.parent / "runs" / "sweeps" / "ci-smoke.toml"


def strip(rows):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


@pytest.fixture(scope="module")
def pool_rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("pool")
    assert main(["batch", str(SMOKE), "-o", str(out), "--workers", "2"]) == 0
    return out, read_results(results_path(out))


@pytest.mark.flight
def test_pool_runs_every_sample_and_writes_the_report(pool_rows):
    out, rows = pool_rows
    assert len(rows) == 4 and len({r["run_id"] for r in rows}) == 4
    assert all(r["outcome"] == "goal" and r["error"] == "" for r in rows)
    assert all(0.8 <= r["vary_thermal_strength_scale"] <= 1.2 for r in rows)
    assert len({r["seed"] for r in rows}) == 4 and all(r["thermals_found"] == r["thermals_visited"] == 1 for r in rows)
    report = (out / "batch-report.md").read_text()
    assert "runs with every glider at its goal | 4 (100 %)" in report
    assert all(f"]({r['run_id']}/)" in report for r in rows)
    assert (out / "batch-report.html").read_text().count("data:image/png;base64,") == 1


@pytest.mark.flight
def test_dask_local_cluster_gives_identical_rows(pool_rows, tmp_path):
    _, rows = pool_rows
    assert main(["batch", str(SMOKE), "-o", str(tmp_path), "--dask-local", "2", "--record", "none"]) == 0
    assert strip(read_results(results_path(tmp_path))) == strip(rows)


@pytest.mark.flight
def test_derived_scenario_reproduces_its_run(pool_rows, tmp_path):
    out, rows = pool_rows
    row = rows[1]
    derived = out / row["run_id"] / "scenario.toml"
    assert "[thermal.actual]" in derived.read_text()             # the actual air drawn for the run
    assert main(["fly", str(derived), "-o", str(tmp_path), "--rerun", "off", "--seed", str(row["seed"])]) == 0
    glider = json.loads((tmp_path / "summary.json").read_text())["gliders"][0]
    assert glider["flown_height_loss_m"] == row["flown_loss_m"]
    assert glider["final_height_m"] == row["arrival_height_m"]


@pytest.mark.flight
def test_killed_batch_resumes_without_duplicates(pool_rows, tmp_path):
    _, rows = pool_rows
    command = [sys.executable, "-m", "soar", "batch", str(SMOKE), "-o", str(tmp_path), "--workers", "1",
               "--record", "none"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    while not results_path(tmp_path).exists():
        assert process.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=30)
    partial = read_results(results_path(tmp_path))
    assert 1 <= len(partial) < 4
    assert main(["batch", str(SMOKE), "-o", str(tmp_path), "--workers", "2", "--record", "none"]) == 0
    final = read_results(results_path(tmp_path))
    assert len({r["run_id"] for r in final}) == len(final) == 4
    assert strip(final) == strip(rows)


def test_failing_runs_become_error_rows(tmp_path):
    sweep = tmp_path / "bad.toml"
    sweep.write_text(SMOKE.read_text().replace("samples = 4", "samples = 2").replace(
        "start_height_offset_m = { normal = [0.0, 5.0] }", "start_height_offset_m = { normal = [-500.0, 0.0] }")
        .replace('base = "../checks/one_thermal.toml"', f'base = "{SMOKE.parent.parent / "checks" / "one_thermal.toml"}"'))
    # a batch with failed runs exits 5 (not 0: a failure is not a success)
    assert main(["batch", str(sweep), "-o", str(tmp_path / "out"), "--workers", "1", "--record", "none"]) == 5
    rows = read_results(results_path(tmp_path / "out"))
    assert len(rows) == 2 and all(r["outcome"] == "error" for r in rows)
    assert all("altitude_m" in r["error"] and "ScenarioError" in r["error"] for r in rows)


@pytest.mark.parametrize("edit, field", [(("samples = 4", "samples = 0"), "sweep.samples"),
                                         (("seed = 1", "seed = 1\nspeed = 3"), "sweep.speed"),
                                         (("seed = 1", "seed = -1"), "sweep.seed"),
                                         (("wind_speed_mps = { uniform = [0.0, 2.0] }", "gusts = { uniform = [0, 1] }"),
                                          "vary.gusts"),
                                         (("{ uniform = [0.8, 1.2] }", "{ uniform = [1.2, 0.8] }"),
                                          "vary.thermal_strength_scale")])
def test_bad_sweep_files_are_named(tmp_path, capsys, edit, field):
    text = SMOKE.read_text().replace(*edit).replace('base = "../checks/one_thermal.toml"',
                                                    f'base = "{SMOKE.parent.parent / "checks" / "one_thermal.toml"}"')
    sweep = tmp_path / "s.toml"
    sweep.write_text(text)
    assert main(["batch", str(sweep), "-o", str(tmp_path / "out")]) == 2
    assert field in capsys.readouterr().err


def test_the_risk_picture_gives_each_way_of_flying_its_outcomes_and_interest_points():
    from soar.batch_report import _risk_picture

    def row(outcome, ips, replan, share, p=0.9):
        return {"run_id": "r", "outcome": outcome, "interest_points_passed": ips, "replan": replan,
                "share_thermals": share, "energy_model": "physical", "goal_probability": p}

    rows = [row("goal", 2, False, False), row("landed_out", 1, False, False),
            row("goal", 2, True, True), row("landed_at_field", 0, True, True, 0.5), row("goal", 1, True, True),
            {"run_id": "x", "outcome": "infeasible", "replan": True, "share_thermals": True}]
    off, shared = _risk_picture(rows)
    assert off == ["physical, replanning off", "2", "50 %", "0 %", "50 %", "1.50", "0.90"]
    assert shared == ["physical, replanning, shared map", "3", "67 %", "33 %", "0 %", "1.00", "0.77"]


def test_a_run_id_too_long_for_a_name_gives_a_short_distinct_scenario_name():
    from planner import NAME_PATTERN
    from soar.batch import scenario_name

    long = "forecast-errors-fields-s1-coopsoar-uav-physical-noreplan-s000-seed1"
    other = long.replace("s000", "s001")
    assert scenario_name("short-id") == "short-id"
    assert len(scenario_name(long)) == 64 and NAME_PATTERN.fullmatch(scenario_name(long))
    assert scenario_name(long) != scenario_name(other)
