"""Lateral guidance (outer loop): following a path given at its nearest point. Python finds the path at each
navigation tick (``PathAhead``: the route's nearest point, ``sim.route``, or the thermalling circle,
``circle_geometry``); JSBSim turns it into a bank command at every step (``aircraft/systems/path-following.xml``),
ahead of the inner loops (``aircraft/systems/inner-loops.xml``).

Everything works in the local math frame (x east, y north, angles counter-clockwise from east, curvature and
lateral acceleration positive to the left). Following NPFG (PX4), the commanded lateral acceleration is

    a = V^2 kappa / max(1 - kappa e, 0.2)      (curvature feed-forward along the path)
      + K V wrap(chi_d - chi),  chi_d = chi_path - atan(e / L)     (course to re-join the path)

with e the signed cross-track error, chi the ground course (relative to the path's own motion: a thermal's
drift) and L the approach distance; bank = -atan(a / g) (JSBSim's bank is positive right), limited to the bank
limit. Circles (thermalling) use the same law.
"""
from __future__ import annotations

import cmath
import math
from typing import NamedTuple

from planner import G
from sim.params import GuidanceGains


class PathAhead(NamedTuple):
    """The path at its nearest point, as the sensors saw it at a navigation tick: what JSBSim's guidance law
    follows until the next tick. A named tuple: one is built at every tick."""

    tangent: complex            # unit tangent
    curvature: float            # 1/m, positive left
    cross_track: float          # m, positive: the aircraft is left of the path
    drift: complex              # the path's own motion (a drifting thermal's centre; 0 on a route), m/s
    bank_limit_rad: float

    @property
    def course_rad(self) -> float:
        return cmath.phase(self.tangent)


def circle_geometry(position: complex, centre: complex, radius: float) -> tuple[complex, float, float]:
    """Tangent, curvature and cross-track of a counter-clockwise circle at the point nearest ``position``."""
    offset = position - centre
    distance = abs(offset)
    if distance < 1e-6:
        offset, distance = complex(radius, 0.0), radius
    tangent = 1j * offset / distance
    return tangent, 1.0 / radius, radius - distance


def lateral_bank(gains: GuidanceGains, ground_velocity: complex, tangent: complex, curvature: float,
                 cross_track: float, bank_limit_rad: float) -> float:
    """The guidance law in Python: the bank command (rad, positive right) to follow a path given at its nearest
    point by its unit tangent, curvature and signed cross-track error (positive: aircraft left of the path), for
    a ground velocity relative to the path's own motion. JSBSim runs the same law in
    ``aircraft/systems/path-following.xml``; the point-mass airframe (``sim.point_mass``) runs this one, and the
    tests hold the two together."""
    speed = abs(ground_velocity)
    if speed < 1e-6:
        return 0.0
    denominator = 1.0 - curvature * cross_track
    feed_forward = speed ** 2 * curvature / denominator if denominator > 0.2 else speed ** 2 * curvature / 0.2
    chi_d = cmath.phase(tangent) - math.atan(cross_track / gains.approach_distance_m)
    course_error = (chi_d - cmath.phase(ground_velocity) + math.pi) % (2 * math.pi) - math.pi
    lateral = feed_forward + gains.course_gain_per_s * speed * course_error
    bank = -math.atan(lateral / G)
    return min(max(bank, -bank_limit_rad), bank_limit_rad)
