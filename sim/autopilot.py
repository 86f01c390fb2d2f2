"""Path-following and thermalling autopilot (outer loops; the inner loops are ``sim.control``).

Lateral guidance works in the local math frame (x east, y north, angles counter-clockwise from east, curvature
and lateral acceleration positive to the left). Following NPFG (PX4), the commanded lateral acceleration is

    a = V^2 kappa / (1 - kappa e)          (curvature feed-forward along the PH curve)
      + K V wrap(chi_d - chi),  chi_d = chi_path - atan(e / L)     (course to re-join the path)

with e the signed cross-track error, chi the ground course and L the approach distance; bank = -atan(a / g)
(JSBSim's bank is positive right), limited to the scenario's bank limit. Thermalling circles the thermal's
(drifted) centre at the height of the glider with the same law, on a circle flown at the thermalling bank.
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

G = 9.80665


@dataclass(frozen=True)
class GuidanceGains:
    approach_distance_m: float      # L: cross-track error at which the intercept angle is 45 deg
    course_gain_per_s: float        # K: lateral acceleration per (m/s x rad) of course error


@dataclass(frozen=True)
class ThermalGains:
    bank_deg: float                 # circling bank
    settle_s: float                 # climb is not judged during the first seconds of circling
    weak_climb_mps: float           # below this filtered climb for weak_time_s the thermal is left
    weak_time_s: float
    climb_filter_s: float           # time constant of the climb-rate filter
    max_time_s: float               # leave whatever happens after this long


GUIDANCE_GAINS = {
    # 60 deg/s roll: tight tracking; tuned on the section 3.5 routes (RMS cross-track ~1 m)
    "coopsoar-uav": GuidanceGains(approach_distance_m=20.0, course_gain_per_s=0.8),
    # 7 deg/s roll: a long approach and a soft course loop (stiffer ones oscillate, as the notes warn);
    # RMS cross-track 2.4 m, max 12.6 m on runs/checks/sgs126.toml
    "sgs126": GuidanceGains(approach_distance_m=120.0, course_gain_per_s=0.15),
}
THERMAL_GAINS = {
    "coopsoar-uav": ThermalGains(30.0, 20.0, 0.15, 25.0, 8.0, 900.0),
    "sgs126": ThermalGains(30.0, 40.0, 0.15, 30.0, 10.0, 1200.0),
}


def guidance_gains(aircraft: str) -> GuidanceGains:
    return GUIDANCE_GAINS.get(aircraft, GUIDANCE_GAINS["coopsoar-uav"])


def thermal_gains(aircraft: str) -> ThermalGains:
    return THERMAL_GAINS.get(aircraft, THERMAL_GAINS["coopsoar-uav"])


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


def circling_radius(airspeed_mps: float, bank_deg: float) -> float:
    return airspeed_mps ** 2 / (G * math.tan(math.radians(bank_deg)))


class ClimbMonitor:
    """Decides when to leave a thermal: planned gain reached, or the filtered climb stayed weak too long."""

    def __init__(self, gains: ThermalGains, entry_height: float, planned_gain: float, t_entry: float):
        self.gains, self.entry_height, self.planned_gain, self.t_entry = gains, entry_height, planned_gain, t_entry
        self.climb, self.weak_since = 0.0, None

    def step(self, t: float, height: float, climb: float, dt: float) -> str | None:
        """None to keep circling, else why to leave: 'gain', 'weak' or 'time'."""
        self.climb += (climb - self.climb) * dt / self.gains.climb_filter_s
        if height - self.entry_height >= self.planned_gain:
            return "gain"
        if t - self.t_entry >= self.gains.max_time_s:
            return "time"
        if t - self.t_entry < self.gains.settle_s:
            return None
        if self.climb >= self.gains.weak_climb_mps:
            self.weak_since = None
            return None
        self.weak_since = t if self.weak_since is None else self.weak_since
        return "weak" if t - self.weak_since >= self.gains.weak_time_s else None
