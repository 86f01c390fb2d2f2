"""Where aircraft data lives, and the planner defaults taken from a measured polar.

The planner reads ``aircraft/<name>/polar.toml`` (written by ``soar polar``) as plain data: it never imports the
simulator that measured it.
"""
from __future__ import annotations

import tomllib
from pathlib import Path

AIRCRAFT_DIR = Path(__file__).resolve().parent.parent / "aircraft"
G = 9.80665


def polar_file(aircraft: str) -> Path:
    return AIRCRAFT_DIR / aircraft / "polar.toml"


def polar_defaults(aircraft: str) -> dict[str, float]:
    """glide_ratio, cruise_speed_mps and bank_limit_deg from the aircraft's polar; empty when it has none."""
    if not polar_file(aircraft).exists():
        return {}
    polar = load_polar(aircraft)
    return {"glide_ratio": polar["best_glide_ratio"], "cruise_speed_mps": polar["best_glide_speed_mps"],
            "bank_limit_deg": polar["bank_limit_deg"]}


def turn_sink_coefficient(polar: dict, speed_mps: float) -> float:
    """c in sink(kappa) / sink(0) = 1 + c kappa^2 for the polar's parabolic drag model at airspeed V.

    In a coordinated turn at bank phi the lift is W / cos(phi), so with CL0 = CL* (V*/V)^2 the level-flight lift
    coefficient (CL* = sqrt(cd0 / k) at the best-glide speed V*), the sink is V (cd0 / CL0 + k CL0 / cos^2 phi),
    and 1 / cos^2 phi = 1 + (V^2 kappa / g)^2. Hence c = k CL0 / (cd0 / CL0 + k CL0) * (V^2 / g)^2; c times the
    bending energy (integral of kappa^2 ds) is the height a route's turns cost, in straight-glide metres."""
    cd0, k = polar["cd0"], polar["k"]
    cl0 = (cd0 / k) ** 0.5 * (polar["best_glide_speed_mps"] / speed_mps) ** 2
    return k * cl0 / (cd0 / cl0 + k * cl0) * (speed_mps ** 2 / G) ** 2


def load_polar(aircraft: str) -> dict:
    """The measured polar of an aircraft (raises FileNotFoundError when it has none)."""
    return tomllib.loads(polar_file(aircraft).read_text(encoding="utf-8"))
