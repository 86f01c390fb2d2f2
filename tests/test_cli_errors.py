"""Bad arguments and bad input on the command line: each is exit 2 (3 for an infeasible plan) with one line naming
what is wrong, checked before anything is written, never exit 70 and never a hang; and the small things a new
user meets (--version, units in the table, what --record means, messages that say where and by how much)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import tomli_w

from soar.cli import main

ROOT = Path(__file__).resolve().parent.parent
RUNS = ROOT / "runs"
ONE_THERMAL = RUNS / "checks" / "one_thermal.toml"
DEMO = RUNS / "demo.toml"


def soar(*args: str, env: dict | None = None, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """The installed command as a user runs it, with a deadline: a hang fails the test instead of stalling it."""
    return subprocess.run([sys.executable, "-m", "soar", *map(str, args)], capture_output=True, text=True,
                          timeout=120, env=os.environ | {"PYTHONPATH": str(ROOT)} | (env or {}), cwd=cwd)


def one_line(text: str) -> str:
    lines = text.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in text, text
    return lines[0]


@pytest.fixture(scope="module")
def plans(tmp_path_factory):
    """A plan of the demo from soar plan, and one made with --vsp-only."""
    folder = tmp_path_factory.mktemp("plans")
    assert main(["plan", str(DEMO), "-o", str(folder / "plan.json")]) == 0
    assert main(["plan", str(DEMO), "--vsp-only", "-o", str(folder / "vsp.json")]) == 0
    return folder


# --- every bad argument: exit 2, one line, nothing written ----------------------------------------------------
BAD_ARGUMENTS = {
    "tolerance nan": (["export-mission", "{plan}", "--scenario", DEMO, "-o", "{out}", "--tolerance", "nan"], "--tolerance"),
    "tolerance -1": (["export-mission", "{plan}", "--scenario", DEMO, "-o", "{out}", "--tolerance", "-1"], "--tolerance"),
    "tolerance 0.1": (["export-mission", "{plan}", "--scenario", DEMO, "-o", "{out}", "--tolerance", "0.1"], "--tolerance"),
    "vsp-only plan": (["export-mission", "{vsp}", "--scenario", DEMO, "-o", "{out}"], "no routes"),
    "fly seed -1": (["fly", ONE_THERMAL, "-o", "{out}", "--seed", "-1"], "--seed"),
    "plan seed -1": (["plan", ONE_THERMAL, "-o", "{out}/p.json", "--seed", "-1"], "--seed"),
    "rerun connect bogus": (["fly", ONE_THERMAL, "-o", "{out}", "--rerun", "connect", "bogus:::"], "bogus:::"),
    "rerun nonsense": (["fly", ONE_THERMAL, "-o", "{out}", "--rerun", "loud"], "--rerun"),
    "time-limit -1": (["plan", ONE_THERMAL, "-o", "{out}/p.json", "--time-limit", "-1"], "--time-limit"),
    "time-limit nan": (["plan", ONE_THERMAL, "-o", "{out}/p.json", "--time-limit", "nan"], "--time-limit"),
    "iterations -5": (["plan", ONE_THERMAL, "-o", "{out}/p.json", "--iterations", "-5"], "--iterations"),
    "workers 0": (["batch", RUNS / "sweeps" / "ci-smoke.toml", "-o", "{out}", "--workers", "0"], "--workers"),
    "dask-local 0": (["batch", RUNS / "sweeps" / "ci-smoke.toml", "-o", "{out}", "--dask-local", "0"], "--dask-local"),
    "bank-limit nan": (["polar", "coopsoar-uav", "-o", "{out}/p.toml", "--bank-limit", "nan"], "--bank-limit"),
    "field alt nan": (["field", DEMO, "--alt", "nan", "--png", "{out}/f.png"], "--alt"),
}


@pytest.mark.parametrize("case", sorted(BAD_ARGUMENTS))
def test_every_bad_argument_is_exit_2_with_one_line_before_anything_is_written(tmp_path, plans, case):
    args, named = BAD_ARGUMENTS[case]
    out = tmp_path / "out"
    filled = [str(a).format(plan=plans / "plan.json", vsp=plans / "vsp.json", out=out) for a in args]
    run = soar(*filled)
    assert run.returncode == 2, run.stderr
    assert named in one_line(run.stderr)
    assert not out.exists()


@pytest.mark.parametrize("value", ["abc", "nan", "-3", "0"])
def test_a_bad_number_in_the_environment_is_exit_2_before_the_flight(tmp_path, value):
    run = soar("fly", ONE_THERMAL, "-o", tmp_path / "out", env={"COOPSOAR_RRD_FLUSH_S": value})
    assert run.returncode == 2
    assert "COOPSOAR_RRD_FLUSH_S" in one_line(run.stderr)
    assert not (tmp_path / "out").exists()


def test_export_mission_refuses_a_plan_soar_plan_called_infeasible(tmp_path):
    """A glider heading away from a goal it can barely glide to: the PH route with its turn is beyond its range;
    soar plan says so (exit 3), and export-mission writes no mission from it (exit 3, one line)."""
    scenario = tmp_path / "turn_back.toml"
    scenario.write_text(tomli_w.dumps({
        "scenario": {"name": "turn_back"},
        "planner": {"energy_model": "thesis", "glide_ratio": 20.0, "reserve_m": 10.0, "cruise_speed_mps": 12.0},
        "glider": [{"id": "g1", "start": [0.0, 0.0], "heading_deg": 270.0, "goal": [2750.0, 0.0],
                    "altitude_m": 150.0}]}))
    plan = tmp_path / "plan.json"
    assert soar("plan", scenario, "-o", plan).returncode == 3
    run = soar("export-mission", plan, "--scenario", scenario, "-o", tmp_path / "m")
    assert run.returncode == 3
    assert "not exported" in one_line(run.stderr) and "beyond its energy" in run.stderr
    assert not (tmp_path / "m").exists()


@pytest.mark.parametrize("value", ["1e400", "-1e400"])
def test_fly_refuses_a_plan_with_an_infinite_prediction(tmp_path, capsys, value):
    plan = tmp_path / "plan.json"
    assert main(["plan", str(ONE_THERMAL), "-o", str(plan)]) == 0
    text = plan.read_text()
    arrival = json.loads(text)["epp"]["gliders"][0]["predicted_arrival_height_m"]
    plan.write_text(text.replace(f'"predicted_arrival_height_m": {json.dumps(arrival)}',
                                 f'"predicted_arrival_height_m": {value}', 1))
    capsys.readouterr()
    assert main(["fly", str(ONE_THERMAL), "--plan", str(plan), "-o", str(tmp_path / "run")]) == 2
    err = one_line(capsys.readouterr().err)
    assert "arrival_height_m" in err and "finite" in err
    assert not (tmp_path / "run").exists()


# --- the smaller things ---------------------------------------------------------------------------------------
def test_rerun_takes_one_value_and_leaves_the_scenario_alone():
    from soar.cli import build_parser, joined_rerun

    parser = build_parser()
    for argv, mode, live in (
            (["fly", "--rerun", "off", "s.toml"], "off", ()),
            (["fly", "--rerun", "spawn", "s.toml"], "spawn", ("spawn",)),
            (["fly", "--rerun", "connect", "127.0.0.1:1", "s.toml"], "connect",
             ("connect", "rerun+http://127.0.0.1:1/proxy")),
            (["fly", "s.toml", "--rerun", "connect", "rerun+http://h:9876/proxy"], "connect",
             ("connect", "rerun+http://h:9876/proxy")),
            (["fly", "s.toml"], "save", ())):
        args = parser.parse_args(joined_rerun(argv))
        assert (args.scenario, args.rerun) == ("s.toml", (mode, live))


@pytest.mark.flight
def test_fly_with_rerun_off_before_the_scenario_flies_it(tmp_path):
    run = soar("fly", "--rerun", "off", ONE_THERMAL, "-o", tmp_path / "run")
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "run" / "flight.mcap").exists() and not (tmp_path / "run" / "flight.rrd").exists()
    header = run.stdout.splitlines()[0]
    for column in ("planned m", "flown m", "pred. arr. m", "arrival m", "xtrack rms/max m", "sim s", "wall s"):
        assert column in header                                     # every measured column says its unit


def test_check_of_a_file_is_bad_input_and_report_names_the_missing_folder(tmp_path):
    run = soar("check", DEMO)
    assert run.returncode == 2 and f"{DEMO}: not a folder" in one_line(run.stderr)
    missing = tmp_path / "out" / "nothing"
    for command in ("check", "report"):
        run = soar(command, missing)
        assert run.returncode == 2
        assert one_line(run.stderr) == f"error: {missing}: no such folder"
    assert not missing.exists()


def test_a_toml_syntax_error_names_the_file_and_the_place(tmp_path):
    path = tmp_path / "s.toml"
    lines = ONE_THERMAL.read_text().splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith("glide_ratio"))
    lines[at] = "glide_ratio = = 20.0"
    path.write_text("\n".join(lines) + "\n")
    run = soar("plan", path)
    assert run.returncode == 2
    err = one_line(run.stderr)
    assert err.startswith(f"error: {path}: not valid TOML (") and f"line {at + 1}, column 15" in err
    assert "None" not in err


def test_a_key_typo_gets_did_you_mean(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(ONE_THERMAL.read_text().replace("glide_ratio", "glide_ratoi"))
    run = soar("plan", path)
    assert run.returncode == 2
    assert one_line(run.stderr).endswith("planner.glide_ratoi = 20.0: unknown key (did you mean 'glide_ratio'?)")


def test_an_unreachable_goal_says_by_how_much(tmp_path):
    doc = tomllib.loads(ONE_THERMAL.read_text())
    doc["glider"][0]["goal"] = [9000.0, 0.0]
    doc.pop("thermal")
    for model in ("thesis", "physical"):
        doc["planner"]["energy_model"] = model
        path = tmp_path / f"{model}.toml"
        path.write_text(tomli_w.dumps(doc))
        run = soar("plan", path)
        assert run.returncode == 3
        err = one_line(run.stderr)
        unit = "height" if model == "physical" else "range"
        assert "g1 needs " in err and f" m more {unit} for the direct glide" in err
        if model == "thesis":                        # 9000 m against 150 m x 20 less the reserve
            reserve = doc["planner"]["reserve_m"]
            assert f"needs {9000 - (150 - reserve) * 20:.0f} m more range" in err


def test_version_and_help(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"coopsoar {version('coopsoar')}"
    with pytest.raises(SystemExit):
        main(["batch", "-h"])
    text = " ".join(capsys.readouterr().out.split())
    for level in ("none (", "mcap (", "all ("):
        assert level in text                          # --record's levels, each explained


def test_polar_without_output_writes_to_the_current_folder_not_the_package(tmp_path, monkeypatch, capsys):
    """Measuring the polar takes a minute of flights: here its writing is what is tested, on the shipped document."""
    from planner.aircraft import polar_file
    from soar import cli

    shipped = polar_file("coopsoar-uav")
    before = shipped.read_bytes()
    document = tomllib.loads(before.decode())
    monkeypatch.setattr("sim.polar.measure_polar", lambda aircraft, bank_limit: document)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["polar", "coopsoar-uav"]) == 0
    written = tmp_path / "polar-coopsoar-uav.toml"
    assert tomllib.loads(written.read_text()) == document
    assert shipped.read_bytes() == before
    assert f"wrote {written}" in capsys.readouterr().out


def test_a_torn_temporary_file_is_removed_and_one_left_is_named_by_check(tmp_path):
    from soar.mission import _atomic
    from soar.record.check import check_run

    def write_then_stop(path):
        path.write_bytes(b"half")
        raise KeyboardInterrupt                       # a SIGTERM while tracks.npz was being written

    with pytest.raises(KeyboardInterrupt):
        _atomic(tmp_path / "tracks.npz", write_then_stop)
    assert sorted(tmp_path.iterdir()) == []
    (tmp_path / ".partial-tracks.npz").write_bytes(b"half")     # left by a SIGKILL at that moment
    lines, complete = check_run(tmp_path)
    assert not complete
    assert any(line.startswith(".partial-tracks.npz: left by a run stopped while writing tracks.npz")
               for line in lines)


def test_example_lists_the_examples_and_suggests_a_close_name():
    run = soar("example")
    assert run.returncode == 0 and all(name in run.stdout for name in ("demo", "s1", "one_thermal", "ci-smoke"))
    run = soar("example", "ci-smok")
    assert run.returncode == 2 and "did you mean 'ci-smoke'" in one_line(run.stderr)
