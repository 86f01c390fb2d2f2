"""Issue 18's reproducers, one test per family, on the real components and the real command line: every bad
input a one-line error (exit 2), every torn file readable, nothing escapes, nothing silently wrong."""
from __future__ import annotations

import contextlib
import io
import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

from planner.scenario import ScenarioError, load_scenario
from planner.vsp import ProblemTooLarge, VspProblem
from planner.vsp.guard import check_size
from soar.cli import main
from soar.record.check import check_run, recover, rrd_summary

ROOT = Path(__file__).resolve().parent.parent
RUNS = ROOT / "runs"
GOOD = (Path(__file__).parent / "test_scenario_errors.py").read_text().split('GOOD = """')[1].split('"""')[0]


def write(tmp_path: Path, text: str | bytes, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


# --- 1, 7, 8, 10, 11: scenario values within physical ranges, names safe, the local frame's range ------------
SCENARIO_CASES = [
    ("glide_ratio = 20.0", "glide_ratio = 1e308", "planner.glide_ratio"),
    ("altitude_m = 300.0", "altitude_m = 1e308", "glider[0].altitude_m"),
    ("altitude_m = 300.0", "energy_m = 1e308", "glider[0].energy_m"),
    ("gain_m = 100.0", "gain_m = 1e308", "thermal[0].gain_m"),
    ("gain_m = 100.0", "energy_m = 1e308", "thermal[0].energy_m"),
    ("reserve_m = 30.0", "reserve_m = 30.0\nbank_limit_deg = 90", "planner.bank_limit_deg"),
    ("reserve_m = 30.0", "reserve_m = 30.0\nbank_limit_deg = 179", "planner.bank_limit_deg"),
    ("reserve_m = 30.0", "reserve_m = 30.0\ncruise_speed_mps = 1e308", "planner.cruise_speed_mps"),
    ("reserve_m = 30.0", "reserve_m = 30.0\ncruise_speed_mps = 40.0", "planner.cruise_speed_mps"),
    ('name = "t"', 'name = "../../x"', "scenario.name"),
    ('name = "t"', 'name = "/tmp/x"', "scenario.name"),
    ('name = "t"', 'name = "a\\u0000b"', "scenario.name"),
    ('name = "t"', 'name = ".hidden"', "scenario.name"),
    ('id = "g1"', 'id = "g/1"', "glider[0].id"),
    ('name = "t"', 'name = "t"\naircraft = "../coopsoar-uav"', "scenario.aircraft"),
    ("at = [1500.0, 500.0]", "at = [1e7, 500.0]", "interest_point[0].at"),
    ("goal = [3000.0, 0.0]", "goal = [1e7, 0.0]", "glider[0].goal"),
    ('name = "t"', 'name = "t"\norigin = { lat = 90.0, lon = 0.0 }', "scenario.origin.lat"),
    ("goal = [3000.0, 0.0]", "goal = [0.0, 0.0]", "glider[0].goal"),
    ("at = [2000.0, -300.0]", "at = [1500.0, 500.0]", "thermal[0].at"),
    ("at = [1500.0, 500.0]", "at = [3000.0, 0.0]", "interest_point[0].at"),
    ("heading_deg = 90.0", "heading_deg = 1e308", "glider[0].heading_deg"),
    ("gain_m = 100.0", "gain_m = 100.0\nw_star_mps = 1e308", "thermal[0].w_star_mps"),
    ("gain_m = 100.0", "gain_m = 100.0\nzi_m = 1e308", "thermal[0].zi_m"),
    ("reserve_m = 30.0", "reserve_m = 30.0\nmemory_limit_gb = -1.0", "planner.memory_limit_gb"),
]


@pytest.mark.parametrize("old, new, field", SCENARIO_CASES)
def test_out_of_range_values_and_unsafe_names_are_one_line_errors(tmp_path, capsys, old, new, field):
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new, 1))
    assert main(["plan", str(path), "-o", str(tmp_path / "p.json")]) == 2
    err = one_line_error(capsys)
    assert str(path) in err and field in err
    assert not (tmp_path / "p.json").exists()


def test_environment_out_of_range(tmp_path, capsys):
    path = write(tmp_path, GOOD + "\n[environment]\nwind = { from_deg = 270.0, speed_mps = 1e308 }\n")
    assert main(["plan", str(path)]) == 2
    assert "environment.wind.speed_mps" in one_line_error(capsys)


@pytest.mark.parametrize("data", [GOOD.encode().replace(b'name = "t"', b'name = "t\xff"'), bytes(range(256)),
                                  b"\x00" * 64])
def test_non_utf8_and_binary_scenarios(tmp_path, capsys, data):
    assert main(["plan", str(write(tmp_path, data))]) == 2
    err = one_line_error(capsys)
    assert "not UTF-8" in err or "not valid TOML" in err


def test_every_shipped_scenario_is_within_the_limits():
    for path in sorted(RUNS.rglob("*.toml")):
        if "sweeps" not in path.parts:
            load_scenario(path)


def test_malformed_polar_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    import planner.aircraft

    polar = tomllib.loads(planner.aircraft.polar_file("coopsoar-uav").read_text())
    bad = tmp_path / "polar.toml"
    bad.write_text('best_glide_ratio = "x"\n')
    monkeypatch.setattr(planner.aircraft, "polar_file", lambda aircraft: bad)
    assert main(["plan", str(write(tmp_path, GOOD))]) == 2
    assert "polar.toml: best_glide_speed_mps = None" in one_line_error(capsys)
    bad.write_text("[[straight\n")
    assert main(["plan", str(write(tmp_path, GOOD))]) == 2
    assert "not valid TOML" in one_line_error(capsys)
    polar["turn"].reverse()                         # interpolated along its banks, which must then increase
    bad.write_text(tomli_w.dumps(polar))
    assert main(["plan", str(write(tmp_path, GOOD))]) == 2
    assert "polar.toml: turn.bank_deg = [" in one_line_error(capsys)


def test_plan_rejects_an_aircraft_that_cannot_fly(tmp_path, capsys):
    path = write(tmp_path, GOOD.replace('name = "t"', 'name = "t"\naircraft = "no-such-plane"'))
    assert main(["plan", str(path)]) == 2
    assert "no-such-plane" in one_line_error(capsys)


# --- 2: the planner's size guard --------------------------------------------------------------------------
def many_points(n: int, gliders: int = 2) -> str:
    text = '[scenario]\nname = "big"\n[planner]\nglide_ratio = 20.0\n'
    for g in range(gliders):
        text += (f'[[glider]]\nid = "g{g}"\nstart = [0.0, {g * 100.0}]\nheading_deg = 90.0\n'
                 f'goal = [5000.0, {g * 100.0}]\naltitude_m = 1000.0\n')
    for i in range(n):
        text += f'[[interest_point]]\nid = "ip{i}"\nat = [{200.0 + 4600.0 * i / n:.1f}, {(-1) ** i * 300.0}]\n'
    return text


@pytest.mark.parametrize("n, solver", [(22, "dp"), (25, "dp"), (30, "dp"), (16, "blgs"), (14, "exhaustive")])
def test_too_large_problems_are_refused_before_allocating(tmp_path, capsys, n, solver):
    assert main(["plan", str(write(tmp_path, many_points(n))), "--solver", solver, "--vsp-only"]) == 2
    err = one_line_error(capsys)                       # refused before allocating: no MemoryError, no traceback
    assert f"{n} waypoints" in err and "2 gliders" in err and "--solver lns" in err


def test_auto_takes_the_large_mission_solver_where_dp_would_be_refused(tmp_path):
    from planner.vsp import choose

    problem = VspProblem.from_scenario(load_scenario(write(tmp_path, many_points(22))))
    assert choose(problem)[0] == "lns"


def test_size_limit_is_configurable(tmp_path, capsys, monkeypatch):
    problem = VspProblem.from_scenario(load_scenario(write(tmp_path, many_points(12))))
    memory, seconds = check_size(problem, "dp", 1 << 40)
    assert 0 < memory < 1 << 30 and seconds > 0
    with pytest.raises(ProblemTooLarge, match="12 waypoints"):
        check_size(problem, "dp", 1024)
    small = many_points(12).replace("glide_ratio = 20.0", "glide_ratio = 20.0\nmemory_limit_gb = 0.000001")
    assert main(["plan", str(write(tmp_path, small)), "--vsp-only"]) == 2
    assert "memory_limit_gb" in one_line_error(capsys)
    monkeypatch.setenv("COOPSOAR_MEMORY_LIMIT_GB", "0.000001")
    assert main(["plan", str(write(tmp_path, many_points(12))), "--vsp-only"]) == 2
    one_line_error(capsys)
    monkeypatch.setenv("COOPSOAR_MEMORY_LIMIT_GB", "64")
    assert main(["plan", str(write(tmp_path, many_points(12))), "--vsp-only", "-o", str(tmp_path / "p.json")]) == 0


# --- 3: --plan checked against the scenario ---------------------------------------------------------------
@pytest.fixture(scope="module")
def demo_plan(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo-plan") / "plan.json"
    assert main(["plan", str(RUNS / "demo.toml"), "-o", str(out)]) == 0
    return json.loads(out.read_text())


def _swap(d):
    a, b = d["epp"]["gliders"]
    a["id"], b["id"] = b["id"], a["id"]


def _move(d):
    for leg in d["epp"]["gliders"][0]["legs"]:
        leg["preimage"]["p0"][0] += 1e6
        for point in leg["control_points"]:         # both copies of the curve, moved alike
            point[0] += 1e6


def _nan(d):
    d["epp"]["gliders"][0]["legs"][1]["preimage"]["w"][1][0] = float("nan")


PLAN_CASES = {
    "route dropped": (lambda d: d["epp"]["gliders"].pop(1), "epp.gliders"),
    "glider dropped": (lambda d: (d["vsp"]["gliders"].pop(1), d["epp"]["gliders"].pop(1)), "vsp.gliders"),
    "swapped": (_swap, "epp.gliders[0].legs"),
    "moved 1e6 m": (_move, "epp.gliders[0].legs[0].start"),
    "missing key": (lambda d: d["epp"]["gliders"][0]["legs"][0].pop("to"), "legs[0].to"),
    "nan control point": (_nan, "preimage.w[1]"),
    "nan cost": (lambda d: d["vsp"]["gliders"][0].__setitem__("cost_m", float("nan")), "cost_m"),
    "stats not a table": (lambda d: d["epp"].__setitem__("stats", 5), "document"),
    "duplicate route": (lambda d: d["epp"]["gliders"].__setitem__(1, d["epp"]["gliders"][0]), "epp.gliders[1].id"),
}


@pytest.mark.parametrize("case", sorted(PLAN_CASES))
def test_fly_plan_is_checked_against_the_scenario(tmp_path, capsys, demo_plan, case):
    mutate, field = PLAN_CASES[case]
    doc = json.loads(json.dumps(demo_plan))
    mutate(doc)
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(doc))
    out = tmp_path / "run"
    assert main(["fly", str(RUNS / "demo.toml"), "--plan", str(plan), "-o", str(out)]) == 2
    assert field in one_line_error(capsys)
    assert not out.exists()                          # checked before the first file is written


@pytest.mark.parametrize("data", [b'{"format_version": 1, "x": "\xff"}', bytes(range(256)), b""])
def test_unreadable_plan_files(tmp_path, capsys, data):
    plan = write(tmp_path, data, "plan.json")
    assert main(["fly", str(RUNS / "demo.toml"), "--plan", str(plan), "-o", str(tmp_path / "run")]) == 2
    assert "plan.json" in one_line_error(capsys)


# --- 4, 5: soar check and soar report on damaged files -------------------------------------------------------
@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    out = tmp_path_factory.mktemp("flown")
    assert main(["fly", str(RUNS / "checks" / "one_thermal.toml"), "-o", str(out)]) == 0
    return out


def copy_run(src: Path, dst: Path) -> Path:
    dst.mkdir(parents=True, exist_ok=True)
    for name in ("plan.json", "summary.json", "tracks.npz", "flight.mcap", "flight.rrd"):
        (dst / name).write_bytes((src / name).read_bytes())
    return dst


def chunk_ends_and_counts(path: Path) -> list[tuple[int, int]]:
    """(end offset, messages) of every chunk of a complete MCAP."""
    data = path.read_bytes()
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    out = []
    for index in summary.chunk_indexes:
        start, length = index.chunk_start_offset, index.chunk_length
        records = StreamReader(io.BytesIO(data[:8] + data[start:start + length])).records
        n = 0
        with contextlib.suppress(Exception):          # the piece ends without a footer
            for record in records:
                n += type(record).__name__ == "Message"
        out.append((start + length, n))
    return out


@pytest.mark.flight
def test_torn_mcap_at_150_random_cuts_never_raises_and_keeps_what_precedes_the_cut(flown, tmp_path):
    whole = flown / "flight.mcap"
    data = whole.read_bytes()
    chunks = chunk_ends_and_counts(whole)
    total = sum(n for _, n in chunks)
    rng = np.random.default_rng(18)
    cuts = sorted(set(rng.integers(0, len(data), 150).tolist()))
    run = copy_run(flown, tmp_path / "torn")
    (run / "flight.rrd").unlink()                     # the MCAP is under test here
    for k, cut in enumerate(cuts):
        (run / "flight.mcap").write_bytes(data[:cut])
        recovered = recover(run / "flight.mcap")
        expected = sum(n for end, n in chunks if end <= cut)
        assert expected <= recovered["messages"] <= total, (cut, expected, recovered["messages"])
        if k % 10 == 0:                                   # the whole command on some of them (it reads twice)
            lines, complete = check_run(run)
            assert not complete and any(line.startswith("flight.mcap: INCOMPLETE") for line in lines)


@pytest.mark.parametrize("damage", ["garbage mcap", "empty mcap", "garbage rrd", "half rrd", "torn summary",
                                    "torn tracks", "torn plan"])
@pytest.mark.flight
def test_check_and_report_never_raise_on_damaged_files(flown, tmp_path, capsys, damage):
    run = copy_run(flown, tmp_path / "run")
    name, how = {"garbage mcap": ("flight.mcap", "garbage"), "empty mcap": ("flight.mcap", "empty"),
                 "garbage rrd": ("flight.rrd", "garbage"), "half rrd": ("flight.rrd", "half"),
                 "torn summary": ("summary.json", "half"), "torn tracks": ("tracks.npz", "half"),
                 "torn plan": ("plan.json", "half")}[damage]
    data = (run / name).read_bytes()
    (run / name).write_bytes({"garbage": bytes(np.random.default_rng(1).integers(0, 256, 5000, dtype=np.uint8)),
                              "empty": b"", "half": data[:len(data) // 2]}[how])
    assert main(["check", str(run)]) == 1
    out = capsys.readouterr().out
    assert re.search(rf"{re.escape(name)}: (INCOMPLETE|DAMAGED)", out), out
    code = main(["report", str(run)])
    assert code in (0, 1) and (run / "report.md").exists() and (run / "report.html").exists()
    assert "Traceback" not in capsys.readouterr().err
    if name in ("flight.mcap", "summary.json", "plan.json"):       # what the report reads
        assert code == 1 and "recovered" in (run / "report.md").read_text()


@pytest.mark.flight
def test_report_of_a_killed_run_says_what_was_recovered(flown, tmp_path, capsys):
    run = copy_run(flown, tmp_path / "killed")
    (run / "summary.json").unlink()
    data = (run / "flight.mcap").read_bytes()
    (run / "flight.mcap").write_bytes(data[:len(data) * 2 // 3])
    assert main(["report", str(run)]) == 1
    text = (run / "report.md").read_text()
    assert "(partial)" in text and "summary.json" in text and "| g1 |" in text
    assert "report_height_g1.png" in text and (run / "report_height_g1.png").exists()


@pytest.mark.flight
def test_report_of_a_diverged_glider_leaves_out_the_non_finite_states(flown, tmp_path, monkeypatch):
    import soar.report

    run = copy_run(flown, tmp_path / "diverged")
    real = soar.report.read_states_checked

    def diverged(path):
        tracks, complete = real(path)
        for key in ("x", "y", "height_m"):
            tracks["g1"][key][-50:] = np.nan
        return tracks, complete

    monkeypatch.setattr(soar.report, "read_states_checked", diverged)
    md, page, problems = soar.report.build_report(run, with_problems=True)
    assert any("non-finite" in p and "diverged" in p for p in problems)
    assert "Verdict" in md.read_text() and "diverged" in md.read_text()


@pytest.mark.flight
def test_report_of_a_nan_route_is_partial(flown, tmp_path, capsys):
    run = copy_run(flown, tmp_path / "nan-route")
    doc = json.loads((run / "plan.json").read_text())
    doc["epp"]["gliders"][0]["legs"][0]["preimage"]["w"][0][0] = float("nan")
    (run / "plan.json").write_text(json.dumps(doc))
    assert main(["report", str(run)]) == 1
    assert "plan.json" in (run / "report.md").read_text()


def test_report_file_names_are_safe_for_any_id():
    from soar.report import safe_name

    assert safe_name("a/b") == "a_b" and safe_name("../x") == "_x" and "/" not in safe_name("/")


# --- 6: signals, the recorders' set-up, re-runs into a finished folder ----------------------------------------
def _start(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "soar", "fly", str(RUNS / "thesis" / "s1.toml"), "-o", str(out),
                             "--rerun", "off", *extra], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _wait_for(path: Path, size: int, process: subprocess.Popen) -> None:
    deadline = time.monotonic() + 120
    while not (path.exists() and path.stat().st_size > size):
        assert process.poll() is None and time.monotonic() < deadline, "flight ended before the signal"
        time.sleep(0.05)


@pytest.mark.flight
@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_ctrl_c_and_sigterm_exit_with_one_line_and_a_closed_mcap(tmp_path, signum, code):
    process = _start(tmp_path)
    _wait_for(tmp_path / "flight.mcap", 300_000, process)
    process.send_signal(signum)
    assert process.wait(timeout=60) == code
    err = process.stderr.read().decode().strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    with open(tmp_path / "flight.mcap", "rb") as f:
        assert make_reader(f, validate_crcs=True).get_summary().statistics.message_count > 1000


@pytest.mark.flight
@pytest.mark.parametrize("stage", ["_metadata", "_scene"])
def test_a_signal_during_the_recorders_set_up_still_closes_the_mcap(tmp_path, monkeypatch, stage):
    from soar.mission import run_mission
    from soar.record.mcap_log import McapRecorder

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(McapRecorder, stage, interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_mission(RUNS / "checks" / "one_thermal.toml", tmp_path, record="mcap")
    with open(tmp_path / "flight.mcap", "rb") as f:
        assert make_reader(f).get_summary() is not None          # footer written: the file is whole


@pytest.mark.flight
def test_a_finished_folder_is_refused_without_overwrite(flown, tmp_path, capsys):
    from soar.mission import LOCK, MANIFEST, RunFolder

    run = copy_run(flown, tmp_path / "done")
    assert main(["fly", str(RUNS / "checks" / "one_thermal.toml"), "-o", str(run)]) == 2
    assert "no manifest lists it" in one_line_error(capsys)          # not recorded as a run's: never written over
    (run / MANIFEST).write_bytes((flown / MANIFEST).read_bytes())
    assert main(["fly", str(RUNS / "checks" / "one_thermal.toml"), "-o", str(run)]) == 2
    assert "--overwrite" in one_line_error(capsys)
    (run / "notes.txt").write_text("mine")
    with RunFolder(run, True, "digest", RUNS / "checks" / "one_thermal.toml"):
        pass                                                          # a run that writes nothing replaces it
    assert sorted(p.name for p in run.iterdir()) == sorted([LOCK, MANIFEST, "notes.txt"])   # the old run gone


RRD_KILL = textwrap.dedent("""
    import os, signal, sys
    from soar.mission import run_mission
    from soar.record.mcap_log import McapRecorder
    record = McapRecorder.record
    def record_then_die(self, glider, r):
        record(self, glider, r)
        if r.t >= float(sys.argv[2]):
            os.kill(os.getpid(), signal.SIGKILL)
    McapRecorder.record = record_then_die
    run_mission(sys.argv[3], sys.argv[1])
""")


@pytest.mark.flight
def test_sigkill_at_half_the_demo_loses_at_most_the_rrd_chunk_interval(tmp_path):
    from soar.record.rerun_log import SAVE_FLUSH_S

    kill_at = 306.0                     # half the demo's flight (the longer glider lands at 612 s)
    process = subprocess.run([sys.executable, "-c", RRD_KILL, str(tmp_path), str(kill_at), str(RUNS / "demo.toml")],
                             capture_output=True, timeout=600)
    assert process.returncode == -signal.SIGKILL
    info = rrd_summary(tmp_path / "flight.rrd")
    assert not info["complete"]
    assert kill_at - SAVE_FLUSH_S - 1.0 <= info["end_s"] <= kill_at + 0.1, info
    lines, complete = check_run(tmp_path)
    assert not complete and any("flight.rrd: INCOMPLETE" in line for line in lines)


# --- 9: batches ---------------------------------------------------------------------------------------------
SWEEP = '[sweep]\nname = "h"\nbase = "{base}"\nsamples = 1\nseed = 1\n'


@pytest.mark.parametrize("old, new, field", [
    ("samples = 1", "samples = 1e9", "sweep.samples"),
    ("seed = 1", "seed = -1", "sweep.seed"),
    ('name = "h"', 'name = "../../x"', "sweep.name"),
    ("seed = 1", "seed = 1\naircraft = [\"../x\"]", "sweep.aircraft[0]"),
    ("seed = 1\n", "seed = 1\nvary = 5\n", "vary"),
])
def test_bad_sweeps_are_one_line_errors(tmp_path, capsys, old, new, field):
    text = SWEEP.format(base=RUNS / "checks" / "one_thermal.toml").replace(old, new)
    assert main(["batch", str(write(tmp_path, text)), "-o", str(tmp_path / "out")]) == 2
    assert field in one_line_error(capsys)
    assert not (tmp_path / "out").exists()


def test_non_utf8_sweep(tmp_path, capsys):
    assert main(["batch", str(write(tmp_path, b"[sweep]\nname = \"\xff\"\n")), "-o", str(tmp_path / "o")]) == 2
    assert "not UTF-8" in one_line_error(capsys)


@pytest.mark.flight
def test_failed_runs_exit_5_and_are_retried_on_the_next_run(tmp_path, capsys):
    from soar.batch import read_results, results_path

    base = tmp_path / "base.toml"
    base.write_text((RUNS / "checks" / "one_thermal.toml").read_text())
    sweep = write(tmp_path, SWEEP.format(base=base) + "[vary]\nstart_height_offset_m = { normal = [-5000.0, 1.0] }\n")
    out = tmp_path / "out"
    assert main(["batch", str(sweep), "-o", str(out), "--workers", "1", "--record", "none"]) == 5
    rows = read_results(results_path(out))
    assert [r["outcome"] for r in rows] == ["error"] and "altitude_m" in rows[0]["error"]
    assert "1/1 runs failed" in capsys.readouterr().err
    sweep.write_text(SWEEP.format(base=base))          # the cause is gone: the same command runs it again
    assert main(["batch", str(sweep), "-o", str(out), "--workers", "1", "--record", "none"]) == 0
    assert [r["outcome"] for r in read_results(results_path(out))] == ["goal"]


POOL_ORPHAN = textwrap.dedent("""
    import time
    from soar.batch import _Pool
    pool = _Pool(1)
    future = pool.submit_raw = pool.executor.submit(time.sleep, 120)
    time.sleep(0.5)
    while not pool.executor._processes:
        time.sleep(0.05)
    print(*pool.executor._processes, flush=True)
    time.sleep(120)
""")


def test_pool_workers_die_with_a_killed_batch():
    parent = subprocess.Popen([sys.executable, "-c", POOL_ORPHAN], stdout=subprocess.PIPE, text=True)
    workers = [int(p) for p in parent.stdout.readline().split()]
    assert workers
    parent.send_signal(signal.SIGKILL)
    parent.wait(timeout=30)
    deadline = time.monotonic() + 20
    while any(_alive(p) for p in workers):
        assert time.monotonic() < deadline, "a pool worker outlived its batch"
        time.sleep(0.1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    status = Path(f"/proc/{pid}/status")
    return not (status.exists() and "\nState:\tZ" in status.read_text())


# --- 10: I/O errors ----------------------------------------------------------------------------------------
def test_io_errors_are_one_line_errors(tmp_path, capsys):
    scenario = write(tmp_path, GOOD)
    a_file = write(tmp_path, "x", "a-file")
    for argv in (["plan", str(scenario), "-o", "/dev/full"],
                 ["plan", str(scenario), "-o", str(a_file / "p.json")],
                 ["fly", str(scenario), "-o", str(a_file / "run")],
                 ["field", str(scenario), "--alt", "100", "--png", str(a_file / "f.png")],
                 ["batch", str(write(tmp_path, SWEEP.format(base=scenario), "sw.toml")), "-o", str(a_file / "b")]):
        assert main(argv) == 2, argv
        err = one_line_error(capsys)
        assert "a-file" in err or "/dev/full" in err, err


def test_scenario_error_messages_stay_one_line_for_odd_keys(tmp_path, capsys):
    path = write(tmp_path, GOOD.replace("[planner]", '[planner]\n"bad\\nkey" = 1'))
    assert main(["plan", str(path)]) == 2
    one_line_error(capsys)
    with pytest.raises(ScenarioError):
        load_scenario(path)


@pytest.mark.flight
def test_a_full_disk_is_one_line_and_its_torn_files_are_readable(tmp_path, capsys):
    disk = tmp_path / "disk"
    disk.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(disk)], capture_output=True)
    if mounted.returncode != 0:
        pytest.skip("cannot mount a small tmpfs here")
    try:
        for extra in (["--rerun", "off"], []):
            run = disk / "run"
            code = main(["fly", str(RUNS / "checks" / "one_thermal.toml"), "-o", str(run), *extra])
            assert code == 2
            err = one_line_error(capsys)
            assert str(run) in err
            assert main(["check", str(run)]) == 1
            assert "flight.mcap: INCOMPLETE" in capsys.readouterr().out
            subprocess.run(["rm", "-rf", str(run)], check=True)
        for _ in range(4):         # Rerun's own file writer stalled on a full disk one run in two (for ever)
            fly = subprocess.run([sys.executable, "-m", "soar", "fly", str(RUNS / "checks" / "one_thermal.toml"),
                                  "-o", str(disk / "run")], capture_output=True, text=True, timeout=300)
            assert fly.returncode == 2 and len(fly.stderr.strip().splitlines()) == 1, fly.stderr
            subprocess.run(["rm", "-rf", str(disk / "run")], check=True)
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)
