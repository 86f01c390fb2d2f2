"""Planar Pythagorean-hodograph quintics in Farouki's complex preimage form (CALGO 952 notation).

A PH quintic is fixed by its start point p0 and the Bernstein coefficients w0, w1, w2 of the quadratic preimage
w(t): the hodograph is r'(t) = w(t)^2 (thesis eq. 3.3.7 with w = u + i v), so the parametric speed
sigma(t) = |w(t)|^2 is a polynomial and the arc length has a closed form — the reason the thesis uses them.
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np

from planner.ph import bernstein


@dataclass(frozen=True)
class PHQuintic:
    p0: complex
    w0: complex
    w1: complex
    w2: complex

    @classmethod
    def from_control_points(cls, points) -> "PHQuintic":
        """Recover (p0, w0, w1, w2) from the six control points of a PH quintic (as stored in plan.json):
        5 (p1 - p0) = w0^2, 5 (p2 - p1) = w0 w1, 5 (p4 - p3) = w1 w2."""
        p = [complex(*q) if not isinstance(q, complex) else q for q in points]
        w0 = cmath.sqrt(5 * (p[1] - p[0]))
        w1 = 5 * (p[2] - p[1]) / w0
        w2 = 5 * (p[4] - p[3]) / w1 if abs(w1) > 1e-12 else cmath.sqrt(5 * (p[5] - p[4]))
        return cls(p[0], w0, w1, w2)

    @property
    def w(self) -> np.ndarray:
        return np.array([self.w0, self.w1, self.w2], dtype=complex)

    def control_points(self) -> np.ndarray:
        """p0..p5 of the Bezier form (Farouki 2008, eq. 17.6)."""
        w0, w1, w2 = self.w0, self.w1, self.w2
        p = [complex(self.p0)]
        for step in (w0 * w0 / 5, w0 * w1 / 5, (2 * w1 * w1 + w0 * w2) / 15, w1 * w2 / 5, w2 * w2 / 5):
            p.append(p[-1] + step)
        return np.array(p)

    # --- speed and length --------------------------------------------------------------------------------
    def sigma_coefficients(self) -> np.ndarray:
        """Bernstein coefficients (degree 4) of the parametric speed sigma(t) = |w(t)|^2."""
        w0, w1, w2 = self.w0, self.w1, self.w2
        re = lambda z: z.real  # noqa: E731
        return np.array([abs(w0) ** 2, re(w0 * w1.conjugate()), (2 * abs(w1) ** 2 + re(w0 * w2.conjugate())) / 3,
                         re(w1 * w2.conjugate()), abs(w2) ** 2])

    def sigma(self, t) -> np.ndarray:
        return bernstein.evaluate(self.sigma_coefficients(), t)

    def arc_length(self) -> float:
        """Total arc length in closed form: the sum of sigma's Bernstein coefficients over 5."""
        return float(self.sigma_coefficients().sum() / 5.0)

    def arc_length_coefficients(self) -> np.ndarray:
        """Bernstein coefficients (degree 5) of s(t) = integral of sigma from 0 to t."""
        return np.concatenate([[0.0], np.cumsum(self.sigma_coefficients()) / 5.0])

    def arc_length_at(self, t) -> np.ndarray:
        return bernstein.evaluate(self.arc_length_coefficients(), t)

    def parameter_at_arc_length(self, s: float) -> float:
        """The t with s(t) = s (clamped to the curve), by safeguarded Newton on the monotone s(t)."""
        total = self.arc_length()
        if s <= 0.0:
            return 0.0
        if s >= total:
            return 1.0
        lo, hi, t = 0.0, 1.0, s / total
        for _ in range(60):
            f = float(self.arc_length_at(t)[0]) - s
            if abs(f) <= 1e-12 * max(total, 1.0):
                break
            lo, hi = (t, hi) if f < 0 else (lo, t)
            speed = float(self.sigma(t)[0])
            step = t - f / speed if speed > 0 else -1.0
            t = step if lo < step < hi else 0.5 * (lo + hi)
        return t

    # --- geometry ----------------------------------------------------------------------------------------
    def preimage(self, t) -> np.ndarray:
        return bernstein.evaluate(self.w, t)

    def preimage_derivative(self, t) -> np.ndarray:
        return bernstein.derivative_basis(2, t) @ self.w

    def hodograph(self, t) -> np.ndarray:
        return self.preimage(t) ** 2

    def point(self, t) -> np.ndarray:
        return bernstein.evaluate(self.control_points(), t)

    def tangent(self, t) -> np.ndarray:
        """Unit tangent (complex) at t."""
        h = self.hodograph(t)
        return h / np.abs(h)

    def point_at_arc_length(self, s: float) -> complex:
        return complex(self.point(self.parameter_at_arc_length(s))[0])

    def curvature(self, t) -> np.ndarray:
        """Signed curvature kappa(t) = 2 Im(conj(w) w') / |w|^4 (thesis eq. 3.3.8), positive turning left."""
        w, dw = self.preimage(t), self.preimage_derivative(t)
        return 2.0 * np.imag(np.conj(w) * dw) / np.abs(w) ** 4

    def curvature_numerator_coefficients(self) -> np.ndarray:
        """Bernstein coefficients (degree 3) of Im(conj(w) w'), so that kappa = 2 * this / sigma^2."""
        dw = 2.0 * np.array([self.w1 - self.w0, self.w2 - self.w1])
        return np.imag(bernstein.product(np.conj(self.w), dw))

    def total_turning(self, samples: int = 512) -> float:
        """Integral of |kappa| ds, the absolute rotation (in radians) of the tangent along the curve."""
        angle = np.unwrap(2.0 * np.angle(self.preimage(np.linspace(0.0, 1.0, samples))))
        return float(np.abs(np.diff(angle)).sum())

    def bending_energy(self, samples: int = 512) -> float:
        """Integral of kappa^2 ds by Simpson's rule on the curve's own parameter."""
        from scipy.integrate import simpson

        t = np.linspace(0.0, 1.0, samples | 1)
        return float(simpson(self.curvature(t) ** 2 * self.sigma(t), x=t))

    def split(self, t: float = 0.5) -> tuple["PHQuintic", "PHQuintic"]:
        """De Casteljau split at t into two PH quintics, each on its own [0, 1] parameter."""
        left, right = bernstein.split(self.w, t)
        a, b = math.sqrt(t), math.sqrt(1.0 - t)
        middle = complex(self.point(t)[0])
        return (PHQuintic(complex(self.p0), *(a * left)), PHQuintic(middle, *(b * right)))


def hermite_interpolants(p0: complex, d0: complex, p5: complex, d1: complex) -> list[PHQuintic]:
    """The four PH quintics with r(0) = p0, r'(0) = d0, r(1) = p5, r'(1) = d1 (Farouki 2008, section 25.2).

    w0 = sqrt(d0) and w2 = +-sqrt(d1) (an overall sign of w changes nothing), and the end-point condition is a
    quadratic in w1: w1 = -3/4 (w0 + w2) +- 1/4 sqrt(120 (p5 - p0) - 15 (d0 + d1) + 10 w0 w2).
    """
    out = []
    w0 = cmath.sqrt(d0)
    for w2 in (cmath.sqrt(d1), -cmath.sqrt(d1)):
        root = cmath.sqrt(120 * (p5 - p0) - 15 * (d0 + d1) + 10 * w0 * w2)
        for sign in (1.0, -1.0):
            out.append(PHQuintic(complex(p0), w0, -0.75 * (w0 + w2) + 0.25 * sign * root, w2))
    return out


def hermite(p0: complex, d0: complex, p5: complex, d1: complex) -> PHQuintic:
    """The 'good' Hermite interpolant: least absolute rotation, ties broken by least bending energy."""
    return min(hermite_interpolants(p0, d0, p5, d1),
               key=lambda c: (round(c.total_turning(), 6), c.bending_energy()))


def curvature_bound(curve: PHQuintic, kappa_max: float | None = None, rel_tol: float = 1e-3,
                    max_pieces: int = 4096) -> tuple[float, float]:
    """Rigorous bounds (lower, upper) on max |kappa| over the whole curve, t in [0, 1].

    On any piece, |kappa| <= 2 max|N_k| / (min sigma_k)^2 with N_k and sigma_k the Bernstein coefficients of the
    curvature numerator and of sigma restricted to the piece (the convex-hull property); pieces are subdivided,
    worst first, until the upper bound is within ``rel_tol`` of the largest sampled value, or (given
    ``kappa_max``) until it is certified below it or a sample exceeds it. A piece where sigma's coefficients are not
    all positive gets an infinite bound until subdivided (a cusp keeps it infinite).
    """
    import heapq

    def piece(num, sig, a, b):
        low_sigma = sig.min()
        upper = math.inf if low_sigma <= 0 or low_sigma ** 2 == 0 else 2.0 * np.abs(num).max() / low_sigma ** 2
        return (-upper, a, b, num, sig)

    num0 = curve.curvature_numerator_coefficients()
    sig0 = curve.sigma_coefficients()
    samples = np.linspace(0.0, 1.0, 65)
    lower = float(np.nanmax(np.abs(curve.curvature(samples))))
    heap = [piece(num0, sig0, 0.0, 1.0)]
    for _ in range(max_pieces):
        upper = -heap[0][0]
        if upper <= lower * (1.0 + rel_tol) or (kappa_max is not None and (upper <= kappa_max or lower > kappa_max)):
            break
        _, a, b, num, sig = heapq.heappop(heap)
        mid = 0.5 * (a + b)
        lower = max(lower, float(abs(curve.curvature(mid)[0])))
        (nl, nr), (sl, sr) = bernstein.split(num), bernstein.split(sig)
        heapq.heappush(heap, piece(nl, sl, a, mid))
        heapq.heappush(heap, piece(nr, sr, mid, b))
    return lower, -heap[0][0]
