"""Following a planned route: the nearest point of a glider's PH chain (``planner.routes.GliderRoute``) to the
aircraft, found by Newton's method on the polynomial, with arc length along the whole route.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from planner import GliderRoute, PHQuintic
from planner.ph import bernstein


class Projection(NamedTuple):
    """Nearest point of the route: leg index, curve parameter, arc length s along the route, the point, unit
    tangent (complex), curvature, and the signed cross-track error (positive: aircraft left of the path). A named
    tuple: one is built at every guidance step, and a frozen dataclass costs several times more to build."""

    leg: int
    t: float
    s: float
    point: complex
    tangent: complex
    curvature: float
    cross_track: float


MAX_NEWTON_STEP = 0.05


class RouteTracker:
    """The projection of the aircraft onto one glider's route (``project``), warm-started from the last one."""

    def __init__(self, route: GliderRoute):
        self.route = route
        self.legs = route.legs
        self.s_start = route.leg_starts()
        self.length = route.arc_length_m
        self._coeffs = [self._polynomials(leg.curve) for leg in self.legs]
        self._last: tuple = (-1, math.nan, None)      # (leg, t, (r, r', r'') there) of the last projection

    @staticmethod
    def _polynomials(curve: PHQuintic):
        """Power-basis coefficients (highest first, plain Python numbers, each list padded with leading zeros to
        six for ``_horner``) of r(t), r'(t), r''(t) and of the arc length s(t): the projection runs every control
        step, where numpy's per-call cost would dominate. Converted exactly from the Bezier forms
        (``bernstein.power_coefficients``): a least-squares fit (``np.polyfit``) goes through LAPACK, whose result
        depends on the BLAS kernel of the CPU."""
        r = np.array(bernstein.power_coefficients(curve.control_points().tolist()))
        s = bernstein.power_coefficients(curve.arc_length_coefficients().tolist())
        return (r.tolist(), [0.0] + np.polyder(r).tolist(), [0.0, 0.0] + np.polyder(r, 2).tolist(), s)

    def project(self, p: complex, leg: int, t: float, cold: bool = False) -> Projection:
        """Nearest point to p, searching this leg from t (warm start) and moving on to the next leg when the
        foot of the perpendicular runs past the leg's end (progress never goes back a leg). ``cold``: first
        sample the rest of the leg for the nearest point (a far warm start can mislead Newton)."""
        while True:
            if cold:
                t = self._coarse(p, leg, t)
            last_leg, last_t, known = self._last
            t, known = self._newton(p, leg, t, known if (leg, t) == (last_leg, last_t) and not cold else None)
            if t >= 1.0 and leg + 1 < len(self.legs):
                leg, t = leg + 1, 0.0
                continue
            break
        return self._projection(p, leg, t, known)

    def _coarse(self, p: complex, leg: int, t: float) -> float:
        grid = np.linspace(t, 1.0, 129)
        return float(grid[np.argmin(np.abs(np.polyval(self._coeffs[leg][0], grid) - p))])

    def _newton(self, p: complex, leg: int, t: float, known: tuple | None = None) -> tuple[float, tuple | None]:
        """Newton on d/dt |r(t) - p|^2 / 2 = 0, steps limited to MAX_NEWTON_STEP and kept only while they bring
        the curve closer (far from the path the objective is not convex). ``known``: r(t), r'(t), r''(t) at the
        start, when the last projection ended there (the usual warm start: they are not evaluated again).
        Returns t and, when the last iteration evaluated them there (the usual ending), r(t), r'(t), r''(t),
        which the projection reuses."""
        r, d1, d2, _ = self._coeffs[leg]
        q, v, a = known or (_horner(r, t), None, None)
        for _ in range(8):
            if v is None:
                v, a = _horner(d1, t), _horner(d2, t)
            f = ((q - p) * v.conjugate()).real
            df = abs(v) ** 2 + ((q - p) * a.conjugate()).real
            step = f / df if df > 0 else f / (abs(v) ** 2 + 1e-12)
            step = -MAX_NEWTON_STEP if -MAX_NEWTON_STEP > step else step      # min(max(...)) written out
            step = MAX_NEWTON_STEP if MAX_NEWTON_STEP < step else step
            if abs(step) < 1e-9:
                return t, (q, v, a)
            t_new = t - step
            t_new = 0.0 if 0.0 > t_new else t_new
            t_new = 1.0 if 1.0 < t_new else t_new
            q_new = _horner(r, t_new)
            if abs(q_new - p) > abs(q - p) + 1e-9:
                return t, (q, v, a)
            if abs(t_new - t) < 1e-10:
                return t_new, None
            t, q, v = t_new, q_new, None
        return t, None

    def _projection(self, p: complex, leg: int, t: float, known: tuple | None = None) -> Projection:
        r, d1, d2, s = self._coeffs[leg]
        point, velocity, acceleration = known = known or (_horner(r, t), _horner(d1, t), _horner(d2, t))
        self._last = (leg, t, known)
        speed = abs(velocity)
        tangent = velocity / speed
        cross = (tangent.conjugate() * (p - point)).imag              # positive: p lies to the left
        curvature = (velocity.conjugate() * acceleration).imag / speed ** 3
        return Projection(leg, t, self.s_start[leg] + _horner(s, t).real, point, tangent, curvature, cross)


def _horner(coefficients: list, t: float):
    """The polynomial of six coefficients (highest first) at t, unrolled (the projection's inner loop)."""
    c0, c1, c2, c3, c4, c5 = coefficients
    return ((((c0 * t + c1) * t + c2) * t + c3) * t + c4) * t + c5
