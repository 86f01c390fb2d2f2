"""The flight benchmark on a scenario of the user's own: a bad file or a mission that cannot be flown gets the
CLI's one-line error and exit code, not a traceback (a reviewer runs ``bench/flight.py`` on scenarios we have not
seen)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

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
