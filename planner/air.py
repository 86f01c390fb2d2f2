"""The air the gliders fly through — the same model for the planner's predictions and for the simulator's
physics. Thermal updraft field: Allen's model (NASA/TM-2006-214382), a Gaussian model (ArduPilot SITL style), drift
with a uniform wind and an environmental sink.

Allen 2006, with zbar = z / zi:
  mean updraft  w_t = w* zbar^(1/3) (1 - 1.1 zbar),  outer radius r2 = max(10, 0.102 zbar^(1/3) (1 - 0.25 zbar) zi)
  r1/r2 = 0.0011 r2 + 0.14 (r2 < 600 m) else 0.8,   peak w_c = 3 w_t (r2^3 - r2^2 r1) / (r2^3 - r1^3)
  shape  1 / (1 + (k1 |r/r2 + k3|)^k2) + k4 r/r2  (k1..k4 from the 7-row table, by r1/r2; negative parts cut)
  downdraft ring  (pi/6) sin(pi r/r2) for r1 < r < 2 r2, scaled by 2.5 (zbar - 0.5) for 0.5 < zbar < 0.9
  environmental sink  w_e = -A_t w_t (1 - s_wd) / (A - A_t), blended outside the core by w (1 - w_e/w_c) + w_e
  and zero above zi. The mean-updraft formula turns negative for zbar > 1/1.1; it is cut to zero there, so an
  Allen thermal tops out at 0.91 zi. The table's fourth column is k4, as in Allen's own MATLAB listing: with it
  the profile falls to zero near r = r2 as the paper's figure shows (the fifth column, some ports' k4, leaves a
  quarter of the peak there).
Each point feels the thermal whose (drifted) centre is nearest, as in Allen's model. A thermal's centre drifts
downwind with height at the wind speed over its core rise rate: centre(z) = at + wind * z / w_rise.

The model is written once over arrays (``allen_profile``, ``ThermalField.updraft``: the planner's predictions,
the report's maps) and once compiled for one point (``point_updraft``: the flight's physics, every step); a
property test holds the two equal on random fields and points.
"""
from __future__ import annotations

import math
import weakref
from bisect import bisect_left
from typing import Callable

import numpy as np

#: Allen 2006 table 1: r1/r2 and (k1, k2, k3, k4) of the bell-shaped profile
R1R2_SHAPE = np.array([0.14, 0.25, 0.36, 0.47, 0.58, 0.69, 0.80])
K_SHAPE = np.array([
    [1.5352, 2.5826, -0.0113, -0.1950],
    [1.5265, 3.6054, -0.0176, -0.1265],
    [1.4866, 4.8356, -0.0320, -0.0818],
    [1.2042, 7.7904, 0.0848, -0.0445],
    [0.8816, 13.9720, 0.3404, -0.0216],
    [0.7067, 23.9940, 0.5689, -0.0099],
    [0.6189, 42.7965, 0.7157, -0.0033],
])
SHAPE_BOUNDS = 0.5 * (R1R2_SHAPE[1:] + R1R2_SHAPE[:-1])     # r1/r2 at which the next table row applies


def allen_scales(z: np.ndarray, w_star: float, zi: float):
    """Height scaling of Allen's model: (below zi, mean updraft w_t, mean radius rbar, downdraft scale s_wd)."""
    zbar = np.clip(np.asarray(z, dtype=float) / zi, 1e-9, None)
    below = zbar < 1.0
    zc = np.where(below, zbar, 0.5)
    w_t = np.where(below, np.maximum(w_star * zc ** (1 / 3) * (1 - 1.1 * zc), 0.0), 0.0)
    rbar = 0.102 * zc ** (1 / 3) * (1 - 0.25 * zc) * zi
    s_wd = np.where((zc > 0.5) & (zc <= 0.9) & below, 2.5 * (zc - 0.5), 0.0)
    return below, w_t, rbar, s_wd


def allen_profile(r: np.ndarray, z: np.ndarray, w_star: float, zi: float):
    """Allen's updraft (without environmental sink) at distance r from the centre and height z.

    Returns (w, w_c, w_t, r2, s_wd) as arrays: the updraft, its peak, the mean updraft, the outer radius and the
    downdraft scale (all zero above zi)."""
    below, w_t, rbar, s_wd = allen_scales(z, w_star, zi)
    r2 = np.maximum(10.0, rbar)
    r1 = inner_radius(r2)
    w_c = 3 * w_t * (r2 ** 3 - r2 ** 2 * r1) / (r2 ** 3 - r1 ** 3)
    row = np.clip(np.searchsorted(SHAPE_BOUNDS, r1 / r2), 0, len(R1R2_SHAPE) - 1)
    k1, k2, k3, k4 = K_SHAPE[row].T
    x = r / r2
    shape = np.maximum(1.0 / (1.0 + (k1 * np.abs(x + k3)) ** k2) + k4 * x, 0.0)
    ring = np.where((r > r1) & (x < 2.0), (math.pi / 6) * np.sin(math.pi * x), 0.0)
    downdraft = np.minimum(s_wd * ring, 0.0)
    w = np.where(below, shape * w_c + downdraft * w_t, 0.0)
    return w, w_c, w_t, r2, s_wd


def inner_radius(r2: np.ndarray) -> np.ndarray:
    """r1 of Allen's rotated trapezoid: r1/r2 = 0.0011 r2 + 0.14 below r2 = 600 m, else 0.8."""
    return np.where(r2 < 600.0, 0.0011 * r2 + 0.14, 0.8) * r2


def column_centre(foot: complex, wind: complex, height_m: float, rise_rate_mps: float) -> complex:
    """Where a thermal's column is at a height (x + iy): its foot carried downwind by the wind while its air rises
    to that height, foot + wind * height / rise rate. The one place of the drift for scalar code (the field's
    vectorised and compiled forms write it out)."""
    return foot + wind * (height_m / rise_rate_mps)


def column_foot(centre: complex, wind: complex, height_m: float, rise_rate_mps: float) -> complex:
    """The foot of a column whose centre is seen at ``centre``, ``height_m`` up (``column_centre`` inverted)."""
    return centre - wind * (height_m / rise_rate_mps)


def gaussian_profile(r: np.ndarray, z: np.ndarray, peak: float, radius: float, top: float) -> np.ndarray:
    return np.where(z < top, peak * np.exp(-(r / radius) ** 2), 0.0)


class ThermalField:
    """Several thermals (``planner.scenario.Thermal``: place and updraft model), an optional uniform wind
    (thermals drift downwind with height) and environmental sink. The field knows the scenario's types by their
    attributes only: ``planner.scenario`` checks a scenario's air with it.

    ``updraft(x, y, z)`` is vectorised over numpy arrays (metres, local x east / y north, z above ground) and gives
    m/s, positive up."""

    def __init__(self, thermals: list, wind_mps: tuple[float, float] = (0.0, 0.0),
                 sink_mps: float = 0.0, area_m2: float | None = None):
        self.thermals = list(thermals)
        self.wind = np.array(wind_mps, dtype=float)
        self.wind_xy = complex(*wind_mps)
        self.sink_mps = float(sink_mps)
        self.area_m2 = area_m2
        self._index = {t.id: k for k, t in enumerate(self.thermals)}
        self._tabulate_environment_sink()

    @classmethod
    def of(cls, scenario) -> "ThermalField":
        """The field of a scenario's forecast thermals and environment (what the planner sees)."""
        env = scenario.environment
        return cls(list(scenario.thermals), env.wind_mps, env.sink_mps, env.area_m2)

    @classmethod
    def actual(cls, scenario) -> "ThermalField":
        """The field of the air the flight meets (``Scenario.actual_air``): the physics' field, never the
        planner's or the autopilot's."""
        air = scenario.actual_air
        env = air.environment
        return cls(list(air.thermals), env.wind_mps, env.sink_mps, env.area_m2)

    def has(self, thermal_id: str) -> bool:
        return thermal_id in self._index

    # --- geometry ------------------------------------------------------------------------------------
    def centre(self, thermal_id: str, z) -> np.ndarray:
        """Drifted centre (x, y) of a thermal at height z (vectorised over z: shape (..., 2))."""
        t = self.thermals[self._index[thermal_id]]
        z = np.asarray(z, dtype=float)
        return np.asarray(t.at) + (z / t.rise_rate_mps)[..., None] * self.wind

    def centre_at(self, thermal_id: str, z: float) -> complex:
        """``centre`` for one height, as a complex x + iy (the flight loop's fast path)."""
        t = self.thermals[self._index[thermal_id]]
        return column_centre(complex(*t.at), self.wind_xy, z, t.rise_rate_mps)

    # --- updraft -------------------------------------------------------------------------------------
    def updraft(self, x, y, z) -> np.ndarray:
        x, y, z = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(z, float))
        if not self.thermals:
            return np.full(x.shape, -self.sink_mps)
        distances = np.stack([np.hypot(x - c[..., 0], y - c[..., 1])
                              for c in (self.centre(t.id, z) for t in self.thermals)])
        nearest = np.argmin(distances, axis=0)
        r = np.take_along_axis(distances, nearest[None], axis=0)[0]
        w = np.zeros(x.shape)
        for k, t in enumerate(self.thermals):
            mine = nearest == k
            if mine.any():
                w[mine] = self._one(t, r[mine], z[mine])
        return w - self.sink_mps

    def _one(self, t, r: np.ndarray, z: np.ndarray) -> np.ndarray:
        if t.model == "gaussian":
            return gaussian_profile(r, z, t.strength_mps, t.size_m, t.top_m)
        w, w_c, _, r2, _ = allen_profile(r, z, t.strength_mps, t.size_m)
        w_e = self.allen_environment_sink(z)
        outside = r > inner_radius(r2)
        safe = np.where(w_c > 0, w_c, 1.0)
        return np.where(outside & (w_c > 0), w * (1 - w_e / safe) + w_e, w)

    def allen_environment_sink(self, z) -> np.ndarray:
        """Allen's environmental sink at height z (m/s, <= 0): the mass the Allen updrafts lift comes down
        uniformly over the rest of the field's area. Tabulated every metre of height at construction and
        interpolated, so that the fast one-point path costs no numpy call."""
        return np.interp(np.asarray(z, dtype=float), self._sink_heights, self._sink_values)

    def _tabulate_environment_sink(self) -> None:
        allen = [t for t in self.thermals if t.model == "allen"]
        top = max((t.size_m for t in allen), default=0.0)
        z = np.arange(0.0, top + 2.0, 1.0)
        lifted, covered = np.zeros(z.shape), np.zeros(z.shape)
        for t in allen if self.area_m2 else ():
            below, w_t, rbar, s_wd = allen_scales(z, t.strength_mps, t.size_m)
            area = math.pi * rbar ** 2
            lifted += area * w_t * (1 - s_wd)
            covered += np.where(below, area, 0.0)
        sink = np.minimum(-lifted / np.maximum((self.area_m2 or 1.0) - covered, 1.0), 0.0)
        self._sink_heights, self._sink_values = z, sink
        self._sink_list = sink.tolist()

    def _environment_sink_at(self, z: float) -> float:
        """``allen_environment_sink`` for one height, by the same linear interpolation in plain floats."""
        table = self._sink_list
        if z <= 0.0:
            return table[0]
        i = int(z)
        if i + 1 >= len(table):
            return table[-1]
        return table[i] + (z - i) * (table[i + 1] - table[i])

    # --- one point, fast -----------------------------------------------------------------------------
    def updraft_at(self, x: float, y: float, z: float) -> float:
        """``updraft`` at one point, by the field's compiled one-point form (``point_updraft``)."""
        return point_updraft(self)(x, y, z)


_COMPILED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def point_updraft(field: ThermalField) -> Callable[[float, float, float], float]:
    """The field at one point as a plain function ``updraft(x, y, z) -> m/s``, built once per field and cached
    with it. The flight calls it every 120 Hz step, where numpy's per-call overhead would cost more than JSBSim
    itself and looking up thermal attributes and numpy scalars more than Allen's formulas: here every constant is
    a plain float bound once in a closure, and the shape row is found with ``bisect`` (the rule of
    ``np.searchsorted``'s left side). A property test holds it to the vectorised ``updraft`` on random fields."""
    compiled = _COMPILED.get(field)
    if compiled is None:
        compiled = _COMPILED[field] = _compile_point_field(field)
    return compiled


def _compile_point_field(field: ThermalField) -> Callable[[float, float, float], float]:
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
        """``allen_profile`` with the environmental sink blended in outside the core (``ThermalField._one``), at
        one point in plain floats."""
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
