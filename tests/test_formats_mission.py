"""Autopilot missions from a real plan: the sampled polyline against the PH route, reloaded with pymavlink."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pymap3d
import pytest
from demo_run import RUNS, planned_demo
from pymavlink import mavwp

from planner.ph.quintic import PHQuintic, hermite_interpolants
from planner.prediction import height_profile
from planner.routes import GliderRoute, Leg
from planner.scenario import load_scenario
from sim.geodesy import DEFAULT_ORIGIN, LocalFrame
from soar.formats.mission import (
    NAV_LOITER_TO_ALT,
    NAV_WAYPOINT,
    export_missions,
    route_legs,
    sample_route,
)

DENSE = 4000           # curve samples per leg for the independent check


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    return json.loads(planned_demo(tmp_path_factory).read_text()), load_scenario(RUNS / "demo.toml")


def distance_to_polyline(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Brute force: each point's distance to the nearest segment of the polyline (complex numbers)."""
    a, b = vertices[:-1][None, :], vertices[1:][None, :]
    p = points[:, None]
    d = b - a
    u = np.clip(np.real((p - a) * np.conj(d)) / np.maximum(np.abs(d) ** 2, 1e-300), 0.0, 1.0)
    return np.abs(p - (a + u * d)).min(axis=1)


def route_deviation(legs: list[PHQuintic], vertices: np.ndarray) -> float:
    curve = np.concatenate([leg.point(np.linspace(0.0, 1.0, DENSE)) for leg in legs])
    return float(distance_to_polyline(curve, vertices).max())


@pytest.mark.parametrize("tolerance", [0.5, 1.0, 5.0, 20.0])
def test_sampled_route_is_within_tolerance_everywhere(plan, tolerance):
    document, _ = plan
    for g in document["epp"]["gliders"]:
        legs = route_legs(g)
        route = sample_route(legs, tolerance)
        vertices = route.xy[:, 0] + 1j * route.xy[:, 1]
        assert route_deviation(legs, vertices) <= tolerance
        assert route_deviation(legs, vertices) > 0.2 * tolerance      # not oversampled by orders of magnitude
        ends = [complex(leg.point(1.0)[0]) for leg in legs]
        at_ends = vertices[route.t == 1.0]
        assert np.allclose(at_ends, ends) and vertices[0] == legs[0].p0     # every waypoint is a vertex
        assert np.all(np.diff(route.s_m) > 0) and route.s_m[-1] == pytest.approx(g["arc_length_m"], abs=1e-6)


def test_a_figure_eight_is_not_cut_short():
    """A leg whose midpoint lies on its chord while its quarters are 7 m off: a midpoint-only test would
    accept the single chord."""
    eight = hermite_interpolants(0j, 100 + 0j, 1 + 0j, 100 + 0j)[0]
    middle = complex(eight.point(0.5)[0])
    assert abs(middle.imag) < 1e-9 and 0.0 <= middle.real <= 1.0
    route = sample_route([eight], 0.5)
    vertices = route.xy[:, 0] + 1j * route.xy[:, 1]
    assert len(route) > 10 and route_deviation([eight], vertices) <= 0.5


def test_points_per_tolerance_on_the_demo(plan):
    """The numbers stated in docs/telemetry.md: route points per glider (g1, g2) at each tolerance."""
    document, _ = plan
    counts = {tol: [len(sample_route(route_legs(g), tol)) for g in document["epp"]["gliders"]]
              for tol in (1.0, 2.0, 5.0)}
    print("points per tolerance:", counts)
    assert counts[1.0][0] > counts[2.0][0] > counts[5.0][0] >= len(document["epp"]["gliders"][0]["legs"]) + 1


def test_exported_missions_load_with_pymavlink_and_follow_the_route(plan, tmp_path):
    document, scenario = plan
    frame = LocalFrame(*DEFAULT_ORIGIN)
    tolerance = 2.0
    written = export_missions(document, scenario, tmp_path, frame.to_geodetic, tolerance)
    thermals = {t.id for t in scenario.thermals}
    for (_glider, n_points, plan_path, wpl_path), g in zip(written, document["epp"]["gliders"]):
        loader = mavwp.MAVWPLoader()
        n_loiters = sum(leg["to"] in thermals for leg in g["legs"])
        assert loader.load(str(wpl_path)) == 1 + n_points + n_loiters
        assert len(qgc_text_mission(wpl_path)) == 1 + n_points + n_loiters
        items = [loader.wp(i) for i in range(loader.count())]
        assert items[0].frame == 0 and items[0].current == 1                      # home, AMSL
        assert all(w.frame == 3 for w in items[1:])
        loiters = [w for w in items if w.command == NAV_LOITER_TO_ALT]
        assert len(loiters) == n_loiters and all(w.param2 > 10 for w in loiters)
        waypoints = [w for w in items[1:] if w.command == NAV_WAYPOINT]
        assert len(waypoints) == n_points
        east, north, _ = pymap3d.geodetic2enu([w.x for w in waypoints], [w.y for w in waypoints], 0.0,
                                              *DEFAULT_ORIGIN, 0.0)
        vertices = np.asarray(east) + 1j * np.asarray(north)
        assert route_deviation(route_legs(g), vertices) <= tolerance            # after the file's rounding
        names = dict(line.split("\t") for line in wpl_path.with_name(f"{g['id']}.names.tsv").read_text().splitlines())
        check_altitudes(waypoints, loiters, g, scenario, {int(seq): name for seq, name in names.items()})
        check_qgc_plan(json.loads(plan_path.read_text()), items)


def qgc_text_mission(path) -> list[list[str]]:
    """QGroundControl's own text loader, strictly: ``MissionController::_loadTextMissionFile`` takes the first
    line split on spaces as exactly ``QGC WPL 110`` (or 120), then reads lines until the end, each one a
    ``MissionItem::load``: split on tabs into exactly 12 fields, else "The mission file is corrupted". Qt's
    toInt/toDouble read a bad number as 0; here every field must be a number (seq, current, frame, command and
    autocontinue whole), and seq counts from 0."""
    lines = Path(path).read_text(encoding="utf-8").split("\n")
    if lines[-1] == "":
        lines = lines[:-1]                          # QTextStream is at its end after the last newline
    assert lines[0].rstrip("\r").split(" ") in (["QGC", "WPL", "110"], ["QGC", "WPL", "120"]), lines[0]
    items = []
    for seq, line in enumerate(lines[1:]):
        fields = line.rstrip("\r").split("\t")
        assert len(fields) == 12, f"line {seq + 2}: {len(fields)} fields ({line!r}): QGC calls the file corrupted"
        whole = [int(fields[k]) for k in (0, 1, 2, 3, 11)]
        assert whole[0] == seq and all(math.isfinite(float(f)) for f in fields[4:11]), line
        items.append(fields)
    return items


def check_altitudes(waypoints, loiters, g, scenario, names):
    """Start at the start height, the goal at the height the plan predicts there (its own energy model), each
    loiter a climb by the thermal's predicted gain above the waypoint it sits on."""
    glider = next(x for x in scenario.gliders if x.id == g["id"])
    planned = {t["id"]: t["predicted_gain_m"] for t in g["thermals"]}
    assert waypoints[0].z == pytest.approx(glider.altitude_m)
    route = GliderRoute(g["id"], tuple(_leg(leg) for leg in g["legs"]), 0, "")
    expected_goal = float(height_profile(scenario, route)[1][-1])
    assert waypoints[-1].z == pytest.approx(expected_goal, abs=0.5)
    for loiter in loiters:
        before = max((w for w in waypoints if w.seq < loiter.seq), key=lambda w: w.seq)
        name = names[loiter.seq].split()[-1]
        assert loiter.z - before.z == pytest.approx(planned[name], abs=1e-3)
        assert (loiter.x, loiter.y) == (before.x, before.y)
    assert np.all(np.array([w.z for w in waypoints]) > scenario.planner.reserve_m)


def _leg(entry: dict) -> Leg:
    return Leg(entry["from"], entry["to"], PHQuintic.from_control_points(entry["control_points"]), 0.0, 0.0, (),
               entry["airspeed_mps"])


def check_qgc_plan(doc, items):
    assert doc["fileType"] == "Plan" and doc["version"] == 1 and doc["groundStation"] == "QGroundControl"
    mission = doc["mission"]
    assert mission["firmwareType"] == 3 and mission["vehicleType"] == 1 and mission["version"] == 2
    assert mission["plannedHomePosition"] == pytest.approx([items[0].x, items[0].y, items[0].z], abs=1e-6)
    assert [i["doJumpId"] for i in mission["items"]] == list(range(1, len(items)))
    for simple, w in zip(mission["items"], items[1:]):
        assert simple["type"] == "SimpleItem" and simple["command"] == w.command and simple["frame"] == w.frame
        assert len(simple["params"]) == 7 and simple["params"][6] == simple["Altitude"]
        assert simple["params"][4:6] == pytest.approx([w.x, w.y], abs=1e-6)
    assert doc["geoFence"]["polygons"] == [] and doc["rallyPoints"]["points"] == []
