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

from dataclasses import dataclass
from pathlib import Path

DEFAULT_SCALE_M = 100.0


@dataclass(frozen=True)
class TopInstance:
    name: str
    n_vehicles: int
    tmax: float
    points: tuple[tuple[float, float, float], ...]     # (x, y, score), start first and end last


class TopFormatError(ValueError):
    """A file that is not a TOP instance; the message names the file and the line."""


def read_top(path: str | Path) -> TopInstance:
    path = Path(path)
    lines = [line.split() for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]
    try:
        header = {key: value for key, value in (line[:2] for line in lines[:3])}
        n, m, tmax = int(header["n"]), int(header["m"]), float(header["tmax"])
        points = tuple((float(x), float(y), float(s)) for x, y, s in lines[3:])
    except (KeyError, ValueError) as exc:
        raise TopFormatError(f"{path}: not a TOP instance ({exc})") from None
    if len(points) != n or n < 2 or m < 1:
        raise TopFormatError(f"{path}: header says n {n}, m {m}; the file has {len(points)} points")
    return TopInstance(path.stem, m, tmax, points)


DEPOT_CLEARANCE_M = 1.5


def scenario_document(instance: TopInstance, scale: float = DEFAULT_SCALE_M) -> dict:
    """The scenario TOML document (a dict for ``tomli_w`` or ``parse_scenario``) of a TOP instance."""
    (sx, sy, _), (gx, gy, _) = instance.points[0], instance.points[-1]
    gliders = [{"id": f"g{k + 1}", "start": [sx * scale, sy * scale], "heading_deg": 0.0,
                "goal": [gx * scale, gy * scale], "energy_m": instance.tmax * scale}
               for k in range(instance.n_vehicles)]
    depots = [complex(sx, sy) * scale, complex(gx, gy) * scale]
    points = [{"id": f"p{i + 1}", "at": _off_the_depots(complex(x, y) * scale, depots), "score": s}
              for i, (x, y, s) in enumerate(instance.points) if 0 < i < len(instance.points) - 1 and s > 0]
    return {"scenario": {"name": instance.name}, "planner": {"energy_model": "thesis"}, "glider": gliders,
            "interest_point": points}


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
