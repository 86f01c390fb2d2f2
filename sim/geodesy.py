"""Local east-north frame around a scenario origin and its latitude/longitude (WGS84, with pymap3d).

pymap3d does the conversions at the boundaries (initial conditions, logs). The flight loop needs the local
position of every step, where a pymap3d call (~9 us) would cost more than JSBSim's own step; there a cubic
polynomial in (dlat, dlon) fitted to pymap3d over +-FIT_RANGE_M around the origin is used (a first-order
expansion is 6 m off at 10 km: the tangent plane leaves the parallels), which a test holds to 0.05 m of pymap3d.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymap3d

#: Desert Rock, Nevada: where Allen's thermal statistics were measured
DEFAULT_ORIGIN = (36.62, -116.02)
FIT_RANGE_M = 20_000.0


def _monomials(dlat, dlon):
    """The fit's basis; ``to_local`` evaluates the same terms, unrolled, in this order."""
    return [dlat, dlon, dlat * dlat, dlat * dlon, dlon * dlon,
            dlat ** 3, dlat * dlat * dlon, dlat * dlon * dlon, dlon ** 3]


@dataclass(frozen=True)
class LocalFrame:
    lat0: float
    lon0: float

    def __post_init__(self):
        grid = np.linspace(-FIT_RANGE_M, FIT_RANGE_M, 21)
        east, north = (a.ravel() for a in np.meshgrid(grid, grid))
        lat, lon, _ = pymap3d.enu2geodetic(east, north, 0.0, self.lat0, self.lon0, 0.0)
        basis = np.array(_monomials(lat - self.lat0, lon - self.lon0)).T
        coef_x = np.linalg.lstsq(basis, east, rcond=None)[0]
        coef_y = np.linalg.lstsq(basis, north, rcond=None)[0]
        object.__setattr__(self, "_coefficients", (coef_x.tolist(), coef_y.tolist()))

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
