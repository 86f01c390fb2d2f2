"""Where aircraft data lives, and the planner defaults taken from a measured polar.

The data ships inside the ``aircraft`` package (``aircraft/<name>/polar.toml``, written by ``soar polar``, and
``params.toml``), read with :mod:`importlib.resources` so that an installed wheel finds it as a checkout does.
The planner reads the polar as plain data: it never imports the simulator that measured it.
"""
from __future__ import annotations

import math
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


class AircraftError(ValueError):
    """An aircraft that cannot be found or loaded, or whose parameters are missing or out of range; the message
    is one line naming the file, the entry and the value."""


class PolarError(ValueError):
    """A polar.toml that cannot be used; the message is one line naming the file, the entry and the value."""


#: The numbers of a polar every reader needs, and their physical ranges (m/s, L/D, deg).
POLAR_RANGES = {"best_glide_speed_mps": (1.0, 100.0), "best_glide_ratio": (1.0, 80.0),
                "min_sink_speed_mps": (1.0, 100.0), "min_sink_mps": (0.01, 10.0), "bank_limit_deg": (1.0, 75.0),
                "cd0": (1e-4, 1.0), "k": (1e-4, 10.0)}
POLAR_TABLES = {"straight": ("speed_mps", "sink_mps"), "turn": ("bank_deg", "speed_mps", "sink_mps")}


def load_polar(aircraft: str) -> dict:
    """The measured polar of an aircraft (raises FileNotFoundError when it has none, PolarError when it is
    malformed)."""
    return dict(_load_polar(str(polar_file(aircraft))))


def _load_polar(path: str) -> dict:
    try:
        text = Path(path).read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise PolarError(f"{path}: not UTF-8 text") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise PolarError(f"{path}: not valid TOML ({' '.join(str(exc).split())})") from None
    check_polar(doc, path)
    return doc


def _finite(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_polar(doc: dict, path: str) -> None:
    """Raise PolarError unless the polar has every number the planner and the report read, within range."""
    for key, (lo, hi) in POLAR_RANGES.items():
        value = doc.get(key)
        if not _finite(value) or not lo <= value <= hi:
            raise PolarError(f"{path}: {key} = {value!r}: must be a number within [{lo:g}, {hi:g}] "
                             "(re-measure with soar polar)")
    for table, keys in POLAR_TABLES.items():
        rows = doc.get(table)
        if not isinstance(rows, list) or not rows or not all(isinstance(r, dict) for r in rows):
            raise PolarError(f"{path}: {table} = {rows!r:.80}: must be a non-empty array of tables [[{table}]]")
        for k, row in enumerate(rows):
            for key in keys:
                if not _finite(row.get(key)) or row[key] <= 0:
                    raise PolarError(f"{path}: {table}[{k}].{key} = {row.get(key)!r}: must be a finite number > 0")
    for table, key in (("straight", "speed_mps"), ("turn", "bank_deg")):     # each is interpolated along it
        values = [r[key] for r in doc[table]]
        if values != sorted(values):
            raise PolarError(f"{path}: {table}.{key} = {values!r:.80}: must increase")


def polar_speed_range(aircraft: str) -> tuple[float, float]:
    """The lowest and highest straight-flight speed measured in the aircraft's polar, m/s."""
    speeds = [r["speed_mps"] for r in load_polar(aircraft)["straight"]]
    return min(speeds), max(speeds)


def circling_bank_deg(aircraft: str) -> float:
    """The bank the autopilot circles thermals at (``thermal.bank_deg`` of the aircraft's params.toml), so that
    the planner predicts the climb of the circle actually flown."""
    return autopilot_parameter(aircraft, "thermal", "bank_deg")


def centring_bank_deg(aircraft: str) -> float:
    """The largest bank the autopilot allows on a thermalling circle (``centring.max_bank_deg``): with the
    circling bank it sets the circle's radius in wind (``flight_mechanics.thermalling_radius``)."""
    return autopilot_parameter(aircraft, "centring", "max_bank_deg")


def params_file(aircraft: str) -> Path:
    return aircraft_folder(aircraft) / "params.toml"


def autopilot_parameter(aircraft: str, section: str, name: str) -> float:
    """One value of the aircraft's params.toml, read as plain data (as the polar is: the planner never imports
    the simulator, whose ``sim.params`` declares each parameter's unit and range and checks the whole file before
    any flight or ``soar plan``). Raises AircraftError when the file or the value is missing or not a number."""
    path = params_file(aircraft)
    if not path.exists():
        raise AircraftError(f"aircraft {aircraft!r} has no autopilot parameters: {path} is missing")
    try:
        value = tomllib.loads(path.read_text(encoding="utf-8")).get(section, {}).get(name)
    except (UnicodeDecodeError, tomllib.TOMLDecodeError, AttributeError) as exc:
        raise AircraftError(f"{path}: not valid parameters ({' '.join(str(exc).split())})") from None
    if not _finite(value):
        raise AircraftError(f"{path}: {section}.{name} = {value!r:.60} must be a finite number")
    return float(value)
