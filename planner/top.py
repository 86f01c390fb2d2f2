"""Team Orienteering Problem instances (Chao, Golden and Wasil 1996) as coopsoar scenarios.

File format (``TOP_format.txt``): lines ``n N``, ``m M`` and ``tmax T``, then N lines ``x y score``; the first point
is every vehicle's start, the last every vehicle's end, distances are Euclidean and each route is at most T long.

Mapping: the M vehicles become gliders g1..gM sharing that start and goal, with range ``energy_m = T * scale``;
points 2..N-1 become interest points p2..p(N-1) with their scores; coordinates are multiplied by ``scale`` metres
per TOP unit (default 100 m, so the usual 0-100 grid is a 10 km field). Interior points of score 0 can add
nothing to the objective and are left out (a scenario's scores must be positive). There are no thermals. Scaling
both coordinates and T by the same factor leaves every route's feasibility and the optimal score unchanged
(up to float rounding at an exact tie).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from planner.scenario import CEILING_M, COORDINATE_RANGE_M, DEFAULT_GLIDE_RATIO, MIN_SEPARATION_M

DEFAULT_SCALE_M = 100.0


@dataclass(frozen=True)
class TopInstance:
    name: str
    n_vehicles: int
    tmax: float
    points: tuple[tuple[float, float, float], ...]     # (x, y, score), start first and end last
    lines: tuple[int, ...] = ()                          # the file's line of each point
    tmax_line: int = 3


class TopFormatError(ValueError):
    """A file that is not a TOP instance, or one coopsoar cannot plan; the message names the file and the line."""


@dataclass(frozen=True)
class _Line:
    number: int
    words: list[str]


def read_top(path: str | Path) -> TopInstance:
    """A TOP instance, checked line by line: whole counts, a finite positive tmax, finite coordinates and
    scores of at least 0 (a negative score is no prize: it is refused, not dropped)."""
    path = Path(path)
    lines = [_Line(k + 1, text.split()) for k, text in enumerate(path.read_text(encoding="utf-8").splitlines())
             if text.strip()]
    if len(lines) < 3:
        raise TopFormatError(f"{path}: not a TOP instance (needs the lines n, m and tmax)")
    n, m = (int(_header(path, line, key)) for line, key in zip(lines, ("n", "m")))
    tmax = _header(path, lines[2], "tmax")
    if not tmax > 0:
        raise TopFormatError(f"{path}:{lines[2].number}: tmax {tmax:g} must be > 0 (the length of every route)")
    points = tuple(_point(path, line) for line in lines[3:])
    if len(points) != n or n < 2 or m < 1:
        raise TopFormatError(f"{path}: header says n {n}, m {m}; the file has {len(points)} points")
    return TopInstance(path.stem, m, tmax, points, tuple(line.number for line in lines[3:]), lines[2].number)


def _header(path: Path, line: _Line, key: str) -> float:
    if len(line.words) != 2 or line.words[0] != key:
        raise TopFormatError(f"{path}:{line.number}: expected '{key} VALUE', found {' '.join(line.words)!r}")
    value = _finite(path, line, line.words[1], key)
    if key != "tmax" and (value != int(value) or value < 0):
        raise TopFormatError(f"{path}:{line.number}: {key} {line.words[1]} must be a whole number")
    return value


def _finite(path: Path, line: _Line, word: str, what: str) -> float:
    try:
        value = float(word)
    except ValueError:
        raise TopFormatError(f"{path}:{line.number}: {what} {word!r} is not a number") from None
    if not math.isfinite(value):
        raise TopFormatError(f"{path}:{line.number}: {what} {word!r} must be a finite number")
    return value


def _point(path: Path, line: _Line) -> tuple[float, float, float]:
    if len(line.words) != 3:
        raise TopFormatError(f"{path}:{line.number}: expected 'x y score', found {' '.join(line.words)!r}")
    x, y, score = (_finite(path, line, word, what) for word, what in zip(line.words, ("x", "y", "score")))
    if score < 0:
        raise TopFormatError(f"{path}:{line.number}: negative score {score:g} (TOP scores are 0 or more)")
    return x, y, score


DEPOT_CLEARANCE_M = 1.5


def scenario_document(instance: TopInstance, scale: float = DEFAULT_SCALE_M, path: str | Path = "") -> dict:
    """The scenario TOML document (a dict for ``tomli_w`` or ``parse_scenario``) of a TOP instance. What the
    scenario reader would refuse is refused here, naming the TOP file's line (``path``): a range or a point beyond
    the local frame at this scale, two points closer than a leg may be long, a start that is also the end (a
    round trip)."""
    _check_plannable(instance, scale, path)
    (sx, sy, _), (gx, gy, _) = instance.points[0], instance.points[-1]
    gliders = [{"id": f"g{k + 1}", "start": [sx * scale, sy * scale], "heading_deg": 0.0,
                "goal": [gx * scale, gy * scale], "energy_m": instance.tmax * scale}
               for k in range(instance.n_vehicles)]
    depots = [complex(sx, sy) * scale, complex(gx, gy) * scale]
    points = [{"id": f"p{i + 1}", "at": _off_the_depots(complex(x, y) * scale, depots), "score": s}
              for i, (x, y, s) in enumerate(instance.points) if 0 < i < len(instance.points) - 1 and s > 0]
    return {"scenario": {"name": instance.name}, "planner": {"energy_model": "thesis"}, "glider": gliders,
            "interest_point": points}


def _check_plannable(instance: TopInstance, scale: float, path: str | Path) -> None:
    if not (math.isfinite(scale) and scale > 0):
        raise TopFormatError(f"{path}: --scale {scale:g} must be a finite number of metres > 0")
    lines = instance.lines or tuple(range(4, 4 + len(instance.points)))
    energy_high = DEFAULT_GLIDE_RATIO * CEILING_M
    if instance.tmax * scale > energy_high:
        raise TopFormatError(f"{path}:{instance.tmax_line}: tmax {instance.tmax:g} is a range of {instance.tmax * scale:g} m at "
                             f"--scale {scale:g}, beyond the {energy_high:g} m a glider has (give a smaller --scale)")
    for (x, y, _), line in zip(instance.points, lines):
        if max(abs(x), abs(y)) * scale > COORDINATE_RANGE_M:
            raise TopFormatError(f"{path}:{line}: point ({x:g}, {y:g}) is {max(abs(x), abs(y)) * scale:g} m out at "
                                 f"--scale {scale:g}, beyond the local frame's {COORDINATE_RANGE_M:g} m "
                                 "(give a smaller --scale)")
    last = len(instance.points) - 1
    kept = [k for k, (_, _, score) in enumerate(instance.points) if k in (0, last) or score > 0]
    depots = (0, last)
    for i, k in enumerate(kept):
        for j in kept[:i]:
            if k in depots and j not in depots or j in depots and k not in depots:
                continue                            # a point on a depot is moved off it (_off_the_depots)
            (xk, yk, _), (xj, yj, _) = instance.points[k], instance.points[j]
            if math.hypot(xk - xj, yk - yj) * scale < MIN_SEPARATION_M:
                trip = " (a round trip, which coopsoar does not plan)" if (j, k) == depots else ""
                raise TopFormatError(f"{path}:{lines[k]}: the same point as line {lines[j]} at --scale {scale:g}: "
                                     f"a leg between them would be shorter than {MIN_SEPARATION_M:g} m{trip}")


def _off_the_depots(at: complex, depots: list[complex]) -> list[float]:
    """A point on a depot moved DEPOT_CLEARANCE_M east of it: the planner needs every leg at least 1 m long
    (``planner.scenario`` limits), and TOP's scores do not depend on so small a move."""
    if any(abs(at - d) < 1.0 for d in depots):
        at += DEPOT_CLEARANCE_M
    return [at.real, at.imag]


def read_best_known(path: str | Path) -> dict[str, float]:
    """``chao-best-known.txt``: instance name (file stem) -> best-known score."""
    table = {}
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if line.strip():
            name, score = line.split()
            table[Path(name).stem] = float(score)
    return table
