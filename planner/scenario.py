"""Scenario model and TOML loader.

A scenario is the project's single input format: gliders with their start, heading, goal and height, interest
points to visit and thermals that add range. Everything is checked on load, so the solvers can trust it: a bad
value raises :class:`ScenarioError`, whose one-line message names the file, the field and the value.

The known keys of every table live in :data:`SCHEMA`; later stages add their sections and keys there, and any
other key is an error (a typo must never be silently ignored).
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from planner.aircraft_data import polar_defaults

DEFAULT_AIRCRAFT = "coopsoar-uav"
DEFAULT_GLIDE_RATIO = 20.0
DEFAULT_RESERVE_M = 30.0
DEFAULT_BANK_LIMIT_DEG = 30.0
DEFAULT_CRUISE_SPEED_MPS = 12.0

#: Allowed keys of each table. Sections of later stages are added here, in one place.
SCHEMA: dict[str, set[str]] = {
    "root": {"scenario", "planner", "glider", "interest_point", "thermal", "environment"},
    "scenario": {"name", "aircraft", "origin"},
    "origin": {"lat", "lon"},
    "planner": {"glide_ratio", "reserve_m", "bank_limit_deg", "cruise_speed_mps", "energy_model"},
    "glider": {"id", "start", "heading_deg", "goal", "goal_heading_deg", "altitude_m", "energy_m"},
    "interest_point": {"id", "at", "score"},
    "thermal": {"id", "at", "gain_m", "energy_m", "model", "w_star_mps", "peak_mps", "zi_m", "radius_m"},
    "environment": {"wind", "sink_mps", "area_m2"},
    "wind": {"from_deg", "speed_mps"},
}


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message is one line naming file, field and value."""

    def __init__(self, path: str | Path, field_name: str, value: Any, reason: str):
        self.path, self.field, self.value, self.reason = str(path), field_name, value, reason
        super().__init__(f"{self.path}: {field_name} = {value!r}: {reason}")


Point = tuple[float, float]


@dataclass(frozen=True)
class Glider:
    """One glider: where it starts (heading in compass degrees), where it must end, and its range."""

    id: str
    start: Point
    heading_deg: float
    goal: Point
    energy_m: float
    altitude_m: float | None = None
    goal_heading_deg: float | None = None


@dataclass(frozen=True)
class InterestPoint:
    """A point to visit; ``score`` weighs it in the VSP objective (default 1: every point counts the same)."""

    id: str
    at: Point
    score: float = 1.0


@dataclass(frozen=True)
class Thermal:
    """A thermal at a known place; ``energy_m`` is the range Delta it adds (thesis 2.4.1)."""

    id: str
    at: Point
    energy_m: float
    gain_m: float | None = None


@dataclass(frozen=True)
class PlannerSettings:
    glide_ratio: float = DEFAULT_GLIDE_RATIO
    reserve_m: float = DEFAULT_RESERVE_M
    bank_limit_deg: float = DEFAULT_BANK_LIMIT_DEG
    cruise_speed_mps: float = DEFAULT_CRUISE_SPEED_MPS
    energy_model: str = "thesis"        # EPP cost: "thesis" (arc length) or "turn-aware" (+ turning sink)


@dataclass(frozen=True)
class Scenario:
    """An immutable, validated scenario. Waypoints are the interest points followed by the thermals."""

    name: str
    gliders: tuple[Glider, ...]
    interest_points: tuple[InterestPoint, ...]
    thermals: tuple[Thermal, ...]
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    aircraft: str = DEFAULT_AIRCRAFT
    path: str = "<memory>"
    origin: tuple[float, float] | None = None      # (lat, lon) of the local frame's origin, for the harness

    @property
    def waypoints(self) -> tuple[InterestPoint | Thermal, ...]:
        return self.interest_points + self.thermals

    def glider(self, glider_id: str) -> Glider:
        return next(g for g in self.gliders if g.id == glider_id)


class Table:
    """Typed reads from one TOML table, each failure a ScenarioError naming ``where.key``."""

    def __init__(self, path: Path, where: str, data: Any, schema_key: str | set[str]):
        """``schema_key`` names a table of :data:`SCHEMA`, or is the set of allowed keys itself."""
        if not isinstance(data, dict):
            raise ScenarioError(path, where, data, "must be a table")
        self.path, self.where, self.data = path, where, data
        allowed = schema_key if isinstance(schema_key, set) else SCHEMA[schema_key]
        unknown = sorted(set(data) - allowed)
        if unknown:
            raise ScenarioError(path, self._name(unknown[0]), data[unknown[0]], "unknown key")

    def _name(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def has(self, key: str) -> bool:
        return key in self.data

    def fail(self, key: str, reason: str):
        raise ScenarioError(self.path, self._name(key), self.data.get(key), reason)

    def text(self, key: str, default: str | None = None) -> str:
        if key not in self.data:
            if default is None:
                self.fail(key, "missing")
            return default
        value = self.data[key]
        if not isinstance(value, str) or not value.strip():
            self.fail(key, "must be a non-empty string")
        return value

    def number(self, key: str, default: float | None = None, minimum: float | None = None,
               positive: bool = False) -> float:
        if key not in self.data:
            if default is None:
                self.fail(key, "missing")
            return default
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, "must be a number")
        if not math.isfinite(value):
            self.fail(key, "must be finite")
        if minimum is not None and value < minimum:
            self.fail(key, f"must be >= {minimum:g}")
        if positive and value <= 0:
            self.fail(key, "must be > 0")
        return float(value)

    def optional_number(self, key: str, **limits) -> float | None:
        return self.number(key, **limits) if key in self.data else None

    def point(self, key: str) -> Point:
        value = self.data.get(key)
        if key not in self.data:
            self.fail(key, "missing")
        if (not isinstance(value, list) or len(value) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            self.fail(key, "must be [x, y] in metres")
        if not all(math.isfinite(v) for v in value):
            self.fail(key, "must be finite")
        return (float(value[0]), float(value[1]))


def _tables(path: Path, doc: dict, key: str) -> list[dict]:
    value = doc.get(key, [])
    if not isinstance(value, list):
        raise ScenarioError(path, key, value, f"must be an array of tables ([[{key}]])")
    return value


def _unique_id(path: Path, table: Table, seen: dict[str, str]) -> str:
    ident = table.text("id")
    if ident == "goal":
        table.fail("id", "'goal' is reserved for the glider's goal")
    if ident in seen:
        table.fail("id", f"duplicate id (already used by {seen[ident]})")
    seen[ident] = table.where
    return ident


def _exactly_one(table: Table, first: str, second: str) -> str:
    present = [k for k in (first, second) if table.has(k)]
    if len(present) != 1:
        where = f"{table.where}.{first}" if table.where else first
        raise ScenarioError(table.path, f"{where}|{second}", present or None,
                            f"give exactly one of {first} and {second}")
    return present[0]


def _planner(path: Path, doc: dict, aircraft: str) -> PlannerSettings:
    """[planner] settings; absent ones come from the aircraft's measured polar, else from the defaults."""
    t = Table(path, "planner", doc.get("planner", {}), "planner")
    polar = polar_defaults(aircraft)
    return PlannerSettings(
        glide_ratio=t.number("glide_ratio", polar.get("glide_ratio", DEFAULT_GLIDE_RATIO), positive=True),
        reserve_m=t.number("reserve_m", DEFAULT_RESERVE_M, minimum=0.0),
        bank_limit_deg=t.number("bank_limit_deg", polar.get("bank_limit_deg", DEFAULT_BANK_LIMIT_DEG),
                                positive=True),
        cruise_speed_mps=t.number("cruise_speed_mps", polar.get("cruise_speed_mps", DEFAULT_CRUISE_SPEED_MPS),
                                  positive=True),
        energy_model=_energy_model(t, aircraft, bool(polar)),
    )


def _energy_model(t: Table, aircraft: str, has_polar: bool) -> str:
    model = t.text("energy_model", "thesis")
    if model not in ("thesis", "turn-aware"):
        t.fail("energy_model", "must be 'thesis' or 'turn-aware'")
    if model == "turn-aware" and not has_polar:
        t.fail("energy_model", f"needs the measured polar of {aircraft!r} (run: soar polar {aircraft})")
    return model


def _glider(path: Path, t: Table, ident: str, settings: PlannerSettings) -> Glider:
    altitude = None
    if _exactly_one(t, "altitude_m", "energy_m") == "altitude_m":
        altitude = t.number("altitude_m")
        energy = (altitude - settings.reserve_m) * settings.glide_ratio
        if energy < 0:
            t.fail("altitude_m", f"below the reserve of {settings.reserve_m:g} m (negative energy)")
    else:
        energy = t.number("energy_m", minimum=0.0)
    goal_heading = t.optional_number("goal_heading_deg")
    return Glider(ident, t.point("start"), t.number("heading_deg"), t.point("goal"), energy, altitude,
                  goal_heading)


def _thermal(t: Table, ident: str, settings: PlannerSettings) -> Thermal:
    gain = None
    if _exactly_one(t, "gain_m", "energy_m") == "gain_m":
        gain = t.number("gain_m", minimum=0.0)
        energy = gain * settings.glide_ratio
    else:
        energy = t.number("energy_m", minimum=0.0)
    return Thermal(ident, t.point("at"), energy, gain)


def _origin(path: Path, head: Table) -> tuple[float, float] | None:
    if not head.has("origin"):
        return None
    t = Table(path, "scenario.origin", head.data["origin"], "origin")
    lat, lon = t.number("lat"), t.number("lon")
    if abs(lat) > 90:
        t.fail("lat", "must be within [-90, 90] degrees")
    if abs(lon) > 180:
        t.fail("lon", "must be within [-180, 180] degrees")
    return (lat, lon)


def _check_environment_keys(path: Path, doc: dict) -> None:
    """The physical sections are read by ``sim``; here only their keys are checked, so a typo fails early."""
    env = Table(path, "environment", doc.get("environment", {}), "environment")
    if env.has("wind"):
        Table(path, "environment.wind", env.data["wind"], "wind")


def parse_scenario(doc: dict, path: str | Path = "<memory>") -> Scenario:
    """Validate a parsed TOML document into a :class:`Scenario` (raises ScenarioError)."""
    path = Path(path)
    Table(path, "", doc, "root")
    head = Table(path, "scenario", doc.get("scenario", {}), "scenario")
    if "scenario" not in doc:
        raise ScenarioError(path, "scenario", None, "missing [scenario] table")
    aircraft = head.text("aircraft", DEFAULT_AIRCRAFT)
    settings = _planner(path, doc, aircraft)
    _check_environment_keys(path, doc)
    seen: dict[str, str] = {}
    gliders, ips, thermals = [], [], []
    for i, raw in enumerate(_tables(path, doc, "glider")):
        t = Table(path, f"glider[{i}]", raw, "glider")
        gliders.append(_glider(path, t, _unique_id(path, t, seen), settings))
    if not gliders:
        raise ScenarioError(path, "glider", None, "at least one [[glider]] is needed")
    for i, raw in enumerate(_tables(path, doc, "interest_point")):
        t = Table(path, f"interest_point[{i}]", raw, "interest_point")
        ips.append(InterestPoint(_unique_id(path, t, seen), t.point("at"), t.number("score", 1.0, positive=True)))
    for i, raw in enumerate(_tables(path, doc, "thermal")):
        t = Table(path, f"thermal[{i}]", raw, "thermal")
        thermals.append(_thermal(t, _unique_id(path, t, seen), settings))
    return Scenario(head.text("name"), tuple(gliders), tuple(ips), tuple(thermals), settings, aircraft, str(path),
                    _origin(path, head))


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file (raises ScenarioError, including for unreadable files)."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(path, "file", str(path), exc.strerror or "cannot be read") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(path, "toml", None, f"not valid TOML ({exc})") from None
    return parse_scenario(doc, path)
