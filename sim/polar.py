"""Measuring an aircraft's glide polar by flying it in JSBSim (``soar polar``).

Each point is a real flight: trimmed at the speed (and bank), then held by the inner loops for
``SETTLE_S + MEASURE_S`` seconds; the sink is the slope of a straight-line fit to height over the last
``MEASURE_S`` seconds, the turn radius is airspeed over the measured turn rate. The speed range spans lift
coefficients 1.2 down to 0.25 from the model's own weight and wing area. From the straight points a parabolic
drag polar CD = cd0 + k CL^2 is fitted (CL = 2W / (rho V^2 S), CD = CL sink / V).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner import DEFAULT_BANK_LIMIT_DEG
from sim.jsbsim_io import Airframe, InitialState
from sim.params import load_params
from sim.trim import trim_glider

ALTITUDE_M = 500.0              # measured at this height above a sea-level field, ISA
SETTLE_S = 15.0
MEASURE_S = 15.0
TURN_BANKS_DEG = (15.0, 30.0, 45.0)


@dataclass(frozen=True)
class PolarPoint:
    speed_mps: float
    sink_mps: float
    bank_deg: float = 0.0
    radius_m: float = math.inf

    @property
    def glide_ratio(self) -> float:
        return self.speed_mps / self.sink_mps


def fly_steady(aircraft: str, speed_mps: float, bank_deg: float = 0.0) -> PolarPoint:
    """Trim, then hold speed and bank with the inner loops, and measure sink (and radius in a turn)."""
    airframe = Airframe(aircraft)
    trim = trim_glider(airframe, InitialState(ALTITUDE_M, speed_mps, 90.0, bank_deg))
    airframe.engage(load_params(aircraft).inner, trim.elevator, airframe.state().pitch_rad)
    airframe.command(math.radians(bank_deg), speed_mps)
    dt = airframe.dt
    times, heights, headings, speeds = [], [], [], []
    for step in range(int(round((SETTLE_S + MEASURE_S) / dt))):
        airframe.run()
        if step * dt >= SETTLE_S:
            s = airframe.state()
            times.append(s.t)
            heights.append(s.height_m)
            headings.append(s.heading_rad)
            speeds.append(s.airspeed_mps)
    sink = -float(np.polyfit(times, heights, 1)[0])
    radius = math.inf
    if bank_deg:
        rate = float(np.polyfit(times, np.unwrap(headings), 1)[0])
        radius = float(np.mean(speeds)) / abs(rate)
    return PolarPoint(float(np.mean(speeds)), sink, bank_deg, radius)


def _wing(aircraft: str) -> tuple[float, float, float]:
    """(weight N, wing area m^2, air density kg/m^3 at the measuring height)."""
    return Airframe(aircraft).wing(ALTITUDE_M)


def speed_range(weight: float, area: float, rho: float, points: int = 17) -> np.ndarray:
    """Airspeeds from CL 1.2 down to CL 0.25 for this weight, wing area and air density."""
    v = lambda cl: math.sqrt(2 * weight / (rho * area * cl))  # noqa: E731
    return np.linspace(v(1.2), v(0.25), points)


def fit_drag_polar(points: list[PolarPoint], weight: float, area: float, rho: float) -> tuple[float, float]:
    """Least-squares cd0, k of CD = cd0 + k CL^2 over straight-flight points."""
    v = np.array([p.speed_mps for p in points])
    cl = 2 * weight / (rho * v ** 2 * area)
    cd = cl * np.array([p.sink_mps for p in points]) / v
    k, cd0 = np.polyfit(cl ** 2, cd, 1)
    return float(cd0), float(k)


def measure_polar(aircraft: str, bank_limit_deg: float = DEFAULT_BANK_LIMIT_DEG) -> dict:
    """The polar document written to polar.toml."""
    weight, area, rho = _wing(aircraft)
    straight = [fly_steady(aircraft, float(v)) for v in speed_range(weight, area, rho)]
    speeds = np.array([p.speed_mps for p in straight])
    sinks = np.array([p.sink_mps for p in straight])
    fine = np.linspace(speeds[0], speeds[-1], 2001)
    smooth = np.polyval(np.polyfit(speeds, sinks, 4), fine)        # a smooth sink(V) through the points
    best, low = int(np.argmax(fine / smooth)), int(np.argmin(smooth))
    best_speed = float(fine[best])
    cd0, k = fit_drag_polar(straight, weight, area, rho)
    turns = [fly_steady(aircraft, best_speed / math.sqrt(math.cos(math.radians(b))), b) for b in TURN_BANKS_DEG]
    return {
        "aircraft": aircraft,
        "measured": {"height_m": ALTITUDE_M, "air_density_kg_m3": rho, "settle_s": SETTLE_S, "measure_s": MEASURE_S,
                     "method": "trimmed, then held by the inner loops; sink from a fit of height over time"},
        "best_glide_speed_mps": best_speed,
        "best_glide_ratio": float(fine[best] / smooth[best]),
        "min_sink_speed_mps": float(fine[low]),
        "min_sink_mps": float(smooth[low]),
        "bank_limit_deg": bank_limit_deg,
        "cd0": cd0,
        "k": k,
        "straight": [{"speed_mps": p.speed_mps, "sink_mps": p.sink_mps, "glide_ratio": p.glide_ratio}
                     for p in straight],
        "turn": [{"bank_deg": p.bank_deg, "speed_mps": p.speed_mps, "sink_mps": p.sink_mps, "radius_m": p.radius_m}
                 for p in turns],
    }
