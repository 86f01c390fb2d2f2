"""The thermal field at one point, compiled for the flight loop: ``point_updraft(field)`` gives a plain function
``updraft(x, y, z) -> m/s`` equal, bit for bit, to ``field.updraft_at(x, y, z)`` (a test holds it on random points
of every model, with wind and sink).

Why a second form of the same arithmetic: the flight calls the field every 120 Hz step, and there
``ThermalField.updraft_at`` spends most of its time not on Allen's formulas but on Python looking things up —
thermal attributes, numpy scalars (the wind, the shape table, ``searchsorted``), whose arithmetic is several times
slower than a float's. Here every constant is a plain float bound once in a closure, the shape row is found with
``bisect`` (the same rule as ``np.searchsorted``'s left side) and the operations are those of ``updraft_at`` in
the same order, so the results are identical, about 10x faster.
"""
from __future__ import annotations

import math
import weakref
from bisect import bisect_left
from typing import Callable

from planner.air import K_SHAPE, R1R2_SHAPE, SHAPE_BOUNDS, ThermalField

_COMPILED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def point_updraft(field: ThermalField) -> Callable[[float, float, float], float]:
    """The one-point updraft function of a field (built once per field, then cached with it)."""
    compiled = _COMPILED.get(field)
    if compiled is None:
        compiled = _COMPILED[field] = _compile(field)
    return compiled


def _compile(field: ThermalField) -> Callable[[float, float, float], float]:
    wind_x, wind_y = float(field.wind[0]), float(field.wind[1])
    sink = field.sink_mps
    thermals = tuple((float(t.at[0]), float(t.at[1]), float(t.rise_rate_mps), t.model == "gaussian",
                      float(t.strength_mps), float(t.size_m), float(t.top_m)) for t in field.thermals)
    bounds = SHAPE_BOUNDS.tolist()
    rows = tuple(tuple(row) for row in K_SHAPE.tolist())
    last_row = len(R1R2_SHAPE) - 1
    environment_sink = field._environment_sink_at
    third, sixth_pi, pi = 1 / 3, math.pi / 6, math.pi
    hypot, exp, sin = math.hypot, math.exp, math.sin

    def updraft(x: float, y: float, z: float) -> float:
        """The updraft (m/s, positive up) at (x east, y north, z above ground): the nearest drifted thermal's.
        ``max(a, b)`` is written ``b if b > a else a`` (what the builtin does, without its call)."""
        best, nearest = math.inf, None
        for thermal in thermals:
            lean = z / thermal[2]
            r = hypot(x - thermal[0] - lean * wind_x, y - thermal[1] - lean * wind_y)
            if r < best:
                best, nearest = r, thermal
        if nearest is None:
            return -sink
        _, _, _, gaussian, strength, zi, top = nearest
        if gaussian:
            return (strength * exp(-(best / zi) ** 2) if z < top else 0.0) - sink
        return allen(strength, zi, best, z) - sink

    def allen(strength: float, zi: float, r: float, z: float) -> float:
        """``ThermalField._allen_at`` in plain floats."""
        zbar = z / zi
        zbar = 1e-9 if 1e-9 > zbar else zbar
        if zbar >= 1.0:
            return 0.0
        root = zbar ** third
        w_t = strength * root * (1 - 1.1 * zbar)
        w_t = 0.0 if 0.0 > w_t else w_t
        r2 = 0.102 * root * (1 - 0.25 * zbar) * zi
        r2 = r2 if r2 > 10.0 else 10.0
        r1 = (0.0011 * r2 + 0.14 if r2 < 600.0 else 0.8) * r2
        w_c = 3 * w_t * (r2 ** 3 - r2 ** 2 * r1) / (r2 ** 3 - r1 ** 3)
        row = bisect_left(bounds, r1 / r2)
        k1, k2, k3, k4 = rows[last_row if last_row < row else row]
        x = r / r2
        shape = 1.0 / (1.0 + (k1 * abs(x + k3)) ** k2) + k4 * x
        w = (0.0 if 0.0 > shape else shape) * w_c
        if r > r1 and x < 2.0 and 0.5 < zbar <= 0.9:
            ring = 2.5 * (zbar - 0.5) * sixth_pi * sin(pi * x)
            w += (0.0 if 0.0 < ring else ring) * w_t
        if r > r1 and w_c > 0:
            w_e = environment_sink(z)
            w = w * (1 - w_e / w_c) + w_e
        return w

    return updraft
