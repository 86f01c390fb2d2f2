"""Local east-north frame around a scenario origin and its latitude/longitude (WGS84, with pymap3d).

pymap3d does the conversions at the boundaries (initial conditions, logs). The flight loop needs the local position
of every step, where a pymap3d call (~9 us) would cost more than JSBSim's own step; there a cubic polynomial in
(dlat, dlon) fitted to pymap3d over +-FIT_RANGE_M around the origin is used (a first-order expansion is 6 m off at
10 km: the tangent plane leaves the parallels), which a test holds to 0.05 m of pymap3d. The fit is solved in
floats (``least_squares``), so that the frame, and the flight, do not depend on the CPU's BLAS kernel.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymap3d

#: Desert Rock, Nevada: where Allen's thermal statistics were measured
DEFAULT_ORIGIN = (36.62, -116.02)
FIT_RANGE_M = 20_000.0


def _monomials(dlat, dlon) -> list:
    """The fit's basis; ``to_local`` evaluates the same terms, unrolled, in this order."""
    aa, ab, bb = dlat * dlat, dlat * dlon, dlon * dlon
    return [dlat, dlon, aa, ab, bb, aa * dlat, aa * dlon, ab * dlon, bb * dlon]


def least_squares(columns: list[np.ndarray], targets: list[np.ndarray]) -> list[list[float]]:
    """For each target y, the coefficients c minimising |sum_k c_k columns[k] - y|^2: the normal equations, with the
    columns scaled to a largest value of one, every product numpy's (exactly rounded, whatever its SIMD) and every
    sum exactly rounded (``math.fsum``), solved in floats. Why not ``np.linalg.lstsq``: LAPACK's result depends on
    the BLAS kernel, which OpenBLAS picks by CPU, and the local frame is used at every navigation tick."""
    scales = [float(np.abs(column).max()) for column in columns]
    scaled = [column / scale for column, scale in zip(columns, scales)]
    n = len(scaled)
    gram = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            gram[i][j] = gram[j][i] = math.fsum((scaled[i] * scaled[j]).tolist())
    fits = []
    for y in targets:
        right = [math.fsum((column * y).tolist()) for column in scaled]
        fits.append([c / scale for c, scale in zip(_solve(gram, right), scales)])
    return fits


def _solve(matrix: list[list[float]], right: list[float]) -> list[float]:
    """x with matrix x = right, by Gaussian elimination with partial pivoting."""
    system = [row + [r] for row, r in zip(matrix, right)]
    n = len(system)
    for k in range(n):
        pivot = max(range(k, n), key=lambda i: abs(system[i][k]))
        system[k], system[pivot] = system[pivot], system[k]
        for i in range(k + 1, n):
            factor = system[i][k] / system[k][k]
            system[i] = [a - factor * b for a, b in zip(system[i], system[k])]
    x = [0.0] * n
    for k in reversed(range(n)):
        x[k] = (system[k][n] - math.fsum(system[k][j] * x[j] for j in range(k + 1, n))) / system[k][k]
    return x


@dataclass(frozen=True)
class LocalFrame:
    lat0: float
    lon0: float

    def __post_init__(self):
        grid = np.linspace(-FIT_RANGE_M, FIT_RANGE_M, 21)
        east, north = (a.ravel() for a in np.meshgrid(grid, grid))
        lat, lon, _ = pymap3d.enu2geodetic(east, north, 0.0, self.lat0, self.lon0, 0.0)
        coefficients = least_squares(_monomials(lat - self.lat0, lon - self.lon0), [east, north])
        object.__setattr__(self, "_coefficients", tuple(coefficients))

    def to_geodetic(self, x: float, y: float, height: float = 0.0) -> tuple[float, float, float]:
        lat, lon, h = pymap3d.enu2geodetic(x, y, height, self.lat0, self.lon0, 0.0)
        return float(lat), float(lon), float(h)

    def to_local(self, lat: float, lon: float) -> tuple[float, float]:
        """Fast local (x east, y north) for the flight loop."""
        a, b = lat - self.lat0, lon - self.lon0
        aa, ab, bb = a * a, a * b, b * b
        x1, x2, x3, x4, x5, x6, x7, x8, x9 = self._coefficients[0]
        y1, y2, y3, y4, y5, y6, y7, y8, y9 = self._coefficients[1]
        return (x1 * a + x2 * b + x3 * aa + x4 * ab + x5 * bb + (x6 * aa + x7 * ab + x8 * bb) * a + x9 * bb * b,
                y1 * a + y2 * b + y3 * aa + y4 * ab + y5 * bb + (y6 * aa + y7 * ab + y8 * bb) * a + y9 * bb * b)


def scenario_frame(scenario) -> LocalFrame:
    """The local frame of a scenario: around its ``origin`` (lat, lon), else around DEFAULT_ORIGIN."""
    return LocalFrame(*(scenario.origin or DEFAULT_ORIGIN))
