"""SeeYou CUP waypoint files, read and written with aerofiles, and their points in the scenario's local frame.

Why CUP: pilots keep turnpoints in it (SeeYou, XCSoar, LXNav), so a scenario can name its points from such a
file (``[scenario] waypoints = "file.cup"``, ``waypoint = "NAME"``) instead of giving local metres, and take
its landable waypoints as landing fields (``[scenario] cup_landables = true``).

CUP stores thousandths of a minute: a point moves by up to 0.93 m in latitude and 0.74 m in longitude at 37°
(0.5e-3 minute) when it goes through a file. Coordinates are rounded onto that grid here before aerofiles
formats them, because its formatter prints ``60.000`` minutes for values just below a whole degree.
"""
from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import pymap3d
from aerofiles.errors import ParserError
from aerofiles.seeyou import Reader, Writer
from aerofiles.seeyou.common import WaypointStyle

#: CUP style of each kind of scenario point (CUP has no thermal style: a cooling tower is the classic trigger)
STYLE_OF_KIND = {"interest_point": WaypointStyle.NORMAL, "thermal": WaypointStyle.COOL_TOWER,
                 "start": WaypointStyle.GLIDERSITE, "goal": WaypointStyle.AIRFIELD_GRASS,
                 "landing_field": WaypointStyle.OUTLANDING}
#: SeeYou's styles of the places a glider can land: grass airfield, outlanding field, gliding site, paved airfield
LANDABLE_STYLES = {WaypointStyle.AIRFIELD_GRASS, WaypointStyle.OUTLANDING, WaypointStyle.GLIDERSITE,
                   WaypointStyle.AIRFIELD_SOLID}
#: the scenario tables whose ``waypoint = "NAME"`` stands in for ``at``
NAMED_SECTIONS = ("interest_point", "thermal", "landing_field")


class CupError(ValueError):
    """A CUP file that cannot serve a scenario: unreadable, a duplicate name, or a name that is not there.
    The message is one line naming the file, for the CLI's exit status 2."""


class CupPoint(NamedTuple):
    name: str
    code: str
    lat: float
    lon: float
    elevation_m: float
    style: int = WaypointStyle.NORMAL


def read_cup(path) -> dict[str, tuple[float, float, float]]:
    """``{name: (lat, lon, elevation_m)}`` of a CUP file's waypoints (its task section is ignored).

    Elevations in feet are converted; a missing elevation is 0. A repeated name is an error: a scenario that
    names it could not say which point it means.
    """
    return _points(path, _waypoints(path))


def _waypoints(path) -> list[dict]:
    """aerofiles' waypoint records of a CUP file (name, latitude, longitude, elevation, style, ...)."""
    path = Path(path)
    lines = _LineCounter()
    try:
        with open(path, encoding="utf-8-sig", newline="") as fp:
            waypoints = _StrictReader().read(lines.of(fp))["waypoints"]
    except OSError as error:
        raise CupError(f"{path}: cannot read the CUP file: {error}") from error
    except (ParserError, ValueError, IndexError) as error:
        raise CupError(f"{path}:{lines.number}: cannot read the CUP file: {error}") from error
    return waypoints


def _points(path, waypoints: list[dict]) -> dict[str, tuple[float, float, float]]:
    points: dict[str, tuple[float, float, float]] = {}
    for w in waypoints:
        if w["name"] in points:
            raise CupError(f"{path}: waypoint name {w['name']!r} appears more than once")
        points[w["name"]] = (w["latitude"], w["longitude"], _metres(w["elevation"]))
    return points


class _LineCounter:
    """The number of the last line the CSV reader took from a file (a CUP row is one line), for errors."""

    def __init__(self):
        self.number = 0

    def of(self, fp):
        for self.number, line in enumerate(fp, start=1):
            yield line


class _StrictReader(Reader):
    """aerofiles' reader, refusing minutes of 60 or more (it reads 3675.000N as 37.25 degrees)."""

    def decode_latitude(self, latitude):
        value = super().decode_latitude(latitude)         # its own format check first
        _check_minutes(latitude, 2, "latitude")
        return value

    def decode_longitude(self, longitude):
        value = super().decode_longitude(longitude)         # its own format check first
        _check_minutes(longitude, 3, "longitude")
        return value


def _check_minutes(text: str, degree_digits: int, what: str) -> None:
    """``text`` has passed aerofiles' pattern (degrees, minutes with decimals, a hemisphere letter)."""
    minutes = float(text.strip()[degree_digits:-1])
    if not 0.0 <= minutes < 60.0:
        raise ParserError(f"{what} {text.strip()!r}: minutes {minutes:g} must be below 60")


def _metres(elevation: dict) -> float:
    value = elevation.get("value")
    if value is None:
        return 0.0
    return value * 0.3048 if (elevation.get("unit") or "m").lower() == "ft" else value


def _on_grid(value: float) -> float:
    """The coordinate rounded to a thousandth of a minute, the CUP precision."""
    return round(value * 60000.0) / 60000.0


def write_cup(path, points: list[CupPoint | tuple]) -> Path:
    """Write ``(name, code, lat, lon, elevation_m, style)`` points as a CUP file (style: a ``WaypointStyle``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    seen: set[str] = set()
    with open(path, "wb") as fp:
        writer = Writer(fp)
        for p in (CupPoint(*q) for q in points):
            if p.name in seen or '"' in p.name + p.code:
                raise CupError(f"{path}: waypoint name {p.name!r} is repeated or has a double quote")
            seen.add(p.name)
            writer.write_waypoint(p.name, p.code, "", _on_grid(p.lat), _on_grid(p.lon),
                                  elevation=(round(p.elevation_m, 1), "m"), style=int(p.style))
    return path


def resolve_waypoints(cup_points: dict[str, tuple[float, float, float]],
                      origin_lat_lon: tuple[float, float]) -> dict[str, tuple[float, float]]:
    """Each CUP point in the local frame: ``{name: (x east, y north)}`` in metres around the scenario origin.

    pymap3d's exact ENU (the same ellipsoid as ``sim.geodesy.LocalFrame.to_geodetic``), heights ignored: the
    scenario is planar.
    """
    lat0, lon0 = origin_lat_lon
    out = {}
    for name, (lat, lon, _) in cup_points.items():
        east, north, _ = pymap3d.geodetic2enu(lat, lon, 0.0, lat0, lon0, 0.0)
        out[name] = (float(east), float(north))
    return out


def lookup(resolved: dict[str, tuple[float, float]], name: str, path, where: str) -> tuple[float, float]:
    """The local point of ``name``, or a one-line error naming the scenario file, the field and the name."""
    try:
        return resolved[name]
    except KeyError:
        raise CupError(f"{path}: {where}: waypoint {name!r} is not in the CUP file") from None


def scenario_points(scenario, to_geodetic: Callable[[float, float, float], tuple[float, float, float]],
                    elevation_m: float = 0.0) -> list[CupPoint]:
    """The points of a scenario (``planner.scenario.Scenario``) as CUP points, for ``soar export-waypoints``.

    Names are the scenario ids, and ``<glider>-start`` / ``<glider>-goal`` for the gliders' ends, so that the
    file can be named back from the same scenario with ``waypoint = "NAME"``.
    """
    def point(name, kind, xy):
        lat, lon, _ = to_geodetic(float(xy[0]), float(xy[1]), 0.0)
        return CupPoint(name, name[:8], lat, lon, elevation_m, STYLE_OF_KIND[kind])

    out = []
    for g in scenario.gliders:
        out += [point(f"{g.id}-start", "start", g.start), point(f"{g.id}-goal", "goal", g.goal)]
    out += [point(p.id, "interest_point", p.at) for p in scenario.interest_points]
    out += [point(t.id, "thermal", t.at) for t in scenario.thermals]
    out += [point(f.id, "landing_field", f.at) for f in scenario.landing_fields]
    return out


def resolve_document(doc: dict, scenario_path, default_origin: tuple[float, float]) -> dict:
    """A parsed scenario TOML with every CUP name replaced by local metres, ready for the usual validation.

    ``[scenario] waypoints = "file.cup"`` (relative to the scenario file) names the file; ``waypoint = "NAME"``
    stands in for ``at`` in ``[[interest_point]]``, ``[[thermal]]`` and ``[[landing_field]]``, and
    ``start = { waypoint = "NAME" }`` / ``goal = { waypoint = "NAME" }`` for a glider's pair;
    ``cup_landables = true`` adds a ``[[landing_field]]`` for each landable waypoint (``landable_fields``). The
    result has ``at`` / ``start`` / ``goal`` pairs and no ``waypoints`` or ``cup_landables`` key, so every reader
    of the TOML (scenario loader, thermal field, batch derivation) can call this first and stay as it is.
    Errors are one-line ``CupError``s naming the scenario file and the field.
    """
    if not _shaped(doc):
        return doc                          # the scenario reader reports what is wrong with it
    head = dict(doc.get("scenario", {}))
    cup_name = head.pop("waypoints", None)
    landables = head.pop("cup_landables", False)
    if not isinstance(landables, bool):
        raise CupError(f"{scenario_path}: scenario.cup_landables = {landables!r}: must be true or false")
    uses = _named_fields(doc) + (["scenario.cup_landables"] if landables else [])
    if cup_name is None:
        if uses:
            raise CupError(f"{scenario_path}: {uses[0]}: a waypoint name needs [scenario] waypoints = \"file.cup\"")
        return doc if "cup_landables" not in doc.get("scenario", {}) else dict(doc, scenario=head)
    origin = head.get("origin")
    origin = (origin["lat"], origin["lon"]) if isinstance(origin, dict) else default_origin
    cup_path = Path(scenario_path).parent / str(cup_name)
    waypoints = _waypoints(cup_path)
    local = resolve_waypoints(_points(cup_path, waypoints), origin)
    out = dict(doc, scenario=head)
    for section in NAMED_SECTIONS:
        out[section] = [_resolve_point(scenario_path, f"{section}[{i}]", t, local)
                        for i, t in enumerate(doc.get(section, []))]
    if landables:
        out["landing_field"] += landable_fields(doc, waypoints, local)
    out["glider"] = [_resolve_glider(scenario_path, i, g, local) for i, g in enumerate(doc.get("glider", []))]
    return {k: v for k, v in out.items() if v != [] or k in doc}


def landable_fields(doc: dict, waypoints: list[dict], local: dict[str, tuple[float, float]]) -> list[dict]:
    """A ``[[landing_field]]`` table (default radius) for each landable waypoint of the CUP file (SeeYou styles
    2-5) within the local frame's range, except those a ``[[landing_field]]`` of the scenario already names. Ids
    are the names made file-name safe, numbered on where that gives an id the scenario already has."""
    from planner import COORDINATE_RANGE_M

    named = {t.get("waypoint") for t in doc.get("landing_field", [])}
    taken = {t.get("id") for s in ("glider", *NAMED_SECTIONS) for t in doc.get(s, [])}
    fields = []
    for w in waypoints:
        x, y = local[w["name"]]
        if (w["style"] not in LANDABLE_STYLES or w["name"] in named
                or max(abs(x), abs(y)) > COORDINATE_RANGE_M):
            continue
        ident = _free_id(_safe_id(w["name"]), taken)
        taken.add(ident)
        fields.append({"id": ident, "at": [x, y]})
    return fields


def _safe_id(name: str) -> str:
    """A CUP name as a scenario id: characters outside A-Z a-z 0-9 . _ - become '_', no leading dot, 60 at most."""
    return re.sub(r"[^A-Za-z0-9._-]", "_", name).lstrip(".")[:60] or "field"


def _free_id(ident: str, taken: set) -> str:
    candidate, n = ident, 1
    while candidate in taken or candidate == "goal":
        n += 1
        candidate = f"{ident}-{n}"
    return candidate


def _shaped(doc) -> bool:
    """Tables and arrays of tables where a scenario has them (else there is nothing to resolve safely)."""
    return (isinstance(doc, dict) and isinstance(doc.get("scenario", {}), dict)
            and all(isinstance(doc.get(s, []), list) and all(isinstance(t, dict) for t in doc.get(s, []))
                    for s in (*NAMED_SECTIONS, "glider")))


def _named_fields(doc: dict) -> list[str]:
    named = [f"{s}[{i}].waypoint" for s in NAMED_SECTIONS for i, t in enumerate(doc.get(s, [])) if "waypoint" in t]
    return named + [f"glider[{i}].{end}" for i, g in enumerate(doc.get("glider", [])) for end in ("start", "goal")
                    if isinstance(g.get(end), dict)]


def _resolve_point(path, where: str, table: dict, local) -> dict:
    if "waypoint" not in table:
        return table
    if "at" in table:
        raise CupError(f"{path}: {where}: give either at or waypoint, not both")
    rest = {k: v for k, v in table.items() if k != "waypoint"}
    return rest | {"at": list(lookup(local, str(table["waypoint"]), path, f"{where}.waypoint"))}


def _resolve_glider(path, index: int, glider: dict, local) -> dict:
    out = dict(glider)
    for end in ("start", "goal"):
        value = glider.get(end)
        if isinstance(value, dict):
            if set(value) != {"waypoint"}:
                raise CupError(f"{path}: glider[{index}].{end}: give [x, y] or {{ waypoint = \"NAME\" }}")
            out[end] = list(lookup(local, str(value["waypoint"]), path, f"glider[{index}].{end}.waypoint"))
    return out


def resolve_names(doc: dict, path) -> dict:
    """``resolve_document`` at the default origin, its errors as ScenarioErrors (exit 2)."""
    from sim.geodesy import DEFAULT_ORIGIN

    try:
        return resolve_document(doc, path, DEFAULT_ORIGIN)
    except CupError as exc:
        from planner import ScenarioError

        raise ScenarioError(path, "waypoints", str(exc).split(": ", 1)[-1], "cannot be resolved") from None


def load_scenario(path):
    """``planner.scenario.load_scenario`` with SeeYou waypoint names resolved through the scenario's CUP file:
    the loader every part of the application uses."""
    from planner import load_scenario as load

    return load(path, preprocess=resolve_names)


def resolved_scenario_text(path) -> str | None:
    """The scenario file with its waypoint names replaced by local metres (what a run attaches, so that the
    run folder describes itself without the CUP file), or None when it names no waypoints."""
    import tomli_w

    from planner import read_document

    doc = read_document(path)
    resolved = resolve_names(doc, Path(path))
    return None if resolved is doc else tomli_w.dumps(resolved)


def scenario_digest(scenario_path: str | Path) -> str:
    """sha256 of the scenario as read: its TOML document with any SeeYou waypoint names resolved, in a canonical
    JSON form (comments, key order and number spelling do not count; a changed CUP file does)."""
    import hashlib
    import json

    from planner import read_document

    document = resolve_names(read_document(scenario_path), Path(scenario_path))
    canonical = json.dumps(document, sort_keys=True, separators=(",", ":"), default=str, ensure_ascii=False)
    return "sha256:" + hashlib.sha256(canonical.encode()).hexdigest()
