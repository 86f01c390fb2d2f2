"""Batches keyed by what they compute: a changed run is flown again and a kept one is not, two scenario files of
one name are two runs, another sweep's folder is refused, two batches never share a folder, an infeasible run is
a result, and bad arguments or a damaged results file are one-line refusals (exit 2)."""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from soar.batch import read_results, results_path
from soar.cli import main

ONE_THERMAL = (Path(__file__).resolve().parent.parent / "runs" / "checks" / "one_thermal.toml").read_text()
#: The glider of one_thermal.toml started so low that no plan reaches its goal: a run that plans and flies nothing.
UNREACHABLE = ONE_THERMAL.replace("altitude_m = 150.0", "altitude_m = 40.0")


def sweep_file(folder: Path, name: str = "keys", base: str = 'base = "base.toml"', extra: str = "",
               vary: str = "") -> Path:
    path = folder / f"{name}.toml"
    path.write_text(f'[sweep]\nname = "{name}"\n{base}\nsamples = 1\nseed = 1\n{extra}\n[vary]\n{vary}\n')
    return path


def batch(sweep: Path, out: Path, *flags: str) -> int:
    return main(["batch", str(sweep), "-o", str(out), "--workers", "1", "--record", "none", *flags])


def exit_status(argv: list[str]) -> int:
    """``soar``'s exit status, whether an argument argparse refuses returns it or raises SystemExit."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def by_run(out: Path) -> dict[str, dict]:
    return {r["run_id"]: r for r in read_results(results_path(out))}


def error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.mark.flight
def test_two_files_of_one_name_are_two_runs_and_only_the_changed_one_is_flown_again(tmp_path, capsys):
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "s.toml").write_text(ONE_THERMAL)
    sweep = sweep_file(tmp_path, base='scenarios = ["a/s.toml", "b/s.toml"]')
    out = tmp_path / "out"
    assert batch(sweep, out) == 0
    first = by_run(out)
    assert len(first) == 2 and all(r["outcome"] == "goal" for r in first.values())
    assert all((out / run / "summary.json").exists() for run in first)
    capsys.readouterr()
    (tmp_path / "b" / "s.toml").write_text(UNREACHABLE)           # b's run changes, a's does not
    assert batch(sweep, out) == 0                                   # an infeasible run is a result
    said = capsys.readouterr().out
    assert "batch: 1 run changed since the last batch: re-flying it" in said
    assert "batch: 2/2 runs finished, 1 with every glider at its goal" in said
    assert "1/2 runs with every glider at its goal" in said
    second = by_run(out)
    (a_run,) = [run for run in first if "-a_s-" in run]
    (b_run,) = [run for run in first if "-b_s-" in run]
    assert second[a_run] == first[a_run]                            # not flown again: the same wall time too
    assert second[b_run]["outcome"] == "infeasible" and "cannot reach the goal" in second[b_run]["detail"]
    assert not (out / b_run / "summary.json").exists()              # the earlier flight is not left beside it
    report = (out / "batch-report.md").read_text()
    assert "| gliders flown | 1 |" in report and "| runs with no feasible plan (not flown) | 1 |" in report
    assert batch(sweep, out) == 0
    assert "nothing to fly" in capsys.readouterr().out
    assert by_run(out) == second                                    # the infeasible run is not planned again


def test_a_changed_variation_is_flown_again_and_new_samples_are_added(tmp_path, capsys):
    (tmp_path / "base.toml").write_text(UNREACHABLE)
    out = tmp_path / "out"
    sweep = sweep_file(tmp_path, vary="thermal_strength_scale = { uniform = [0.8, 1.2] }")
    assert batch(sweep, out) == 0
    first = by_run(out)
    sweep = sweep_file(tmp_path, vary="thermal_strength_scale = { uniform = [0.3, 0.4] }")
    capsys.readouterr()
    assert batch(sweep, out) == 0
    assert "batch: 1 run changed since the last batch: re-flying it" in capsys.readouterr().out
    second = by_run(out)
    assert second.keys() == first.keys()
    assert all(0.3 <= r["vary_thermal_strength_scale"] <= 0.4 for r in second.values())
    sweep.write_text(sweep.read_text().replace("samples = 1", "samples = 3"))
    assert batch(sweep, out) == 0
    said = capsys.readouterr().out
    assert "batch: 2 runs not flown yet" in said and "batch: 1 run already flown: kept" in said
    third = by_run(out)
    assert len(third) == 3 and all(third[run] == row for run, row in second.items())


def test_another_sweep_into_the_folder_is_refused_unless_overwrite(tmp_path, capsys):
    (tmp_path / "base.toml").write_text(UNREACHABLE)
    out = tmp_path / "out"
    assert batch(sweep_file(tmp_path, "first"), out) == 0
    before = sorted(p.name for p in out.iterdir())
    capsys.readouterr()
    other = sweep_file(tmp_path, "second")
    assert batch(other, out) == 2
    line = error_line(capsys)
    assert str(out) in line and "'first'" in line and "--overwrite" in line
    assert sorted(p.name for p in out.iterdir()) == before
    assert batch(other, out, "--overwrite") == 0
    runs = by_run(out)
    assert len(runs) == 1 and all(run.startswith("second-") for run in runs)
    assert not any(p.name.startswith("first-") for p in out.iterdir())
    assert "Batch report: second" in (out / "batch-report.md").read_text()


@pytest.mark.parametrize("extra, field", [('aircraft = ["coopsoar-uav", "coopsoar-uav"]', "sweep.aircraft"),
                                          ('energy_model = ["thesis", "thesis"]', "sweep.energy_model")])
def test_a_list_entry_given_twice_is_a_bad_sweep_value(tmp_path, capsys, extra, field):
    (tmp_path / "base.toml").write_text(ONE_THERMAL)
    assert batch(sweep_file(tmp_path, extra=extra), tmp_path / "out") == 2
    line = error_line(capsys)
    assert field in line and "twice" in line
    assert not (tmp_path / "out").exists()


def test_a_scenario_listed_twice_is_a_bad_sweep_value(tmp_path, capsys):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "s.toml").write_text(ONE_THERMAL)
    assert batch(sweep_file(tmp_path, base='scenarios = ["a/s.toml", "a/../a/s.toml"]'), tmp_path / "out") == 2
    assert "sweep.scenarios" in error_line(capsys)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("flags", [["--workers", "0"], ["--workers", "-3"], ["--dask-local", "0"]])
def test_no_workers_is_refused_before_anything_is_written(tmp_path, capsys, flags):
    (tmp_path / "base.toml").write_text(ONE_THERMAL)
    sweep = sweep_file(tmp_path)
    assert exit_status(["batch", str(sweep), "-o", str(tmp_path / "out"), *flags]) == 2
    line = error_line(capsys)
    assert flags[0] in line and repr(flags[1]) in line
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("damage", ["truncated", "foreign"])
def test_a_damaged_results_file_is_named(tmp_path, capsys, damage):
    (tmp_path / "base.toml").write_text(UNREACHABLE)
    out = tmp_path / "out"
    sweep = sweep_file(tmp_path)
    assert batch(sweep, out) == 0
    path = results_path(out)
    if damage == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    else:
        pq.write_table(pa.table({"x": [1, 2]}), path)
    capsys.readouterr()
    assert batch(sweep, out) == 2
    assert str(path) in error_line(capsys)


@pytest.mark.flight
def test_a_second_batch_on_a_folder_in_use_is_refused(tmp_path, capsys):
    (tmp_path / "base.toml").write_text(ONE_THERMAL)
    sweep = sweep_file(tmp_path)
    out = tmp_path / "out"
    first = subprocess.Popen([sys.executable, "-m", "soar", "batch", str(sweep), "-o", str(out), "--workers", "1",
                              "--record", "none"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not (out / "batch.json").exists():                       # written once the folder is locked
        assert first.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    assert batch(sweep, out) == 2
    assert "is being written by another soar batch" in error_line(capsys)
    assert first.wait(timeout=120) == 0, first.stderr.read()
    rows = read_results(results_path(out))
    assert [r["outcome"] for r in rows] == ["goal"]
