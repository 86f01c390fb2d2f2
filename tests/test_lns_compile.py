"""The first `soar plan` that runs the anytime solver compiles its numba kernel (about a minute): it says so on one
line of stderr, and the next run, which loads the kernel from numba's disk cache, says nothing and compiles nothing,
whatever its number of gliders."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

RUNS = Path(__file__).resolve().parent.parent / "runs"
MESSAGE = "compiling the LNS kernel (first use, about a minute; cached afterwards)"


@pytest.mark.slow
def test_the_first_compile_says_so_on_one_line_and_the_cached_kernel_serves_any_team(tmp_path):
    cache = tmp_path / "numba"
    env = os.environ | {"NUMBA_CACHE_DIR": str(cache)}
    runs = [subprocess.run([sys.executable, "-m", "soar", "plan", str(RUNS / scenario), "--solver", "lns", "--iterations",
                            "1", "--vsp-only", "-o", str(tmp_path / f"{n}.json")], env=env, capture_output=True, text=True,
                           timeout=600) for n, scenario in enumerate(("demo.toml", "checks/one_thermal.toml"))]
    assert all(run.returncode == 0 for run in runs), [run.stderr for run in runs]
    assert runs[0].stderr.splitlines() == [MESSAGE]                 # two gliders, a cold cache
    assert runs[1].stderr == ""                                     # one glider, the kernel loaded
    assert len(list(cache.rglob("_lns_kernel.iterate-*.nbc"))) == 1    # one build: the same signature for both
