"""The daily workflow as a user goes through it: plan, then fly what was planned; fly again into the same folder
(refused, or replaced with --overwrite, the user's own files kept); two runs at once into one folder (the second
refused); shipped examples written into an empty folder. Real flights of the one-thermal check (a few seconds
each), the folder's manifest read back."""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from soar import mission
from soar.cli import main
from soar.record.check import check_run

ROOT = Path(__file__).resolve().parent.parent
RUNS = ROOT / "runs"
ONE_THERMAL = RUNS / "checks" / "one_thermal.toml"

pytestmark = pytest.mark.flight


def routes(plan: dict) -> list:
    return [[leg["control_points"] for leg in g["legs"]] for g in plan["epp"]["gliders"]]


def manifest(folder: Path) -> dict:
    return json.loads((folder / mission.MANIFEST).read_text())


def test_plan_then_fly_flies_the_plan_that_was_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    scenario = tmp_path / "one_thermal.toml"
    shutil.copy(ONE_THERMAL, scenario)
    assert main(["plan", str(scenario)]) == 0
    written = tmp_path / "out" / "one_thermal" / "plan.json"
    plan = json.loads(written.read_text())
    assert plan["scenario_digest"] == mission.scenario_digest(scenario)
    plan["solver"] = "written-by-hand"               # a mark only the file carries: a new plan would not have it
    written.write_text(json.dumps(plan))
    capsys.readouterr()
    assert main(["fly", str(scenario), "--rerun", "off"]) == 0
    said = capsys.readouterr().out.splitlines()
    assert said[0] == f"flying {Path('out/one_thermal/plan.json')}, which soar plan wrote for this scenario " \
                      "(replanning in flight from there)"
    folder = tmp_path / "out" / "one_thermal"
    flown = json.loads((folder / "plans" / "000.json").read_text())
    assert flown["solver"] == "written-by-hand" and routes(flown) == routes(plan)
    listed = manifest(folder)
    assert listed["complete"] and "plan.json" in listed["files"] and "summary.json" in listed["files"]
    assert listed["scenario_digest"] == plan["scenario_digest"]


def test_a_plan_for_another_version_of_the_scenario_is_not_flown(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    shutil.copy(ONE_THERMAL, scenario)
    out = tmp_path / "run"
    assert main(["plan", str(scenario), "-o", str(out / "plan.json")]) == 0
    scenario.write_text(scenario.read_text().replace("altitude_m = 150.0", "altitude_m = 160.0"))
    capsys.readouterr()
    assert main(["fly", str(scenario), "-o", str(out), "--rerun", "off"]) == 2
    err = capsys.readouterr().err
    assert "holds an earlier run (plan.json" in err and len(err.splitlines()) == 1
    assert main(["fly", str(scenario), "-o", str(out), "--rerun", "off", "--overwrite"]) == 0
    assert "flying" not in capsys.readouterr().out                  # planned anew, for the scenario as it is
    assert json.loads((out / "plan.json").read_text())["scenario_digest"] == mission.scenario_digest(scenario)


def test_a_plan_given_with_plan_into_its_own_folder_is_accepted(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    plan = out / "plan.json"
    assert main(["plan", str(ONE_THERMAL), "-o", str(plan)]) == 0
    document = json.loads(plan.read_text())
    del document["scenario_digest"]                  # a plan from anywhere, not only from soar plan
    plan.write_text(json.dumps(document))
    assert main(["fly", str(ONE_THERMAL), "--plan", str(plan), "-o", str(out), "--rerun", "off", "--replan", "off"]) == 0
    assert routes(json.loads(plan.read_text())) == routes(document)


def test_overwrite_removes_only_the_runs_own_files_and_never_the_scenario(tmp_path, capsys):
    """The folder holds the scenario being flown (named as a run names its resolved copies), the user's notes in
    plans/ and igc/, and the earlier run: --overwrite replaces the run and keeps everything else."""
    scenario = tmp_path / "scenario-ridge.toml"
    shutil.copy(ONE_THERMAL, scenario)
    assert main(["fly", str(scenario), "-o", str(tmp_path), "--rerun", "off"]) == 0
    first = manifest(tmp_path)["files"]
    (tmp_path / "plans" / "my-notes.json").write_text("{}")
    (tmp_path / "igc" / "my-flight.igc").write_text("mine")
    (tmp_path / "report_mine.png").write_bytes(b"mine")
    (tmp_path / "plans" / "001.json").write_text("{}")           # as a replan would be named: not in the manifest
    capsys.readouterr()
    assert main(["fly", str(scenario), "-o", str(tmp_path), "--rerun", "off"]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert main(["fly", str(scenario), "-o", str(tmp_path), "--rerun", "off", "--overwrite", "--seed", "3"]) == 0
    for mine in ("scenario-ridge.toml", "plans/my-notes.json", "igc/my-flight.igc", "report_mine.png",
                 "plans/001.json"):
        assert (tmp_path / mine).exists(), mine
    assert manifest(tmp_path)["files"] == first
    assert json.loads((tmp_path / "summary.json").read_text())["seed"] == 3
    assert not (tmp_path / mission.STAGING).exists()


def test_a_users_file_named_as_a_run_file_is_never_written_over(tmp_path, capsys):
    (tmp_path / "report.md").write_text("my report")
    assert main(["fly", str(ONE_THERMAL), "-o", str(tmp_path), "--rerun", "off", "--overwrite"]) == 2
    err = capsys.readouterr().err
    assert "report.md" in err and "no manifest lists it" in err and len(err.splitlines()) == 1
    assert (tmp_path / "report.md").read_text() == "my report"


def test_the_earlier_run_stays_whole_until_the_new_one_is_complete(tmp_path):
    """A replacement that fails after its flight (here: the report step raises) leaves the earlier run exactly as
    it was; the half-written new run is in the staging folder, which the next run clears."""
    mission.run_mission(ONE_THERMAL, tmp_path, record="mcap")
    before = {p: (tmp_path / p).read_bytes() for p in manifest(tmp_path)["files"]}

    def report_fails(result):
        raise OSError(27, "File too large", str(result.folder / "report.md"))

    with pytest.raises(OSError):
        mission.run_mission(ONE_THERMAL, tmp_path, seed=5, record="mcap", overwrite=True, then=report_fails)
    assert {p: (tmp_path / p).read_bytes() for p in manifest(tmp_path)["files"]} == before
    assert (tmp_path / mission.STAGING / "summary.json").exists()
    mission.run_mission(ONE_THERMAL, tmp_path, seed=5, record="mcap", overwrite=True)
    assert json.loads((tmp_path / "summary.json").read_text())["seed"] == 5
    assert not (tmp_path / mission.STAGING).exists()


def test_a_killed_run_is_replaced_by_overwrite_without_touching_files_from_before_it(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "igc").mkdir()
    (tmp_path / "igc" / "old.igc").write_text("mine")
    process = subprocess.Popen([sys.executable, "-m", "soar", "fly", str(ONE_THERMAL), "-o", str(tmp_path),
                                "--rerun", "off"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not ((tmp_path / "flight.mcap").exists() and (tmp_path / "flight.mcap").stat().st_size > 50_000):
        assert process.poll() is None and time.monotonic() < deadline
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    listed = manifest(tmp_path)
    assert not listed["complete"] and listed["kept"] == ["igc/old.igc"]
    lines, complete = check_run(tmp_path)
    assert not complete and f"{mission.MANIFEST}: INCOMPLETE (the run was stopped, or failed, before it finished)" in lines
    assert main(["fly", str(ONE_THERMAL), "-o", str(tmp_path), "--rerun", "off", "--overwrite"]) == 0
    assert (tmp_path / "notes.txt").read_text() == "mine" and (tmp_path / "igc" / "old.igc").read_text() == "mine"
    assert manifest(tmp_path)["complete"]
    lines, complete = check_run(tmp_path)
    assert complete and lines[0].startswith(f"{mission.MANIFEST}: a finished run")
    (tmp_path / "igc" / "g1.igc").unlink()
    lines, complete = check_run(tmp_path)
    assert not complete and "MISSING (igc/g1.igc, ...)" in lines[0]


def test_a_second_run_into_a_folder_being_written_is_refused(tmp_path, capsys):
    """While one soar fly holds the folder's lock, another is refused with one line (exit 2) and writes nothing;
    the lock goes with the process (here killed) and the folder can then be written."""
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time; from soar.mission import RunFolder\n"
                               "with RunFolder(sys.argv[1], True, 'x', sys.argv[2]):\n"
                               "    print('held', flush=True); time.sleep(600)", str(tmp_path), str(ONE_THERMAL)],
                              stdout=subprocess.PIPE, env=os.environ | {"PYTHONPATH": str(ROOT)})
    try:
        assert holder.stdout.readline().strip() == b"held"
        assert main(["fly", str(ONE_THERMAL), "-o", str(tmp_path), "--rerun", "off", "--overwrite"]) == 2
        err = capsys.readouterr().err
        assert "is being written by another soar run" in err and len(err.splitlines()) == 1
        assert not (tmp_path / "flight.mcap").exists()
    finally:
        holder.kill()
        holder.wait(timeout=30)
    with mission.RunFolder(tmp_path, True, "x", ONE_THERMAL):            # the kill released the lock
        pass


@pytest.mark.parametrize("name, files", [
    ("demo", ["demo.toml"]),
    ("s1", ["thesis/s1.toml"]),
    ("ci-smoke", ["sweeps/ci-smoke.toml", "checks/one_thermal.toml"]),
    ("forecast-errors", ["sweeps/forecast-errors.toml", "thesis/s1.toml", "thesis/s2.toml", "thesis/s3.toml"]),
])
def test_example_writes_the_shipped_files_into_an_empty_folder(tmp_path, capsys, name, files):
    assert main(["example", name, "-o", str(tmp_path)]) == 0
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*.toml")) == sorted(files)
    for rel in files:
        assert (tmp_path / rel).read_bytes() == (RUNS / rel).read_bytes()
    if name.startswith(("ci", "forecast")):
        import tomllib

        sweep = tomllib.loads((tmp_path / files[0]).read_text())["sweep"]
        for ref in [sweep["base"]] if "base" in sweep else sweep["scenarios"]:     # its scenarios resolve there
            assert (tmp_path / files[0]).parent.joinpath(ref).resolve().is_file()
    assert main(["example", name, "-o", str(tmp_path)]) == 0                       # the same files: fine again
    (tmp_path / files[0]).write_text("# mine")
    capsys.readouterr()
    assert main(["example", name, "-o", str(tmp_path)]) == 2
    assert "differs" in capsys.readouterr().err
    assert (tmp_path / files[0]).read_text() == "# mine"


def test_example_from_an_empty_folder_then_fly_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["example", "one_thermal"]) == 0
    assert main(["fly", "checks/one_thermal.toml", "--rerun", "off"]) == 0
    assert manifest(tmp_path / "out" / "one_thermal")["complete"]


@pytest.mark.packaging
@pytest.mark.slow
def test_the_installed_wheel_writes_the_examples_from_an_empty_folder(tmp_path):
    dist, installed, empty = tmp_path / "dist", tmp_path / "installed", tmp_path / "empty"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(dist),
                    str(ROOT)], check=True, capture_output=True)
    (wheel,) = dist.glob("coopsoar-*.whl")
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(installed), str(wheel)],
                   check=True, capture_output=True)
    empty.mkdir()
    env = os.environ | {"PYTHONPATH": str(installed)}
    run = subprocess.run([installed / "bin" / "soar", "example", "ci-smoke"], cwd=empty, env=env, capture_output=True,
                         text=True)
    assert run.returncode == 0, run.stderr
    for rel in ("sweeps/ci-smoke.toml", "checks/one_thermal.toml"):
        assert (empty / rel).read_bytes() == (RUNS / rel).read_bytes()


def test_soar_plan_times_every_stage_and_the_stages_add_up_to_its_time(tmp_path):
    """The stages printed (start-up, reading, VSP, EPP, the rest of planning, writing) add up to the total printed,
    and the total to the command's own wall time within 10 % (the interpreter's start before soar's first line
    is the rest)."""
    import re
    import subprocess
    import sys
    import time

    started = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "soar", "plan", str(ROOT / "runs" / "demo.toml"), "-o",
                          str(tmp_path / "plan.json")], capture_output=True, text=True, timeout=300)
    wall = time.perf_counter() - started
    assert run.returncode == 0, run.stderr
    (line,) = [x for x in run.stdout.splitlines() if x.startswith("stages: ")]
    parts = [float(s) for s in re.findall(r" (\d+\.\d+) s[,;]", line)]
    total = float(re.search(r"; (\d+\.\d+) s in all", line).group(1))
    assert len(parts) == 6 and "VSP search" in line and "EPP paths" in line
    assert sum(parts) == pytest.approx(total, abs=0.02 * len(parts))
    assert total <= wall and total >= 0.9 * wall - 0.5
