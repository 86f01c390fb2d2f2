"""Autopilot missions from a plan: the PH route as MAVLink waypoints, for ArduPilot or PX4 via QGroundControl.

An autopilot flies straight lines between waypoints, so each glider's PH route is sampled into a polyline whose
every chord stays within a stated cross-track tolerance of the curve (``sample_route``). Altitudes come from the
plan's predicted heights along the route (thesis model: the planned glide ratio, gains credited at thermals),
relative to home (the start, on the ground). Each thermal is a ``MAV_CMD_NAV_LOITER_TO_ALT`` item: circle there
until the planned height after the gain is reached.

Two files per glider: a QGroundControl ``.plan`` (JSON) and a ``QGC WPL 110`` text mission, the latter written
by pymavlink's own ``MAVWPLoader`` so that what we write is what pymavlink (MAVProxy, scripts) reads. The text
format keeps six decimals of a degree (up to 0.07 m at mid latitudes); that much is kept inside the tolerance.
"""
from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pymavlink import mavutil, mavwp

from planner import PHQuintic

MAV = mavutil.mavlink
NAV_WAYPOINT = MAV.MAV_CMD_NAV_WAYPOINT                 # 16
NAV_LOITER_TO_ALT = MAV.MAV_CMD_NAV_LOITER_TO_ALT       # 31
FRAME_GLOBAL = MAV.MAV_FRAME_GLOBAL                     # 0: home, altitude above mean sea level
FRAME_RELATIVE = MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT      # 3: altitude above home
FIRMWARE_ARDUPILOT, VEHICLE_FIXED_WING, ALTITUDE_MODE_RELATIVE = 3, 1, 1
WPL_QUANTUM_M = 0.1            # the WPL file's 1e-6 degree rounding of a vertex, kept inside the tolerance
DEFAULT_TOLERANCE_M = 2.0
CHECK_SAMPLES = 33             # curve points per chord at which the deviation is measured


@dataclass(frozen=True)
class SampledRoute:
    """A polyline through points of a route's curves: ``xy`` (n, 2) local metres; per vertex its ``leg``, curve
    parameter ``t`` on that leg, and arc length ``s_m`` from the route's start. A vertex with t = 1 ends its leg."""

    xy: np.ndarray
    leg: np.ndarray
    t: np.ndarray
    s_m: np.ndarray
    tolerance_m: float

    def __len__(self) -> int:
        return len(self.xy)


@dataclass(frozen=True)
class MissionItem:
    """One MAVLink mission item (``MISSION_ITEM`` fields); ``alt`` in the item's frame."""

    command: int
    frame: int
    lat: float
    lon: float
    alt: float
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    comment: str = ""


@dataclass(frozen=True)
class Loiter:
    """A thermal at the end of ``leg``: circle (``radius_m``, positive clockwise) up to ``target_height_m``."""

    leg: int
    target_height_m: float
    radius_m: float
    name: str = ""


# --- sampling ----------------------------------------------------------------------------------------------
def segment_distance(points: np.ndarray, a: complex, b: complex) -> np.ndarray:
    """Distance of complex ``points`` to the segment a-b (not the line: a chord must not cut a loop short)."""
    d = b - a
    if abs(d) == 0.0:
        return np.abs(points - a)
    u = np.clip(((points - a) * np.conj(d)).real / abs(d) ** 2, 0.0, 1.0)
    return np.abs(points - (a + u * d))


def chord_deviation(curve: PHQuintic, a: float, b: float, samples: int = CHECK_SAMPLES) -> float:
    """Largest distance of the curve on [a, b] from its chord, measured at ``samples`` points (ends included):
    the midpoint alone misses S-shaped pieces whose middle crosses the chord."""
    t = np.linspace(a, b, samples)
    points = curve.point(t)
    return float(segment_distance(points, points[0], points[-1]).max())


def _breaks(curve: PHQuintic, a: float, b: float, tolerance_m: float, depth: int) -> list[float]:
    """Parameters after ``a`` up to ``b`` at which the chords end, by halving until each is within tolerance."""
    if depth == 0 or chord_deviation(curve, a, b) <= tolerance_m:
        return [b]
    middle = 0.5 * (a + b)
    return _breaks(curve, a, middle, tolerance_m, depth - 1) + _breaks(curve, middle, b, tolerance_m, depth - 1)


def sample_route(legs: Sequence[PHQuintic], tolerance_m: float = DEFAULT_TOLERANCE_M,
                 max_depth: int = 24) -> SampledRoute:
    """Sample consecutive PH legs into a polyline within ``tolerance_m`` of the curves everywhere.

    Adaptive subdivision of each leg's parameter (bisection, so flat stretches take few points and tight turns
    many); the route's start is the first vertex and every leg's end is a vertex, so waypoints stay waypoints.
    """
    if tolerance_m <= 0.0:
        raise ValueError(f"tolerance must be positive, got {tolerance_m}")
    xy, leg_of, params, arcs = [complex(legs[0].p0)], [0], [0.0], [0.0]
    s0 = 0.0
    for k, curve in enumerate(legs):
        t = np.array(_breaks(curve, 0.0, 1.0, tolerance_m, max_depth))
        xy += list(curve.point(t))
        leg_of += [k] * len(t)
        params += list(t)
        arcs += list(s0 + curve.arc_length_at(t))
        s0 += curve.arc_length()
    points = np.array(xy)
    return SampledRoute(np.column_stack([points.real, points.imag]), np.array(leg_of), np.array(params),
                        np.array(arcs), tolerance_m)


# --- mission items -----------------------------------------------------------------------------------------
def mission_items(route: SampledRoute, height_at: Callable[[float], float],
                  to_geodetic: Callable[[float, float, float], tuple[float, float, float]],
                  loiters: Sequence[Loiter] = (), names: dict[int, str] | None = None) -> list[MissionItem]:
    """Waypoints at every vertex (altitude ``height_at(s)`` above home), a loiter-to-altitude after each
    thermal's vertex. ``names`` maps a leg to the name of the point it ends at, each item's ``comment``."""
    names = names or {}
    at_leg = {lo.leg: lo for lo in loiters}
    items = []
    for k, (x, y) in enumerate(route.xy):
        lat, lon, _ = to_geodetic(float(x), float(y), 0.0)
        leg, ends_leg = int(route.leg[k]), k > 0 and route.t[k] == 1.0
        comment = names.get(leg, "") if ends_leg else ("start" if k == 0 else "")
        items.append(MissionItem(NAV_WAYPOINT, FRAME_RELATIVE, lat, lon, float(height_at(route.s_m[k])),
                                 comment=comment))
        if ends_leg and leg in at_leg:
            lo = at_leg[leg]
            items.append(MissionItem(NAV_LOITER_TO_ALT, FRAME_RELATIVE, lat, lon, lo.target_height_m,
                                     (0.0, lo.radius_m, 0.0, 1.0), comment=f"thermal {lo.name}".strip()))
    return items


def _finite(value: float):
    return value if math.isfinite(value) else None


def qgc_plan(items: Sequence[MissionItem], home: tuple[float, float, float], cruise_speed_mps: float) -> dict:
    """The QGroundControl plan document (file format version 1, mission version 2) for ArduPilot fixed wing."""
    simple = [{"type": "SimpleItem", "command": it.command, "frame": it.frame, "doJumpId": n,
               "autoContinue": True, "AltitudeMode": ALTITUDE_MODE_RELATIVE, "Altitude": it.alt,
               "AMSLAltAboveTerrain": None, "params": [_finite(p) for p in it.params] + [it.lat, it.lon, it.alt]}
              for n, it in enumerate(items, start=1)]
    mission = {"version": 2, "firmwareType": FIRMWARE_ARDUPILOT, "vehicleType": VEHICLE_FIXED_WING,
               "cruiseSpeed": cruise_speed_mps, "hoverSpeed": cruise_speed_mps,
               "globalPlanAltitudeMode": ALTITUDE_MODE_RELATIVE, "plannedHomePosition": list(home), "items": simple}
    return {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl", "mission": mission,
            "geoFence": {"version": 2, "circles": [], "polygons": []}, "rallyPoints": {"version": 2, "points": []}}


def write_qgc_plan(path, items: Sequence[MissionItem], home: tuple[float, float, float],
                   cruise_speed_mps: float = 12.0) -> Path:
    """Write a QGroundControl ``.plan``; ``home`` is (lat, lon, altitude AMSL) of the start."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(qgc_plan(items, home, cruise_speed_mps), indent=2) + "\n", encoding="utf-8")
    return path


def _message(seq: int, item: MissionItem, current: int = 0):
    args = [0, 0, seq, item.frame, item.command, current, 1, *item.params, item.lat, item.lon, item.alt]
    if mavutil.mavlink20():
        args.append(MAV.MAV_MISSION_TYPE_MISSION)
    return MAV.MAVLink_mission_item_message(*args)


def write_wpl(path, items: Sequence[MissionItem], home: tuple[float, float, float]) -> Path:
    """Write a ``QGC WPL 110`` mission with pymavlink: item 0 is home (AMSL, as ArduPilot numbers it), then
    the items. No comment lines: QGroundControl's text loader takes every line after the header as an item of
    12 tab-separated fields and calls the file corrupted otherwise (the names go to ``write_names``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    loader = mavwp.MAVWPLoader()
    loader.add(_message(0, MissionItem(NAV_WAYPOINT, FRAME_GLOBAL, *home), current=1))
    for seq, item in enumerate(items, start=1):
        loader.add(_message(seq, item))
    loader.save(str(path))
    return path


def write_names(path, items: Sequence[MissionItem]) -> Path:
    """The names of a mission's items, ``seq<TAB>name`` per named item (seq as in the ``.waypoints`` file, home
    0): the WPL format has no place for them."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rows = ["0\thome"] + [f"{seq}\t{item.comment}" for seq, item in enumerate(items, start=1) if item.comment]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return path


# --- from a plan document ----------------------------------------------------------------------------------
def route_legs(epp_glider: dict) -> list[PHQuintic]:
    """The PH legs of one glider of plan.json's ``epp.gliders``."""
    return [PHQuintic.from_control_points(leg["control_points"]) for leg in epp_glider["legs"]]


@dataclass(frozen=True)
class GliderMission:
    id: str
    route: SampledRoute
    items: list[MissionItem]
    home: tuple[float, float, float]


def glider_mission(scenario, route, to_geodetic, tolerance_m: float = DEFAULT_TOLERANCE_M,
                   home_elevation_m: float = 0.0, circling_bank_deg: float = 30.0) -> GliderMission:
    """One glider's mission from its route (``planner.routes.GliderRoute``) and the scenario: waypoint
    altitudes are the plan's predicted heights (``planner.prediction.height_profile``: the plan's own energy
    model), each thermal a loiter up to the height the plan expects on leaving it."""
    from planner import circling_radius, height_profile, planned_gain

    glider = scenario.glider(route.id)
    profile_s, profile_h = height_profile(scenario, route)
    sampled = sample_route([leg.curve for leg in route.legs], tolerance_m - WPL_QUANTUM_M)

    def height_at(s: float) -> float:           # gains credited once the thermal is left, not on arrival
        return float(np.interp(s - 1e-3, profile_s, profile_h))

    gains = {t.id: t.gain_m for t in route.prediction.thermals} if route.prediction is not None else {}
    radius = circling_radius(scenario.planner.cruise_speed_mps, circling_bank_deg)
    thermals = {t.id for t in scenario.thermals}
    ends = np.cumsum([leg.arc_length_m for leg in route.legs])
    loiters = [Loiter(k, height_at(ends[k]) + gains.get(leg.end_id, planned_gain(scenario, leg.end_id)), radius,
                      leg.end_id) for k, leg in enumerate(route.legs) if leg.end_id in thermals]
    names = {k: leg.end_id for k, leg in enumerate(route.legs)}
    lat, lon, _ = to_geodetic(*glider.start, 0.0)
    items = mission_items(sampled, height_at, to_geodetic, loiters, names)
    return GliderMission(glider.id, sampled, items, (lat, lon, home_elevation_m))


def export_missions(document: dict, scenario, out_dir, to_geodetic, tolerance_m: float = DEFAULT_TOLERANCE_M,
                    home_elevation_m: float = 0.0) -> list[tuple[str, int, Path, Path]]:
    """Write ``DIR/<glider>.plan``, ``DIR/<glider>.waypoints`` and the waypoints' names ``DIR/<glider>.names.tsv``
    for every glider of a plan; returns
    ``(glider, route points, plan path, waypoints path)`` for the command to print."""
    from planner import plan_from_dict

    out, written = Path(out_dir), []
    for route in plan_from_dict(document).routes.gliders:
        m = glider_mission(scenario, route, to_geodetic, tolerance_m, home_elevation_m)
        plan = write_qgc_plan(out / f"{m.id}.plan", m.items, m.home, scenario.planner.cruise_speed_mps)
        wpl = write_wpl(out / f"{m.id}.waypoints", m.items, m.home)
        write_names(out / f"{m.id}.names.tsv", m.items)
        written.append((m.id, len(m.route), plan, wpl))
    return written
