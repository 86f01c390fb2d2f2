"""The first `soar plan` that runs the anytime solver compiles its numba kernel (about a minute): it says so on one
line of stderr, and the next run, which loads the kernel from numba's disk cache, says nothing."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

DEMO = Path(__file__).resolve().parent.parent / "runs" / "demo.toml"
MESSAGE = "compiling the LNS kernel (first use, about a minute; cached afterwards)"


@pytest.mark.slow
def test_the_first_compile_says_so_on_one_line_and_the_cached_kernel_says_nothing(tmp_path):
    env = os.environ | {"NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    command = [sys.executable, "-m", "soar", "plan", str(DEMO), "--solver", "lns", "--iterations", "1", "--vsp-only"]
    first, second = (subprocess.run(command + ["-o", str(tmp_path / f"{name}.json")], env=env, capture_output=True,
                                    text=True, timeout=600) for name in ("cold", "warm"))
    assert first.returncode == 0 and second.returncode == 0, first.stderr + second.stderr
    assert first.stderr.splitlines() == [MESSAGE]
    assert second.stderr == ""
    assert any((tmp_path / "numba").rglob("*.nbi"))                 # the kernel's index, where numba was told
