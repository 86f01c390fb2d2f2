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

    def to_local_exact(self, lat: float, lon: float, height: float = 0.0) -> tuple[float, float]:
        x, y, _ = pymap3d.geodetic2enu(lat, lon, height, self.lat0, self.lon0, 0.0)
        return float(x), float(y)

    def to_local(self, lat: float, lon: float) -> tuple[float, float]:
        """Fast local (x east, y north) for the flight loop."""
        terms = _monomials(lat - self.lat0, lon - self.lon0)
        cx, cy = self._coefficients
        return (sum(c * t for c, t in zip(cx, terms)), sum(c * t for c, t in zip(cy, terms)))
