"""Where aircraft data lives, and the planner defaults taken from a measured polar.

The data ships inside the ``aircraft`` package (``aircraft/<name>/polar.toml``, written by ``soar polar``, and
``params.toml``), read with :mod:`importlib.resources` so that an installed wheel finds it as a checkout does.
The planner reads the polar as plain data: it never imports the simulator that measured it.
"""
from __future__ import annotations

import tomllib
from importlib.resources import files
from pathlib import Path

DEFAULT_AIRCRAFT = "coopsoar-uav"


def aircraft_folder(aircraft: str) -> Path:
    """The folder of one aircraft's data inside the installed ``aircraft`` package (it may not exist)."""
    return Path(str(files("aircraft"))) / aircraft


def polar_file(aircraft: str) -> Path:
    return aircraft_folder(aircraft) / "polar.toml"


def polar_defaults(aircraft: str) -> dict[str, float]:
    """glide_ratio, cruise_speed_mps and bank_limit_deg from the aircraft's polar; empty when it has none."""
    if not polar_file(aircraft).exists():
        return {}
    polar = load_polar(aircraft)
    return {"glide_ratio": polar["best_glide_ratio"], "cruise_speed_mps": polar["best_glide_speed_mps"],
            "bank_limit_deg": polar["bank_limit_deg"]}


def load_polar(aircraft: str) -> dict:
    """The measured polar of an aircraft (raises FileNotFoundError when it has none)."""
    return tomllib.loads(polar_file(aircraft).read_text(encoding="utf-8"))


def circling_bank_deg(aircraft: str, default: float) -> float:
    """The bank the autopilot circles thermals at (``[thermal.bank_deg]`` of the aircraft's params.toml, read
    as plain data, as the polar is), so that the planner predicts the climb of the circle actually flown."""
    path = aircraft_folder(aircraft) / "params.toml"
    if not path.exists():
        return default
    entry = tomllib.loads(path.read_text(encoding="utf-8")).get("thermal", {}).get("bank_deg", {})
    return float(entry.get("value", default))
