"""Scenario model and TOML loader.

A scenario is the project's single input format: gliders with their start, heading, goal and height, interest
points to visit and thermals that add range. Everything is checked on load, so the solvers can trust it: a bad
value raises :class:`ScenarioError`, whose one-line message names the file, the field and the value.

The known keys of every table live in :data:`SCHEMA`; later stages add their sections and keys there, and any
other key is an error (a typo must never be silently ignored). The scenario is read once, here: the physics of the
air (``[environment]`` and each thermal's updraft model) is part of the model, and the simulator builds its
thermal field from it rather than from the file.
"""
from __future__ import annotations

import difflib
import math
import re
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from planner.aircraft import DEFAULT_AIRCRAFT, polar_defaults
from planner.conversions import height_of_range, range_of_height, wind_vector
from planner.flight_mechanics import DEFAULT_BANK_LIMIT_DEG

DEFAULT_GLIDE_RATIO = 20.0
DEFAULT_RESERVE_M = 30.0
DEFAULT_CRUISE_SPEED_MPS = 12.0
DEFAULT_MIN_CLIMB_MPS = 0.3      # a thermal that gives less than this at the circling radius is not worth circling
#: "physical": heights predicted in the forecast air (the default); "thesis": distance over glide ratio (the
#: thesis's bookkeeping); "turn-aware": the thesis's VSP with EPP minimising length plus turning sink
ENERGY_MODELS = ("physical", "thesis", "turn-aware")
#: [planner] risk: "points" plans the most interest points, "safe" each glider's plan of highest goal probability
RISK_MODES = ("points", "safe")
#: default strength and size of each thermal model: (strength key, strength, size key, size)
THERMAL_DEFAULTS = {"allen": ("w_star_mps", 2.0, "zi_m", 1200.0),        # mid-range of Allen's monthly means
                    "gaussian": ("peak_mps", 3.0, "radius_m", 60.0)}    # ArduPilot SITL ranges 2-5 m/s, 30-80 m
FIELD_MARGIN_M = 1000.0    # Allen's mass balance is kept over the scenario's bounding box grown by this much

#: Allowed keys of each table. Sections of later stages are added here, in one place.
SCHEMA: dict[str, set[str]] = {
    "root": {"scenario", "planner", "glider", "interest_point", "thermal", "environment", "actual_thermal",
             "landing_field", "forecast", "safety"},
    "safety": {"separation_horizontal_m", "separation_vertical_m"},
    "scenario": {"name", "aircraft", "origin"},
    "origin": {"lat", "lon"},
    "planner": {"glide_ratio", "reserve_m", "bank_limit_deg", "cruise_speed_mps", "energy_model", "ceiling_m",
                "min_climb_mps", "memory_limit_gb"},
    "glider": {"id", "start", "heading_deg", "goal", "goal_heading_deg", "altitude_m", "energy_m"},
    "interest_point": {"id", "at", "score"},
    "thermal": {"id", "at", "gain_m", "energy_m", "model", "w_star_mps", "peak_mps", "zi_m", "radius_m", "actual",
                "exists_probability", "position_sigma_m", "strength_sigma"},
    # how far the forecast may be trusted: defaults of every thermal's own keys of the same names
    "forecast": {"exists_probability", "position_sigma_m", "strength_sigma"},
    "landing_field": {"id", "at", "radius_m"},
    "environment": {"wind", "sink_mps", "area_m2", "actual"},
    # the air the flight meets where it differs from the forecast (the planner never reads these)
    "actual": {"at", "offset_m", "w_star_mps", "peak_mps", "zi_m", "radius_m", "exists"},
    "actual_thermal": {"id", "at", "model", "w_star_mps", "peak_mps", "zi_m", "radius_m"},
    "actual_environment": {"wind", "sink_mps"},
    "wind": {"from_deg", "speed_mps"},
}
SCHEMA["planner"] |= {"memory_limit_gb"}      # the planner's size guard (planner.vsp.guard)
SCHEMA["planner"] |= {"risk", "min_goal_probability"}      # risk-aware planning (planner.risk)


@dataclass(frozen=True)
class Limit:
    """A physical range: low..high in ``unit``, each end open or closed, and why it is there."""

    low: float
    high: float
    unit: str
    why: str
    low_open: bool = True
    high_open: bool = False

    def holds(self, value: float) -> bool:
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def text(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        return f"{'(' if self.low_open else '['}{self.low:g}, {self.high:g}{')' if self.high_open else ']'}{unit}"


CEILING_M = 6000.0        # every height below this: thermals top out near 5 km, and the planner has no oxygen
#: The local frame's validated range: every point within +-COORDINATE_RANGE_M of the origin in x and y. The flight
#: harness's fast geodesy (sim.geodesy) is a cubic fitted over +-20 km (FIT_RANGE_M); the 5 km between leaves room
#: for the routes' loops, the circling and an overshoot past the goal. The origin must stay within +-80 deg latitude
#: (near the poles the east-north frame and the fit degenerate).
COORDINATE_RANGE_M = 15_000.0
MIN_SEPARATION_M = 1.0     # a glider's goal this far from its start at least (a route of zero length has no shape)
ORIGIN_LAT_LIMIT_DEG = 80.0
#: The most that Allen's environmental sink may reach: the air between thermals sinks a few tenths of a m/s on a
#: real day (Allen 2006's mass balance), so a balancing area that gives more is too small for its thermals.
ALLEN_SINK_LIMIT_MPS = 1.0
#: File-name safe names (the scenario's, every id, the aircraft's): letters, digits, '.', '_', '-', no leading dot.
NAME_PATTERN = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}")
NAME_RULE = "must be 1-64 of A-Z a-z 0-9 . _ - (no leading dot): it names files and folders"

#: Physical range of every number of a scenario, in one place ("table.key"; the checks are in check_limits).
LIMITS: dict[str, Limit] = {
    "planner.glide_ratio": Limit(1.0, 80.0, "", "the best sailplanes reach ~70; at 1 a glider is a brick"),
    "planner.reserve_m": Limit(0.0, CEILING_M, "m", "below the ceiling", low_open=False, high_open=True),
    "planner.bank_limit_deg": Limit(0.0, 75.0, "deg", "the curvature bound g tan(bank)/V^2 blows up at 90 deg; "
                                    "75 deg is already 3.9 g"),
    "planner.cruise_speed_mps": Limit(3.0, 80.0, "m/s", "without a measured polar (with one: the polar's measured "
                                      "straight-flight speed range)"),
    "planner.memory_limit_gb": Limit(0.0, 4096.0, "GiB", "the planner's size guard (planner.vsp.guard)"),
    "planner.ceiling_m": Limit(0.0, CEILING_M, "m", "no climb above it; a thermal tops out below the ceiling anyway"),
    "planner.min_climb_mps": Limit(0.0, 5.0, "m/s", "the least climb worth circling; strong thermals give 2-5 m/s",
                                   low_open=False),
    "planner.min_goal_probability": Limit(0.0, 1.0, "", "a probability; 1 asks for a certain goal"),
    "glider.altitude_m": Limit(0.0, CEILING_M, "m", "start height above ground, below the ceiling"),
    "glider.energy_m": Limit(0.0, math.nan, "m", "at most glide_ratio x ceiling of range", low_open=False),
    "glider.heading_deg": Limit(-360.0, 360.0, "deg", "a compass direction", low_open=False),
    "glider.goal_heading_deg": Limit(-360.0, 360.0, "deg", "a compass direction", low_open=False),
    "thermal.gain_m": Limit(0.0, CEILING_M, "m", "a climb below the ceiling", low_open=False, high_open=True),
    "thermal.energy_m": Limit(0.0, math.nan, "m", "at most glide_ratio x ceiling of range", low_open=False),
    # A thermal's strength is also the rise rate its column leans by (wind x height / rise rate): air rising at
    # 1e-6 m/s leaned the column millions of metres downwind, and the planner ran out of memory following it.
    # Allen 2006 (NASA/TM-2006-214382) fits w* of 1-3 m/s (monthly means at Desert Rock); Stull's "An
    # Introduction to Boundary Layer Meteorology" (1988) gives w* of order 1-2 m/s, rarely beyond 5.
    "thermal.w_star_mps": Limit(0.5, 6.0, "m/s", "Allen's convective velocity: real convective days span "
                                "0.5-6 m/s (Allen 2006; Stull 1988)", low_open=False),
    "thermal.peak_mps": Limit(0.5, 10.0, "m/s", "a thermal's core: ArduPilot SITL uses 2-5 m/s, the strongest "
                              "thermals rise ~10 m/s", low_open=False),
    "thermal.zi_m": Limit(100.0, CEILING_M, "m", "mixing-layer depth (thermal top): 0.5-3 km on convective days "
                          "(Stull 1988), below the ceiling", low_open=False),
    "thermal.radius_m": Limit(10.0, 1000.0, "m", "thermal cores are 30-300 m across", low_open=False),
    "environment.sink_mps": Limit(0.0, 5.0, "m/s", "uniform sink; more and no glider stays up", low_open=False),
    "environment.area_m2": Limit(0.0, (4 * COORDINATE_RANGE_M) ** 2, "m2", "within the local frame"),
    "environment.wind.speed_mps": Limit(0.0, 30.0, "m/s", "beyond a glider's speed", low_open=False),
    "environment.wind.from_deg": Limit(-360.0, 360.0, "deg", "a compass direction", low_open=False),
    "coordinate": Limit(-COORDINATE_RANGE_M, COORDINATE_RANGE_M, "m", "the local frame's validated range",
                        low_open=False),
    "landing_field.radius_m": Limit(20.0, 1000.0, "m", "a field is a few hundred metres long; an arrival circle "
                                    "under 20 m is finer than the flight's navigation", low_open=False),
    "safety.separation_horizontal_m": Limit(5.0, 1000.0, "m", "EUROCONTROL's near mid-air collision volume is 150 m"),
    "safety.separation_vertical_m": Limit(2.0, 300.0, "m", "EUROCONTROL's near mid-air collision volume is 30 m"),
    "forecast.exists_probability": Limit(0.0, 1.0, "", "a probability", low_open=False),
    "forecast.position_sigma_m": Limit(0.0, 2 * COORDINATE_RANGE_M, "m", "within the local frame", low_open=False),
    "forecast.strength_sigma": Limit(0.0, 10.0, "", "a fraction of the forecast strength", low_open=False),
    "scenario.origin.lat": Limit(-ORIGIN_LAT_LIMIT_DEG, ORIGIN_LAT_LIMIT_DEG, "deg", "the local frame holds there",
                                 low_open=False),
}


def _printable(text: str) -> str:
    return text if text.isprintable() else repr(text)


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message is one line naming file, field and value."""

    def __init__(self, path: str | Path, field_name: str, value: Any, reason: str):
        self.path, self.field, self.value, self.reason = str(path), field_name, value, reason
        shown = repr(value)
        if len(shown) > 200:
            shown = shown[:200] + "..."
        where = "" if field_name is None else f"{_printable(str(field_name))} = {shown}: "   # None: the whole file
        super().__init__(f"{_printable(self.path)}: {where}{' '.join(str(reason).split())}")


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
    """A thermal at a known place: ``energy_m`` is the range Delta it adds (thesis 2.4.1), and the rest its
    updraft model — ``allen`` (strength w*, size and top the mixing-layer depth zi) or ``gaussian`` (strength the
    peak W, size the radius R, top an optional ceiling)."""

    id: str
    at: Point
    energy_m: float
    gain_m: float | None = None
    model: str = "allen"
    strength_mps: float = THERMAL_DEFAULTS["allen"][1]
    size_m: float = THERMAL_DEFAULTS["allen"][3]
    top_m: float = THERMAL_DEFAULTS["allen"][3]
    #: the forecast's uncertainty: the chance the thermal is there at all, the root-mean-square distance of its
    #: actual centre from ``at``, and the standard deviation of its actual strength as a fraction of the forecast
    exists_probability: float = 1.0
    position_sigma_m: float = 0.0
    strength_sigma: float = 0.0

    @property
    def rise_rate_mps(self) -> float:
        """Speed at which the thermal's air rises: its centre leans downwind by wind * z / rise rate (drift)."""
        return self.strength_mps


#: the forecast's uncertainty keys of a thermal (and of ``[forecast]``) with their defaults: a certain forecast
FORECAST_DEFAULTS = {"exists_probability": 1.0, "position_sigma_m": 0.0, "strength_sigma": 0.0}
DEFAULT_FIELD_RADIUS_M = 100.0


@dataclass(frozen=True)
class LandingField:
    """A place where a glider may land safely: arriving over it within ``radius_m`` of ``at`` is a landing
    there rather than a landout."""

    id: str
    at: Point
    radius_m: float = DEFAULT_FIELD_RADIUS_M


@dataclass(frozen=True)
class Environment:
    """The air between the thermals: a uniform wind (east, north components, m/s), a uniform sink, and the
    area over which Allen's environmental sink balances the updrafts (None: no balance)."""

    wind_mps: tuple[float, float] = (0.0, 0.0)
    sink_mps: float = 0.0
    area_m2: float | None = None


@dataclass(frozen=True)
class ActualAir:
    """The air the flight meets: the forecast thermals as they turned out (moved, stronger or weaker, or gone),
    thermals the forecast missed, and the wind. Only the flight's physics and the scoring after the flight read
    it; the planner and the autopilot know the forecast (``Scenario.thermals`` and ``Scenario.environment``)."""

    thermals: tuple[Thermal, ...]
    environment: Environment
    missing: tuple[str, ...] = ()      # forecast thermals that do not exist

    def thermal(self, thermal_id: str) -> Thermal | None:
        return next((t for t in self.thermals if t.id == thermal_id), None)


@dataclass(frozen=True)
class PlannerSettings:
    """How to plan: ``cruise_speed_mps`` is the polar's best-glide speed unless the scenario fixes it; under the
    physical model each leg is then flown at its speed to fly (``speed_to_fly``), else at the fixed speed."""

    glide_ratio: float = DEFAULT_GLIDE_RATIO
    reserve_m: float = DEFAULT_RESERVE_M
    bank_limit_deg: float = DEFAULT_BANK_LIMIT_DEG
    cruise_speed_mps: float = DEFAULT_CRUISE_SPEED_MPS
    energy_model: str = "thesis"        # one of ENERGY_MODELS ("thesis" for scenarios built in code)
    speed_to_fly: bool = False          # each leg at the polar's best ground glide in its wind
    ceiling_m: float = math.inf         # no climb above this height (besides each thermal's own top)
    min_climb_mps: float = DEFAULT_MIN_CLIMB_MPS
    memory_limit_gb: float | None = None    # the size guard's limit (None: COOPSOAR_MEMORY_LIMIT_GB, else 2 GiB)
    risk: str = "points"                    # one of RISK_MODES
    min_goal_probability: float | None = None   # each glider's goal probability at least this (None: no floor)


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
    environment: Environment = field(default_factory=Environment)
    actual: ActualAir | None = None                 # None: the air is as forecast
    landing_fields: tuple[LandingField, ...] = ()
    #: ``[safety]``: the separation volume (horizontal, vertical m) in place of the aircraft's (None: its own)
    separation_m: tuple[float, float] | None = None

    @property
    def actual_air(self) -> ActualAir:
        """The air the flight meets (the forecast, unless the scenario says otherwise)."""
        return self.actual if self.actual is not None else ActualAir(self.thermals, self.environment)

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
            close = difflib.get_close_matches(str(unknown[0]), sorted(allowed), n=1)
            raise ScenarioError(path, self._name(unknown[0]), data[unknown[0]],
                                "unknown key" + (f" (did you mean {close[0]!r}?)" if close else ""))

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
    model = _energy_model(t, aircraft, bool(polar))
    return PlannerSettings(
        glide_ratio=t.number("glide_ratio", polar.get("glide_ratio", DEFAULT_GLIDE_RATIO), positive=True),
        reserve_m=t.number("reserve_m", DEFAULT_RESERVE_M, minimum=0.0),
        bank_limit_deg=t.number("bank_limit_deg", polar.get("bank_limit_deg", DEFAULT_BANK_LIMIT_DEG),
                                positive=True),
        cruise_speed_mps=t.number("cruise_speed_mps", polar.get("cruise_speed_mps", DEFAULT_CRUISE_SPEED_MPS),
                                  positive=True),
        energy_model=model,
        speed_to_fly=model == "physical" and not t.has("cruise_speed_mps"),
        ceiling_m=t.number("ceiling_m", math.inf, positive=True),
        min_climb_mps=t.number("min_climb_mps", DEFAULT_MIN_CLIMB_MPS, minimum=0.0),
    )


def _risk(t: Table, settings: PlannerSettings) -> PlannerSettings:
    """[planner] risk and min_goal_probability (planner.risk)."""
    risk = t.text("risk", "points")
    if risk not in RISK_MODES:
        t.fail("risk", f"must be one of {', '.join(RISK_MODES)}")
    floor = t.optional_number("min_goal_probability")
    _within(t, "min_goal_probability", floor, LIMITS["planner.min_goal_probability"])
    return replace(settings, risk=risk, min_goal_probability=floor)


def _memory_limit(t: Table, settings: PlannerSettings) -> PlannerSettings:
    from dataclasses import replace

    limit = t.optional_number("memory_limit_gb")
    _within(t, "memory_limit_gb", limit, LIMITS["planner.memory_limit_gb"])
    return replace(settings, memory_limit_gb=limit)


def _energy_model(t: Table, aircraft: str, has_polar: bool) -> str:
    model = t.text("energy_model", "physical" if has_polar else "thesis")
    if model not in ENERGY_MODELS:
        t.fail("energy_model", f"must be one of {', '.join(ENERGY_MODELS)}")
    if model != "thesis" and not has_polar:
        t.fail("energy_model", f"needs the measured polar of {aircraft!r} (run: soar polar {aircraft})")
    return model


def _glider(path: Path, t: Table, ident: str, settings: PlannerSettings) -> Glider:
    altitude = None
    if _exactly_one(t, "altitude_m", "energy_m") == "altitude_m":
        altitude = t.number("altitude_m")
        energy = range_of_height(altitude, settings.reserve_m, settings.glide_ratio)
        if energy < 0:
            t.fail("altitude_m", f"below the reserve of {settings.reserve_m:g} m (negative energy)")
    else:
        energy = t.number("energy_m", minimum=0.0)
    goal_heading = t.optional_number("goal_heading_deg")
    return Glider(ident, t.point("start"), t.number("heading_deg"), t.point("goal"), energy, altitude,
                  goal_heading)


def _thermal(t: Table, ident: str, settings: PlannerSettings, forecast: dict[str, float]) -> Thermal:
    gain = None
    if _exactly_one(t, "gain_m", "energy_m") == "gain_m":
        gain = t.number("gain_m", minimum=0.0)
        energy = gain * settings.glide_ratio
    else:
        energy = t.number("energy_m", minimum=0.0)
    model, strength, size, top = _thermal_physics(t)
    if gain is not None and gain >= top:
        t.fail("gain_m", f"must be below the thermal's top zi_m = {top:g} m")
    uncertainty = {key: t.number(key, default) for key, default in forecast.items()}
    return Thermal(ident, t.point("at"), energy, gain, model, strength, size, top, **uncertainty)


def _forecast(path: Path, doc: dict) -> dict[str, float]:
    """[forecast]: the uncertainty every thermal has unless it gives its own (default: a certain forecast)."""
    t = Table(path, "forecast", doc.get("forecast", {}), "forecast")
    return {key: t.number(key, default) for key, default in FORECAST_DEFAULTS.items()}


def _landing_field(t: Table, ident: str) -> LandingField:
    if not t.has("at"):
        t.fail("at", 'missing: give at = [x, y] or waypoint = "NAME" (of the [scenario] waypoints file)')
    return LandingField(ident, t.point("at"), t.number("radius_m", DEFAULT_FIELD_RADIUS_M))


def _thermal_physics(t: Table) -> tuple[str, float, float, float]:
    """(model, strength, size, top) of a thermal's updraft model; keys of the other model are errors."""
    model = t.text("model", "allen")
    if model not in THERMAL_DEFAULTS:
        t.fail("model", "must be 'allen' or 'gaussian'")
    other = "gaussian" if model == "allen" else "allen"
    strength_key, strength, size_key, size = THERMAL_DEFAULTS[model]
    for key in THERMAL_DEFAULTS[other][0::2]:
        if t.has(key) and key != "zi_m":
            t.fail(key, f"belongs to the {other} model ({model} takes {strength_key} and {size_key})")
    strength = t.number(strength_key, strength, positive=True)
    size = t.number(size_key, size, positive=True)
    top = size if model == "allen" else t.number("zi_m", math.inf, positive=True)
    return model, strength, size, top


def _environment(path: Path, doc: dict, points: list[Point]) -> Environment:
    """[environment]: wind blowing *from* a compass direction, uniform sink, Allen's balancing area (default:
    the bounding box of the thermals, starts and goals grown by FIELD_MARGIN_M)."""
    env = Table(path, "environment", doc.get("environment", {}), "environment")
    area = env.number("area_m2", default=_bounding_area(points), positive=True)
    return Environment(_wind(env, (0.0, 0.0)), env.number("sink_mps", default=0.0, minimum=0.0), area)


def _wind(env: Table, default: tuple[float, float]) -> tuple[float, float]:
    if not env.has("wind"):
        return default
    w = Table(env.path, env._name("wind"), env.data["wind"], "wind")
    return wind_vector(w.number("from_deg"), w.number("speed_mps", minimum=0.0))


# --- the actual air -----------------------------------------------------------------------------------------
def _actual_air(path: Path, doc: dict, thermals: list[Thermal], environment: Environment,
                seen: dict[str, str]) -> ActualAir | None:
    """The air the flight meets, from each thermal's ``actual = {...}``, the ``[[actual_thermal]]`` tables and
    ``[environment.actual]``; None when the scenario has none of them (the air is as forecast)."""
    raw_env = doc.get("environment", {}).get("actual") if isinstance(doc.get("environment"), dict) else None
    changed = [i for i, raw in enumerate(doc.get("thermal", [])) if "actual" in raw]
    if raw_env is None and not changed and "actual_thermal" not in doc:
        return None
    actual, missing = [], []
    for i, (raw, forecast) in enumerate(zip(doc.get("thermal", []), thermals)):
        if "actual" not in raw:
            actual.append(forecast)
            continue
        turned_out = _actual_thermal(Table(path, f"thermal[{i}].actual", raw["actual"], "actual"), forecast)
        if turned_out is None:
            missing.append(forecast.id)
        else:
            actual.append(turned_out)
    for i, raw in enumerate(_tables(path, doc, "actual_thermal")):
        t = Table(path, f"actual_thermal[{i}]", raw, "actual_thermal")
        model, strength, size, top = _thermal_physics(t)
        actual.append(Thermal(_unique_id(path, t, seen), t.point("at"), 0.0, None, model, strength, size, top))
    env = environment
    if raw_env is not None:
        t = Table(path, "environment.actual", raw_env, "actual_environment")
        env = Environment(_wind(t, environment.wind_mps), t.number("sink_mps", environment.sink_mps, minimum=0.0),
                          environment.area_m2)
    return ActualAir(tuple(actual), env, tuple(missing))


def _actual_thermal(t: Table, forecast: Thermal) -> Thermal | None:
    """A forecast thermal as it turned out: ``exists = false`` (None), else moved (``at``, or ``offset_m``
    from the forecast place) and with its own strength and size where given."""
    exists = t.data.get("exists", True)
    if not isinstance(exists, bool):
        t.fail("exists", "must be true or false")
    if not exists:
        others = sorted(set(t.data) - {"exists"})
        if others:
            t.fail(others[0], "a thermal that does not exist has no other actual values")
        return None
    if t.has("at") and t.has("offset_m"):
        t.fail("offset_m", "give at most one of at and offset_m")
    at = forecast.at
    if t.has("at"):
        at = t.point("at")
    elif t.has("offset_m"):
        dx, dy = t.point("offset_m")
        at = (forecast.at[0] + dx, forecast.at[1] + dy)
    strength_key, _, size_key, _ = THERMAL_DEFAULTS[forecast.model]
    for key in set(t.data) & ({"w_star_mps", "peak_mps", "zi_m", "radius_m"} - {strength_key, size_key, "zi_m"}):
        t.fail(key, f"belongs to the other thermal model (this one is {forecast.model})")
    strength = t.number(strength_key, forecast.strength_mps, positive=True)
    size = t.number(size_key, forecast.size_m, positive=True)
    top = size if forecast.model == "allen" else t.number("zi_m", forecast.top_m, positive=True)
    return replace(forecast, at=at, strength_mps=strength, size_m=size, top_m=top)


def _bounding_area(points: list[Point]) -> float:
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    if not points:
        return (2 * FIELD_MARGIN_M) ** 2
    return (max(xs) - min(xs) + 2 * FIELD_MARGIN_M) * (max(ys) - min(ys) + 2 * FIELD_MARGIN_M)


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


def parse_scenario(doc: dict, path: str | Path = "<memory>") -> Scenario:
    """Validate a parsed TOML document into a :class:`Scenario` (raises ScenarioError)."""
    path = Path(path)
    Table(path, "", doc, "root")
    head = Table(path, "scenario", doc.get("scenario", {}), "scenario")
    if "scenario" not in doc:
        raise ScenarioError(path, "scenario", None, "missing [scenario] table")
    aircraft = head.text("aircraft", DEFAULT_AIRCRAFT)
    settings = _planner(path, doc, aircraft)
    settings = _memory_limit(Table(path, "planner", doc.get("planner", {}), "planner"), settings)
    settings = _risk(Table(path, "planner", doc.get("planner", {}), "planner"), settings)
    seen: dict[str, str] = {}
    gliders, ips, thermals, fields = [], [], [], []
    forecast = _forecast(path, doc)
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
        thermals.append(_thermal(t, _unique_id(path, t, seen), settings, forecast))
    for i, raw in enumerate(_tables(path, doc, "landing_field")):
        t = Table(path, f"landing_field[{i}]", raw, "landing_field")
        fields.append(_landing_field(t, _unique_id(path, t, seen)))
    points = [t.at for t in thermals] + [g.start for g in gliders] + [g.goal for g in gliders]
    environment = _environment(path, doc, points)
    scenario = Scenario(head.text("name"), tuple(gliders), tuple(ips), tuple(thermals), settings, aircraft,
                        str(path), _origin(path, head), environment,
                        _actual_air(path, doc, thermals, environment, seen), tuple(fields), _safety(path, doc))
    check_limits(path, doc, scenario)
    return scenario


def _safety(path: Path, doc: dict) -> tuple[float, float] | None:
    """``[safety]``: both separation distances, within their ranges, or neither (the aircraft's own)."""
    if "safety" not in doc:
        return None
    t = Table(path, "safety", doc["safety"], "safety")
    distances = (t.number("separation_horizontal_m"), t.number("separation_vertical_m"))
    for key, value in zip(("separation_horizontal_m", "separation_vertical_m"), distances):
        _within(t, key, value, LIMITS[f"safety.{key}"])
    return distances


# --- physical ranges (LIMITS) -------------------------------------------------------------------------------
def _within(t: Table, key: str, value: float | None, limit: Limit, high: float | None = None) -> None:
    if value is None:
        return
    limit = limit if high is None else Limit(limit.low, high, limit.unit, limit.why, limit.low_open, limit.high_open)
    if not limit.holds(value):
        t.fail(key, f"must be within {limit.text()} ({limit.why})")


def _name(t: Table, key: str, value: str) -> None:
    if not NAME_PATTERN.fullmatch(value):
        t.fail(key, NAME_RULE)


def _coordinates(t: Table, key: str) -> None:
    limit = LIMITS["coordinate"]
    if not all(limit.holds(v) for v in t.data[key]):
        t.fail(key, f"must be within {limit.text()} of the origin in x and y ({limit.why})")


def _speed_range(aircraft: str) -> tuple[float, float] | None:
    """The straight-flight speed range measured in the aircraft's polar (None without a polar)."""
    from planner.aircraft import polar_file, polar_speed_range

    return polar_speed_range(aircraft) if polar_file(aircraft).exists() else None


def check_limits(path: Path, doc: dict, scenario: Scenario) -> None:
    """Every value of a parsed scenario within its physical range (:data:`LIMITS`), every name file-name safe
    (raises ScenarioError naming file, field and value)."""
    head = Table(path, "scenario", doc["scenario"], "scenario")
    _name(head, "name", scenario.name)
    if head.has("aircraft"):
        _name(head, "aircraft", scenario.aircraft)
    if scenario.origin is not None:
        _within(Table(path, "scenario.origin", head.data["origin"], "origin"), "lat", scenario.origin[0],
                LIMITS["scenario.origin.lat"])
    s = scenario.planner
    t = Table(path, "planner", doc.get("planner", {}), "planner")
    for key in ("glide_ratio", "reserve_m", "bank_limit_deg", "min_climb_mps"):
        _within(t, key, getattr(s, key), LIMITS[f"planner.{key}"])
    if math.isfinite(s.ceiling_m):
        _within(t, "ceiling_m", s.ceiling_m, LIMITS["planner.ceiling_m"])
        _ceiling_above_the_starts(t, scenario)
    speeds = _speed_range(scenario.aircraft)
    if speeds is None:
        _within(t, "cruise_speed_mps", s.cruise_speed_mps, LIMITS["planner.cruise_speed_mps"])
    elif not speeds[0] - 1e-9 <= s.cruise_speed_mps <= speeds[1] + 1e-9:
        t.fail("cruise_speed_mps", f"must be within the measured straight-flight range [{speeds[0]:.2f}, "
                                   f"{speeds[1]:.2f}] m/s of {scenario.aircraft}'s polar")
    energy_high = s.glide_ratio * CEILING_M
    for i, (raw, glider) in enumerate(zip(doc["glider"], scenario.gliders)):
        g = Table(path, f"glider[{i}]", raw, "glider")
        _name(g, "id", glider.id)
        for key in ("start", "goal"):
            _coordinates(g, key)
        _within(g, "altitude_m", glider.altitude_m, LIMITS["glider.altitude_m"])
        if g.has("energy_m"):
            _within(g, "energy_m", glider.energy_m, LIMITS["glider.energy_m"], energy_high)
        _within(g, "heading_deg", glider.heading_deg, LIMITS["glider.heading_deg"])
        _within(g, "goal_heading_deg", glider.goal_heading_deg, LIMITS["glider.goal_heading_deg"])
    for i, (raw, point) in enumerate(zip(doc.get("interest_point", []), scenario.interest_points)):
        p = Table(path, f"interest_point[{i}]", raw, "interest_point")
        _name(p, "id", point.id)
        _coordinates(p, "at")
    for i, (raw, thermal) in enumerate(zip(doc.get("thermal", []), scenario.thermals)):
        h = Table(path, f"thermal[{i}]", raw, "thermal")
        _name(h, "id", thermal.id)
        _coordinates(h, "at")
        _within(h, "gain_m", thermal.gain_m, LIMITS["thermal.gain_m"])
        if h.has("energy_m"):
            _within(h, "energy_m", thermal.energy_m, LIMITS["thermal.energy_m"], energy_high)
        strength, size = THERMAL_DEFAULTS[thermal.model][0::2]
        _within(h, strength, thermal.strength_mps, LIMITS[f"thermal.{strength}"])
        _within(h, size, thermal.size_m, LIMITS[f"thermal.{size}"])
        if thermal.model == "gaussian" and math.isfinite(thermal.top_m):
            _within(h, "zi_m", thermal.top_m, LIMITS["thermal.zi_m"])
        for key in FORECAST_DEFAULTS:
            if h.has(key):
                _within(h, key, getattr(thermal, key), LIMITS[f"forecast.{key}"])
    _landing_field_limits(path, doc, scenario)
    env = Table(path, "environment", doc.get("environment", {}), "environment")
    _within(env, "sink_mps", scenario.environment.sink_mps, LIMITS["environment.sink_mps"])
    _within(env, "area_m2", scenario.environment.area_m2, LIMITS["environment.area_m2"])
    _balancing_area(path, env, scenario)
    if env.has("wind"):
        w = Table(path, "environment.wind", env.data["wind"], "wind")
        for key in ("speed_mps", "from_deg"):
            _within(w, key, w.data[key], LIMITS[f"environment.wind.{key}"])
    _actual_limits(path, doc)
    _separations(path, doc, scenario)


def _landing_field_limits(path: Path, doc: dict, scenario: Scenario) -> None:
    """[forecast]'s values and every landing field's name, place and radius within their ranges."""
    forecast = Table(path, "forecast", doc.get("forecast", {}), "forecast")
    for key in FORECAST_DEFAULTS:
        if forecast.has(key):
            _within(forecast, key, forecast.data[key], LIMITS[f"forecast.{key}"])
    for i, (raw, landing) in enumerate(zip(doc.get("landing_field", []), scenario.landing_fields)):
        f = Table(path, f"landing_field[{i}]", raw, "landing_field")
        _name(f, "id", landing.id)
        _coordinates(f, "at")
        _within(f, "radius_m", landing.radius_m, LIMITS["landing_field.radius_m"])


def _ceiling_above_the_starts(t: Table, scenario: Scenario) -> None:
    """No glider starts above the ceiling, and the reserve is below it: no climb above the ceiling is possible,
    so a start above it is a height the glider cannot have."""
    s = scenario.planner
    if s.reserve_m >= s.ceiling_m:
        t.fail("ceiling_m", f"must be above the reserve_m of {s.reserve_m:g} m")
    for i, glider in enumerate(scenario.gliders):
        start = glider.altitude_m if glider.altitude_m is not None else \
            height_of_range(glider.energy_m, s.reserve_m, s.glide_ratio)
        if start > s.ceiling_m:
            t.fail("ceiling_m", f"must be at least glider[{i}]'s start height of {start:g} m (no glider starts "
                                "above the ceiling)")


def _balancing_area(path: Path, env: Table, scenario: Scenario) -> None:
    """Allen's mass balance spreads the lift of the updrafts as sink over the rest of ``area_m2``: an area the
    thermals nearly fill makes that sink absurd (an area of 1 m2 sank the air at 8,539 m/s), so the sink it gives,
    in the forecast air and in the actual, is held to ALLEN_SINK_LIMIT_MPS."""
    from planner.air import ThermalField  # local: planner.air builds on this module

    area = scenario.environment.area_m2
    for thermals in (scenario.thermals, scenario.actual_air.thermals):
        tops = [t.size_m for t in thermals if t.model == "allen"]
        if area is None or not tops:
            continue
        heights = [float(z) for z in range(int(max(tops)) + 1)]
        sink = -float(ThermalField(list(thermals), area_m2=area).allen_environment_sink(heights).min())
        if sink > ALLEN_SINK_LIMIT_MPS:
            given = "" if env.has("area_m2") else " (the default: the bounding box grown by FIELD_MARGIN_M; give one)"
            raise ScenarioError(path, "environment.area_m2", area,
                                f"too small for its thermals{given}: Allen's mass balance would sink the air "
                                f"between them at {sink:.3g} m/s, beyond {ALLEN_SINK_LIMIT_MPS:g} m/s (a few "
                                "tenths on real days)")


def _actual_limits(path: Path, doc: dict) -> None:
    """The actual air's values within the same physical ranges as the forecast's."""
    tables = [(f"thermal[{i}].actual", raw["actual"], "actual") for i, raw in enumerate(doc.get("thermal", []))
              if "actual" in raw]
    tables += [(f"actual_thermal[{i}]", raw, "actual_thermal") for i, raw in enumerate(doc.get("actual_thermal", []))]
    for where, raw, schema in tables:
        t = Table(path, where, raw, schema)
        if schema == "actual_thermal":
            _name(t, "id", raw["id"])
        for key in ("at", "offset_m"):
            if t.has(key):
                _coordinates(t, key)
        for key in ("w_star_mps", "peak_mps", "zi_m", "radius_m"):
            if t.has(key):
                _within(t, key, raw[key], LIMITS[f"thermal.{key}"])
    env = doc.get("environment", {}).get("actual")
    if env is not None and "wind" in env:
        w = Table(path, "environment.actual.wind", env["wind"], "wind")
        for key in ("speed_mps", "from_deg"):
            _within(w, key, w.data[key], LIMITS[f"environment.wind.{key}"])


def _separations(path: Path, doc: dict, scenario: Scenario) -> None:
    """Every leg a route could have is at least MIN_SEPARATION_M long: between a glider's start, its goal and
    the waypoints (a leg of zero length has no direction, and its PH curve no shape)."""
    points = [("interest_point", i, "at", p.at) for i, p in enumerate(scenario.interest_points)]
    points += [("thermal", i, "at", t.at) for i, t in enumerate(scenario.thermals)]
    pairs = [(a, b) for k, a in enumerate(points) for b in points[:k]]
    for i, glider in enumerate(scenario.gliders):
        start, goal = ("glider", i, "start", glider.start), ("glider", i, "goal", glider.goal)
        pairs += [(goal, start)] + [(p, start) for p in points] + [(p, goal) for p in points]
    for (schema, i, key, at), (other_schema, j, other_key, other) in pairs:
        if math.dist(at, other) < MIN_SEPARATION_M:
            Table(path, f"{schema}[{i}]", doc[schema][i], schema).fail(
                key, f"must be at least {MIN_SEPARATION_M:g} m from {other_schema}[{j}].{other_key} {list(other)}")


def read_document(path: str | Path) -> dict:
    """A scenario file's TOML document, unvalidated (raises ScenarioError on unreadable files)."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(path, "file", str(path), exc.strerror or "cannot be read") from None
    except UnicodeDecodeError:
        raise ScenarioError(path, "file", str(path), "not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(path, None, None, f"not valid TOML ({exc})") from None
    except ValueError as exc:                       # a NUL in the path
        raise ScenarioError(path, "file", str(path), f"cannot be read ({exc})") from None


def load_scenario(path: str | Path, preprocess=None) -> Scenario:
    """Read and validate a scenario TOML file (raises ScenarioError, including for unreadable files).
    ``preprocess(document, path)`` may rewrite the document first: the application resolves SeeYou waypoint
    names with it (``soar.formats.cup.load_scenario``), which the planner cannot, having no geodesy."""
    doc = read_document(path)
    return parse_scenario(preprocess(doc, Path(path)) if preprocess else doc, path)
