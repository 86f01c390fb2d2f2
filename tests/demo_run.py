"""Real runs for the format and browser tests, each made once per test session (a flight takes ~20 s).

The fly, plan and batch steps are the command lines below (``python -m soar``), as a user would run them.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

RUNS = Path(__file__).resolve().parent.parent / "runs"
FLY = [sys.executable, "-m", "soar", "fly"]
PLAN = [sys.executable, "-m", "soar", "plan"]
BATCH = [sys.executable, "-m", "soar", "batch"]
_made: dict[str, Path] = {}


def _run(command: list[str]) -> None:
    done = subprocess.run(command, check=False, capture_output=True, text=True, cwd=RUNS.parent)
    assert done.returncode == 0, f"{' '.join(command)} exited {done.returncode}:\n{done.stdout}\n{done.stderr}"


def _once(key: str, tmp_path_factory, command) -> Path:
    if key not in _made:
        out = tmp_path_factory.mktemp(key)
        _run(command(out))
        _made[key] = out
    return _made[key]


def flown_demo(tmp_path_factory) -> Path:
    """The folder of ``fly runs/demo.toml`` (plan.json, tracks.npz, report.html, ...)."""
    return _once("demo-flight", tmp_path_factory,
                 lambda out: FLY + [str(RUNS / "demo.toml"), "-o", str(out), "--rerun", "off"])


def planned_demo(tmp_path_factory) -> Path:
    """plan.json of ``plan runs/demo.toml``."""
    folder = _once("demo-plan", tmp_path_factory,
                   lambda out: PLAN + [str(RUNS / "demo.toml"), "-o", str(out / "plan.json")])
    return folder / "plan.json"


def smoke_batch(tmp_path_factory) -> Path:
    """The folder of ``batch runs/sweeps/ci-smoke.toml`` on one worker (results, batch-report.html)."""
    return _once("smoke-batch", tmp_path_factory,
                 lambda out: BATCH + [str(RUNS / "sweeps" / "ci-smoke.toml"), "-o", str(out), "--workers", "1"])

