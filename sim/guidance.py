"""Lateral guidance (outer loop): following a path given at its nearest point (the inner loops are JSBSim's:
``aircraft/systems/inner-loops.xml``).

Everything works in the local math frame (x east, y north, angles counter-clockwise from east, curvature and
lateral acceleration positive to the left). Following NPFG (PX4), the commanded lateral acceleration is

    a = V^2 kappa / (1 - kappa e)          (curvature feed-forward along the path)
      + K V wrap(chi_d - chi),  chi_d = chi_path - atan(e / L)     (course to re-join the path)

with e the signed cross-track error, chi the ground course and L the approach distance; bank = -atan(a / g)
(JSBSim's bank is positive right), limited to the bank limit. Circles (thermalling) use the same law.
"""
from __future__ import annotations

import cmath
import math

from planner.flight_mechanics import G
from sim.params import GuidanceGains


def wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def lateral_bank(gains: GuidanceGains, ground_velocity: complex, tangent: complex, curvature: float,
                 cross_track: float, bank_limit_rad: float) -> float:
    """Bank command (rad, positive right) to follow a path given at the nearest point by its unit tangent,
    curvature and the signed cross-track error (positive: aircraft left of the path)."""
    speed = abs(ground_velocity)
    if speed < 1e-6:
        return 0.0
    denominator = 1.0 - curvature * cross_track
    feed_forward = speed ** 2 * curvature / denominator if denominator > 0.2 else speed ** 2 * curvature / 0.2
    chi_d = cmath.phase(tangent) - math.atan(cross_track / gains.approach_distance_m)
    course_error = wrap(chi_d - cmath.phase(ground_velocity))
    lateral = feed_forward + gains.course_gain_per_s * speed * course_error
    bank = -math.atan(lateral / G)
    return min(max(bank, -bank_limit_rad), bank_limit_rad)


def circle_geometry(position: complex, centre: complex, radius: float) -> tuple[complex, float, float]:
    """Tangent, curvature and cross-track of a counter-clockwise circle at the point nearest ``position``."""
    offset = position - centre
    distance = abs(offset)
    if distance < 1e-6:
        offset, distance = complex(radius, 0.0), radius
    tangent = 1j * offset / distance
    return tangent, 1.0 / radius, radius - distance
