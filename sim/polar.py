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
from pathlib import Path

import numpy as np

from sim.aircraft import InitialState, new_fdm, read_state
from sim.control import InnerLoops
from sim.trim import trim_glider
from sim.units import FT, FT2, LBF, SLUG_FT3

ALTITUDE_M = 500.0              # measured at this height above a sea-level field, ISA
SETTLE_S = 15.0
MEASURE_S = 15.0
TURN_BANKS_DEG = (15.0, 30.0, 45.0)
DEFAULT_BANK_LIMIT_DEG = 30.0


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
    fdm = new_fdm(aircraft)
    trim = trim_glider(fdm, InitialState(ALTITUDE_M, speed_mps, 90.0, bank_deg))
    loops = InnerLoops.after_trim(fdm, aircraft, trim.elevator)
    dt = fdm.get_delta_t()
    times, heights, headings, speeds = [], [], [], []
    for step in range(int(round((SETTLE_S + MEASURE_S) / dt))):
        loops.step(fdm, math.radians(bank_deg), speed_mps, dt)
        fdm.run()
        if step * dt >= SETTLE_S:
            s = read_state(fdm)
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
    fdm = new_fdm(aircraft)
    fdm["ic/h-agl-ft"] = ALTITUDE_M / FT
    fdm.run_ic()
    rho = fdm["atmosphere/rho-slugs_ft3"] * SLUG_FT3
    return fdm["inertia/weight-lbs"] * LBF, fdm["metrics/Sw-sqft"] * FT2, rho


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


def write_polar(document: dict, path: str | Path) -> Path:
    import tomli_w

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = (f"# Glide polar of {document['aircraft']}, measured by `soar polar {document['aircraft']}` "
              "(flown in JSBSim; do not edit by hand)\n")
    path.write_text(header + tomli_w.dumps(document), encoding="utf-8")
    return path


def draw_polar(document: dict, path: str | Path) -> Path:
    from sim.pictures import plt, save

    straight = document["straight"]
    v = [p["speed_mps"] for p in straight]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5))
    a.plot(v, [-p["sink_mps"] for p in straight], "o-", label="straight")
    for t in document["turn"]:
        a.plot(t["speed_mps"], -t["sink_mps"], "s", label=f"{t['bank_deg']:.0f} deg bank (R {t['radius_m']:.0f} m)")
    a.axvline(document["best_glide_speed_mps"], ls=":", color="grey")
    a.set_xlabel("true airspeed [m/s]")
    a.set_ylabel("climb rate [m/s] (negative: sink)")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    b.plot(v, [p["glide_ratio"] for p in straight], "o-")
    b.set_xlabel("true airspeed [m/s]")
    b.set_ylabel("glide ratio L/D")
    b.set_title(f"best L/D {document['best_glide_ratio']:.1f} at {document['best_glide_speed_mps']:.1f} m/s")
    b.grid(alpha=0.3)
    fig.suptitle(f"{document['aircraft']} glide polar (JSBSim, {document['measured']['height_m']:.0f} m)")
    return save(fig, path)
