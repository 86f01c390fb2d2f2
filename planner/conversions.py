"""The scenario's conventions in the planner's terms, each written once: compass degrees (clockwise from north)
against the local frame's directions (x east, y north, as complex x + iy), and a height against the range the
thesis's bookkeeping gives it (height above the reserve times the planned glide ratio)."""
from __future__ import annotations

import cmath
import math


def compass_to_complex(heading_deg: float) -> complex:
    """Unit direction of a compass heading in the local frame (x east, y north)."""
    return cmath.exp(1j * math.radians(90.0 - heading_deg))


def compass_deg(direction: complex) -> float:
    """The compass heading, in [0, 360), of a direction in the local frame (``compass_to_complex`` inverted)."""
    return (90.0 - math.degrees(math.atan2(direction.imag, direction.real))) % 360.0


def wind_vector(from_deg: float, speed_mps: float) -> tuple[float, float]:
    """(east, north) velocity of a wind blowing *from* a compass direction."""
    a = math.radians(from_deg)
    return (-speed_mps * math.sin(a), -speed_mps * math.cos(a))


def range_of_height(height_m: float, reserve_m: float, glide_ratio: float) -> float:
    """The range a height gives at the glide ratio, above the reserve (negative below it)."""
    return (height_m - reserve_m) * glide_ratio


def height_of_range(range_m: float, reserve_m: float, glide_ratio: float) -> float:
    """The height a range needs at the glide ratio, on top of the reserve (``range_of_height`` inverted)."""
    return reserve_m + range_m / glide_ratio
