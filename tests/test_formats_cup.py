"""SeeYou CUP files: round trips through aerofiles, errors, and a scenario named from a CUP file."""
from __future__ import annotations

import demo_run
import numpy as np
import pytest
import tomli_w
from aerofiles.seeyou.common import WaypointStyle
from demo_run import RUNS, flown_demo, planned_demo

from planner.scenario import load_scenario
from sim.geodesy import DEFAULT_ORIGIN, LocalFrame
from soar.formats.cup import (
    CupError,
    CupPoint,
    lookup,
    read_cup,
    resolve_document,
    resolve_waypoints,
    scenario_points,
    write_cup,
)

#: half a thousandth of a minute of latitude and of longitude at 36.6°, combined: the CUP rounding
CUP_ROUNDING_M = float(np.hypot(0.5e-3 / 60 * 111_000, 0.5e-3 / 60 * 111_000 * np.cos(np.radians(36.62))))


def test_round_trip_keeps_names_styles_and_positions(tmp_path):
    points = [CupPoint("Meiersberg", "MEIER", 51.1224, 6.41275, 162.0, WaypointStyle.MOUNTAIN_TOP),
              CupPoint("South West", "SW", -33.999999, -70.000001, 512.5, WaypointStyle.NORMAL),
              CupPoint("Equator, comma", "EQ", 0.0, 179.99999, 0.0, WaypointStyle.COOL_TOWER)]
    path = write_cup(tmp_path / "p.cup", points)
    back = read_cup(path)
    assert list(back) == [p.name for p in points]
    for p in points:
        lat, lon, elevation = back[p.name]
        assert abs(lat - p.lat) <= 0.5e-3 / 60 + 1e-12 and abs(lon - p.lon) <= 0.5e-3 / 60 + 1e-12
        assert elevation == pytest.approx(p.elevation_m, abs=0.05)
    assert "3400.000S" in path.read_text()          # not 3359.99...: just below a degree rounds up cleanly


def test_scenario_export_resolves_back_to_local_metres(tmp_path):
    scenario = load_scenario(RUNS / "demo.toml")
    frame = LocalFrame(*DEFAULT_ORIGIN)
    path = write_cup(tmp_path / "demo.cup", scenario_points(scenario, frame.to_geodetic))
    local = resolve_waypoints(read_cup(path), DEFAULT_ORIGIN)
    expected = {p.id: p.at for p in (*scenario.interest_points, *scenario.thermals)}
    expected |= {f"{g.id}-start": g.start for g in scenario.gliders} | {f"{g.id}-goal": g.goal for g in scenario.gliders}
    assert set(local) == set(expected)
    for name, (x, y) in expected.items():
        assert np.hypot(local[name][0] - x, local[name][1] - y) <= CUP_ROUNDING_M, name


def test_a_scenario_named_from_cup_plans_like_the_one_in_metres(tmp_path, tmp_path_factory):
    """The acceptance check on the planner: the demo with every point named from a CUP file plans the same
    sequences as the demo in metres, each leg's arc length within what the CUP rounding can change."""
    import json

    scenario = load_scenario(RUNS / "demo.toml")
    write_cup(tmp_path / "demo.cup", scenario_points(scenario, LocalFrame(*DEFAULT_ORIGIN).to_geodetic))
    named = tmp_path / "demo.toml"
    named.write_text(tomli_w.dumps(named_scenario("demo.cup")))      # soar resolves the names itself
    demo_run._run(demo_run.PLAN + [str(named), "-o", str(tmp_path / "plan.json")])
    a = json.loads(planned_demo(tmp_path_factory).read_text())
    b = json.loads((tmp_path / "plan.json").read_text())
    assert [g["sequence"] for g in a["vsp"]["gliders"]] == [g["sequence"] for g in b["vsp"]["gliders"]]
    pairs = []
    for ga, gb in zip(a["epp"]["gliders"], b["epp"]["gliders"]):
        assert gb["feasible"] and len(ga["legs"]) == len(gb["legs"])
        pairs += [(la["arc_length_m"], lb["arc_length_m"]) for la, lb in zip(ga["legs"], gb["legs"])]
    assert all(lb == pytest.approx(la, abs=4 * CUP_ROUNDING_M) for la, lb in pairs)
    assert sum(la != lb for la, lb in pairs) >= len(pairs) - 1      # the points did move through the file


def test_duplicate_names_and_missing_names_are_one_line_errors(tmp_path):
    path = tmp_path / "dup.cup"
    path.write_text('name,code,country,lat,lon,elev,style,rwdir,rwlen,freq,desc\r\n'
                    '"A","A",,3637.200N,11601.200W,0.0m,1,,,,\r\n"A","A2",,3637.300N,11601.200W,0.0m,1,,,,\r\n')
    with pytest.raises(CupError, match=r"dup.cup: waypoint name 'A' appears more than once"):
        read_cup(path)
    with pytest.raises(CupError, match="repeated"):
        write_cup(tmp_path / "w.cup", [("A", "A", 1.0, 1.0, 0.0, 1), ("A", "B", 2.0, 2.0, 0.0, 1)])
    good = write_cup(tmp_path / "g.cup", [("A", "A", 36.62, -116.02, 0.0, 1)])
    resolved = resolve_waypoints(read_cup(good), DEFAULT_ORIGIN)
    with pytest.raises(CupError) as error:
        lookup(resolved, "B", "s.toml", "interest_point[2].waypoint")
    assert str(error.value) == "s.toml: interest_point[2].waypoint: waypoint 'B' is not in the CUP file"
    assert "\n" not in str(error.value)


def test_unreadable_file_is_a_cup_error(tmp_path):
    bad = tmp_path / "bad.cup"
    bad.write_text('name,code,country,lat,lon,elev,style,rwdir,rwlen,freq,desc\r\n"A","A",,9999.999X,1,0m,1,,,,\r\n')
    with pytest.raises(CupError, match="bad.cup:2: cannot read the CUP file: Reading latitude failed"):
        read_cup(bad)
    with pytest.raises(CupError, match="cannot read"):
        read_cup(tmp_path / "missing.cup")


def test_feet_and_missing_elevations(tmp_path):
    path = tmp_path / "ft.cup"
    path.write_text('name,code,country,lat,lon,elev,style,rwdir,rwlen,freq,desc\r\n'
                    '"F","F",,3637.200N,11601.200W,1000ft,1,,,,\r\n"N","N",,3637.300N,11601.200W,,1,,,,\r\n')
    points = read_cup(path)
    assert points["F"][2] == pytest.approx(304.8) and points["N"][2] == 0.0


def named_scenario(cup: str) -> dict:
    """The demo's TOML with every point named from the CUP file instead of given in metres."""
    import tomllib

    doc = tomllib.loads((RUNS / "demo.toml").read_text())
    doc["scenario"]["waypoints"] = cup
    for section in ("interest_point", "thermal"):
        for t in doc[section]:
            del t["at"]
            t["waypoint"] = t["id"]
    for g in doc["glider"]:
        g["start"], g["goal"] = {"waypoint": f"{g['id']}-start"}, {"waypoint": f"{g['id']}-goal"}
    return doc


def test_resolve_document_turns_names_into_pairs(tmp_path):
    scenario = load_scenario(RUNS / "demo.toml")
    write_cup(tmp_path / "demo.cup", scenario_points(scenario, LocalFrame(*DEFAULT_ORIGIN).to_geodetic))
    doc = resolve_document(named_scenario("demo.cup"), tmp_path / "s.toml", DEFAULT_ORIGIN)
    assert "waypoints" not in doc["scenario"]
    assert all("waypoint" not in t and len(t["at"]) == 2 for s in ("interest_point", "thermal") for t in doc[s])
    path = tmp_path / "resolved.toml"
    path.write_text(tomli_w.dumps(doc))
    resolved = load_scenario(path)                  # the unchanged loader accepts the result
    for a, b in zip(scenario.interest_points + scenario.thermals, resolved.interest_points + resolved.thermals):
        assert a.id == b.id and np.hypot(a.at[0] - b.at[0], a.at[1] - b.at[1]) <= CUP_ROUNDING_M
    for a, b in zip(scenario.gliders, resolved.gliders):
        assert np.hypot(a.goal[0] - b.goal[0], a.goal[1] - b.goal[1]) <= CUP_ROUNDING_M


def test_resolve_document_errors_are_one_line(tmp_path):
    scenario = load_scenario(RUNS / "demo.toml")
    write_cup(tmp_path / "demo.cup", scenario_points(scenario, LocalFrame(*DEFAULT_ORIGIN).to_geodetic))
    doc = named_scenario("demo.cup")
    doc["thermal"][1]["waypoint"] = "nowhere"
    with pytest.raises(CupError, match=r"^\S*s.toml: thermal\[1\].waypoint: waypoint 'nowhere' is not in the CUP"):
        resolve_document(doc, tmp_path / "s.toml", DEFAULT_ORIGIN)
    doc = named_scenario("demo.cup")
    del doc["scenario"]["waypoints"]
    with pytest.raises(CupError, match=r"interest_point\[0\].waypoint: a waypoint name needs \[scenario\] waypoints"):
        resolve_document(doc, tmp_path / "s.toml", DEFAULT_ORIGIN)
    doc = named_scenario("demo.cup")
    doc["interest_point"][0]["at"] = [0.0, 0.0]
    with pytest.raises(CupError, match="either at or waypoint"):
        resolve_document(doc, tmp_path / "s.toml", DEFAULT_ORIGIN)
    doc = named_scenario("missing.cup")
    with pytest.raises(CupError, match="missing.cup: cannot read"):
        resolve_document(doc, tmp_path / "s.toml", DEFAULT_ORIGIN)


def test_a_document_without_names_is_left_alone():
    import tomllib

    doc = tomllib.loads((RUNS / "demo.toml").read_text())
    assert resolve_document(doc, RUNS / "demo.toml", DEFAULT_ORIGIN) is doc


@pytest.mark.flight
def test_a_scenario_named_from_cup_flies_like_the_one_in_metres(tmp_path, tmp_path_factory):
    """The acceptance check on the flight: the demo with every point named from a CUP file (resolved by
    ``resolve_document``, then the unchanged loader) against the demo in metres: same outcomes and interest
    points, heights and distances within what a 1.2 m shift of the points can change."""
    import json

    scenario = load_scenario(RUNS / "demo.toml")
    write_cup(tmp_path / "demo.cup", scenario_points(scenario, LocalFrame(*DEFAULT_ORIGIN).to_geodetic))
    named = tmp_path / "demo.toml"
    named.write_text(tomli_w.dumps(named_scenario("demo.cup")))      # soar resolves the names itself
    out = tmp_path / "flight"
    demo_run._run(demo_run.FLY + [str(named), "-o", str(out), "--rerun", "off"])
    metres = json.loads((flown_demo(tmp_path_factory) / "summary.json").read_text())["gliders"]
    from_cup = json.loads((out / "summary.json").read_text())["gliders"]
    for a, b in zip(metres, from_cup):
        assert (a["id"], a["outcome"], a["interest_points_reached"]) == (b["id"], b["outcome"],
                                                                          b["interest_points_reached"])
        assert b["planned_arc_m"] == pytest.approx(a["planned_arc_m"], abs=8 * CUP_ROUNDING_M)
        # the same noise on a route a few decimetres off: a thermal may be left one window pass apart (a third of a
        # circle's climb, ~6 m)
        assert b["final_height_m"] == pytest.approx(a["final_height_m"], abs=8.0)
        assert [t["id"] for t in b["thermals"]] == [t["id"] for t in a["thermals"]]


def test_a_name_missing_from_the_cup_file_is_one_line_and_exit_2(tmp_path, capsys):
    from soar.cli import main

    scenario = load_scenario(RUNS / "demo.toml")
    write_cup(tmp_path / "demo.cup", scenario_points(scenario, LocalFrame(*DEFAULT_ORIGIN).to_geodetic))
    doc = named_scenario("demo.cup")
    doc["interest_point"][0]["waypoint"] = "Nowhere"
    (tmp_path / "named.toml").write_text(tomli_w.dumps(doc))
    assert main(["plan", str(tmp_path / "named.toml"), "-o", str(tmp_path / "plan.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Nowhere" in err[0]


HEADER = "name,code,country,lat,lon,elev,style,rwdir,rwlen,freq,desc\r\n"


@pytest.mark.parametrize("row, words", [
    ('"A","A",,3637.200N,11601.200W,0m,1,,,,\r\n"B","B",,9999.999X,11601.200W,0m,1,,,,\r\n', "latitude"),
    ('"A","A",,3637.200N,11601.200W,0m,1,,,,\r\n"B","B",,3675.000N,11601.200W,0m,1,,,,\r\n', "minutes"),
    ('"A","A",,3637.200N,11601.200W,0m,1,,,,\r\n"B","B",,3637.200N,11675.000W,0m,1,,,,\r\n', "minutes"),
])
def test_cup_errors_name_the_file_and_the_line(tmp_path, row, words):
    """Line 3 (after the header and A) is the bad one: 'Reading latitude failed' alone named neither."""
    bad = tmp_path / "bad.cup"
    bad.write_text(HEADER + row)
    with pytest.raises(CupError) as caught:
        read_cup(bad)
    message = str(caught.value)
    assert f"{bad}:3:" in message and words in message and len(message.splitlines()) == 1
