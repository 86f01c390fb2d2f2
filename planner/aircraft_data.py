"""Where aircraft data lives, and the planner defaults taken from a measured polar.

The planner reads ``aircraft/<name>/polar.toml`` (written by ``soar polar``) as plain data: it never imports the
simulator that measured it.
"""
from __future__ import annotations

import tomllib
from pathlib import Path

AIRCRAFT_DIR = Path(__file__).resolve().parent.parent / "aircraft"


def polar_file(aircraft: str) -> Path:
    return AIRCRAFT_DIR / aircraft / "polar.toml"


def polar_defaults(aircraft: str) -> dict[str, float]:
    """glide_ratio, cruise_speed_mps and bank_limit_deg from the aircraft's polar; empty when it has none."""
    path = polar_file(aircraft)
    if not path.exists():
        return {}
    polar = tomllib.loads(path.read_text(encoding="utf-8"))
    return {"glide_ratio": polar["best_glide_ratio"], "cruise_speed_mps": polar["best_glide_speed_mps"],
            "bank_limit_deg": polar["bank_limit_deg"]}
