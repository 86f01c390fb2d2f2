"""The planner's size guard: before a solver allocates anything, estimate its memory and time and refuse a
problem beyond the limits with one line (the CLI turns :class:`ProblemTooLarge` into exit status 2).

The exact solvers grow exponentially with the number of waypoints n (interest points and thermals):
* ``dp`` keeps a (2^n, n) float table per glider, and each layer of equal set size k builds a (C(n, k), n, n)
  array: ~n^2 2^n / sqrt(n) floats at the middle layer. Combining gliders costs 3^n per middle glider
  (``planner.vsp.dp.estimate``). ``auto`` takes ``dp`` only while that is small, else the anytime ``lns``.
* ``blgs`` / ``blgs-lpa`` search assignment vectors, at worst (v + 1)^n upper-level nodes, and memoise one
  lower-level result per (glider, set): v 2^n; ``blgs-lpa`` carries an n x n graph per glider per node.
* ``exhaustive`` enumerates every assignment ((v + 1)^n) and every order (~e n! per glider).
The estimates are upper bounds of the dominant terms (the solvers prune, so many problems finish far sooner).

Limits: memory 2 GiB by default, ``[planner] memory_limit_gb`` in the scenario, else the environment variable
``COOPSOAR_MEMORY_LIMIT_GB``; time 1 h by default, ``COOPSOAR_TIME_LIMIT_S``.
"""
from __future__ import annotations

import math
import os

from planner.vsp.problem import ProblemTooLarge, VspProblem

DEFAULT_MEMORY_LIMIT_GB = 2.0
DEFAULT_TIME_LIMIT_S = 3600.0
MEMORY_ENV = "COOPSOAR_MEMORY_LIMIT_GB"
TIME_ENV = "COOPSOAR_TIME_LIMIT_S"
SECONDS_PER_OP = 1e-8          # one numpy element operation, measured on the CI machine (2 cores, under load)
SECONDS_PER_NODE = 2e-5        # one search node of blgs / exhaustive, in Python
GIB = 1 << 30


def memory_limit_bytes(scenario=None) -> int:
    """The memory limit: the scenario's ``[planner] memory_limit_gb``, else COOPSOAR_MEMORY_LIMIT_GB, else 2 GiB."""
    gb = getattr(getattr(scenario, "planner", None), "memory_limit_gb", None)
    if gb is None:
        gb = _env_number(MEMORY_ENV, DEFAULT_MEMORY_LIMIT_GB)
    return int(gb * GIB)


def time_limit_s() -> float:
    return _env_number(TIME_ENV, DEFAULT_TIME_LIMIT_S)


def _env_number(name: str, default: float) -> float:
    text = os.environ.get(name)
    if text is None or not text.strip():
        return default
    try:
        value = float(text)
    except ValueError:
        raise ProblemTooLarge(f"environment {name} = {text!r}: must be a number") from None
    if not math.isfinite(value) or value <= 0:
        raise ProblemTooLarge(f"environment {name} = {text!r}: must be a finite number > 0")
    return value


def estimate(problem: VspProblem, solver: str) -> tuple[float, float]:
    """(bytes, seconds) the solver may need on this problem, at worst. ``auto`` takes ``dp`` only while dp's
    estimate is small and ``lns`` otherwise, whose arrays grow as n^2: neither is ever refused."""
    from planner.vsp import dp

    n, v = problem.n_wp, problem.n_v
    if solver == "dp":
        return dp.estimate(problem)
    if solver in ("auto", "lns"):
        return 8.0 * (v + 4) * (n + 2) ** 2, 0.0
    nodes = float(v + 1) ** n
    memo = v * 2.0 ** n
    if solver in ("blgs", "blgs-lpa"):
        per_node = 100.0 + 8 * n + (8.0 * v * n * n if solver == "blgs-lpa" else 0.0)
        return nodes * per_node + memo * (300.0 + 8 * n), SECONDS_PER_NODE * (nodes + memo * n)
    orders = v * math.e * math.factorial(n)
    return memo * (250.0 + 8 * n), SECONDS_PER_NODE * (nodes + orders) / 10.0


def _size(value: float) -> str:
    for unit, scale in (("TiB", GIB * 1024.0), ("GiB", GIB), ("MiB", 1 << 20)):
        if value >= scale:
            return f"{value / scale:.3g} {unit}"
    return f"{value / 1024:.3g} KiB"


def _duration(seconds: float) -> str:
    for unit, scale in (("years", 3.15e7), ("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds:.2g} s"


def check_size(problem: VspProblem, solver: str, limit_bytes: int | None = None,
               limit_s: float | None = None) -> tuple[float, float]:
    """Raise ProblemTooLarge when the solver's estimated memory or time is beyond the limits; else return
    the estimate (bytes, seconds)."""
    limit_bytes = memory_limit_bytes() if limit_bytes is None else limit_bytes
    limit_s = time_limit_s() if limit_s is None else limit_s
    memory, seconds = estimate(problem, solver)
    if memory > limit_bytes or seconds > limit_s:
        what = (f"memory {_size(memory)} over the limit of {_size(limit_bytes)} ([planner] memory_limit_gb or "
                f"{MEMORY_ENV})" if memory > limit_bytes else
                f"time {_duration(seconds)} over the limit of {_duration(limit_s)} ({TIME_ENV})")
        raise ProblemTooLarge(
            f"problem too large for --solver {solver}: {problem.n_wp} waypoints ({problem.n_ip} interest points), "
            f"{problem.n_v} gliders need an estimated {_size(memory)} and {_duration(seconds)}: {what}; "
            "use --solver lns (large missions), or fewer waypoints")
    return memory, seconds
