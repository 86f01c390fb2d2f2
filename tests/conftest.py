"""Test configuration: hypothesis runs derandomised so that CI is reproducible, run to run; numba's cache in one
folder for every process a test run starts; s1's reference flight flown once per test run, shared by the tests
that read it, across the xdist workers."""
from __future__ import annotations

import math
import os
from pathlib import Path

import pytest
from filelock import FileLock
from hypothesis import settings

ROOT = Path(__file__).resolve().parent.parent

# Read by numba when it is first imported (after this file): the xdist workers and the subprocesses of a test run
# all find the LNS kernel that one of them compiled.
os.environ.setdefault("NUMBA_CACHE_DIR", str(ROOT / ".pytest_cache" / "numba"))

settings.register_profile("coopsoar", derandomize=True, print_blob=True)
settings.load_profile("coopsoar")


def pytest_addoption(parser, pluginmanager):
    """Under `-p no:xdist` the `-n auto --dist loadfile` of addopts mean one process: accept and ignore them."""
    if not pluginmanager.has_plugin("xdist"):
        group = parser.getgroup("xdist")        # _addoption: a one-letter option, as xdist itself declares -n
        group._addoption("-n", "--numprocesses", dest="numprocesses", default=None, help="ignored without xdist")
        group.addoption("--dist", dest="dist", default="no", help="ignored without xdist")


def _shared_folder(tmp_path_factory) -> Path:
    """The base temporary folder of this test run: the one the xdist workers share, or the run's own."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@pytest.fixture(scope="session")
def s1_run(tmp_path_factory) -> Path:
    """The folder of `soar fly runs/thesis/s1.toml` (the reference flight, with its default recordings), flown
    once per test run: the first worker to ask flies it under a file lock, the others find it done. Tests read
    it; a test that changes files copies it first."""
    out = _shared_folder(tmp_path_factory) / "s1-reference"
    done = out.with_suffix(".exit")
    with FileLock(out.with_suffix(".lock")):
        if not done.exists():
            from soar.cli import main

            done.write_text(str(main(["fly", str(ROOT / "runs" / "thesis" / "s1.toml"), "-o", str(out)])))
    assert done.read_text() == "0", f"soar fly s1.toml exited {done.read_text()}"
    return out


@pytest.fixture(scope="session")
def lns_kernel():
    """The LNS kernel compiled (or loaded from NUMBA_CACHE_DIR), one process at a time: on a fresh checkout the
    first worker compiles it and the others load what it cached, instead of each compiling it alongside."""
    from planner.scenario import load_scenario
    from planner.vsp import lns
    from planner.vsp.problem import VspProblem

    cache = Path(os.environ["NUMBA_CACHE_DIR"])
    cache.mkdir(parents=True, exist_ok=True)
    with FileLock(cache / "lns_kernel.lock"):
        lns.solve(VspProblem.from_scenario(load_scenario(ROOT / "runs" / "demo.toml")), iterations=1,
                  time_limit=math.inf)
