"""Landing fields and the forecast's uncertainty as scenario data: read from [[landing_field]], a CUP file's
landable waypoints, [forecast] and each thermal's own keys, and written by a sweep that varies the actual air.
Every bad value is one line naming the file, the field and the value, with exit status 2."""
from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from aerofiles.seeyou.common import WaypointStyle

from planner import LandingField, parse_scenario
from sim.geodesy import DEFAULT_ORIGIN, LocalFrame
from soar.batch import derive, load_sweep, tasks
from soar.cli import main
from soar.formats.cup import load_scenario, write_cup

RUNS = Path(__file__).resolve().parent.parent / "runs"

GOOD = """
[scenario]
name = "t"
[planner]
glide_ratio = 20.0
reserve_m = 30.0
[forecast]
exists_probability = 0.8
position_sigma_m = 40.0
[[glider]]
id = "g1"
start = [0.0, 0.0]
heading_deg = 90.0
goal = [3000.0, 0.0]
altitude_m = 300.0
[[interest_point]]
id = "ip1"
at = [1500.0, 500.0]
[[thermal]]
id = "t1"
at = [2000.0, -300.0]
gain_m = 100.0
strength_sigma = 0.3
[[thermal]]
id = "t2"
at = [1000.0, 300.0]
gain_m = 100.0
exists_probability = 0.5
[[landing_field]]
id = "f1"
at = [1500.0, -200.0]
[[landing_field]]
id = "f2"
at = [2500.0, 100.0]
radius_m = 250.0
"""


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_fields_and_forecast_uncertainty_are_read(tmp_path):
    scenario = load_scenario(write(tmp_path, GOOD))
    assert scenario.landing_fields == (LandingField("f1", (1500.0, -200.0), 100.0),
                                       LandingField("f2", (2500.0, 100.0), 250.0))
    t1, t2 = scenario.thermals
    assert (t1.exists_probability, t1.position_sigma_m, t1.strength_sigma) == (0.8, 40.0, 0.3)   # [forecast], own
    assert (t2.exists_probability, t2.position_sigma_m, t2.strength_sigma) == (0.5, 40.0, 0.0)   # own, [forecast]


def test_a_scenario_without_them_is_certain_and_has_no_fields():
    scenario = load_scenario(RUNS / "thesis" / "s1.toml")
    assert scenario.landing_fields == ()
    assert {(t.exists_probability, t.position_sigma_m, t.strength_sigma) for t in scenario.thermals} == {(1.0, 0, 0)}


BAD = [
    # (edit applied to GOOD, field named in the message, value shown)
    (('id = "f1"\nat = [1500.0, -200.0]', 'id = "f1"'), "landing_field[0].at", "None"),
    (('id = "f2"', 'id = "f1"'), "landing_field[1].id", "'f1'"),
    (('id = "f2"', 'id = "t1"'), "landing_field[1].id", "'t1'"),
    (('id = "f2"', 'id = "f 2"'), "landing_field[1].id", "'f 2'"),
    (("radius_m = 250.0", "radius_m = nan"), "landing_field[1].radius_m", "nan"),
    (("radius_m = 250.0", "radius_m = 5.0"), "landing_field[1].radius_m", "5.0"),
    (("radius_m = 250.0", "radius_m = 1500.0"), "landing_field[1].radius_m", "1500.0"),
    (("radius_m = 250.0", 'radius_m = "big"'), "landing_field[1].radius_m", "'big'"),
    (("at = [2500.0, 100.0]", "at = [2500.0, 16000.0]"), "landing_field[1].at", "16000.0"),
    (("at = [2500.0, 100.0]", "at = [2500.0]"), "landing_field[1].at", "[2500.0]"),
    (("radius_m = 250.0", "size_m = 250.0"), "landing_field[1].size_m", "250.0"),
    (("exists_probability = 0.8", "exists_probability = 1.2"), "forecast.exists_probability", "1.2"),
    (("exists_probability = 0.5", "exists_probability = -0.1"), "thermal[1].exists_probability", "-0.1"),
    (("position_sigma_m = 40.0", "position_sigma_m = -1.0"), "forecast.position_sigma_m", "-1.0"),
    (("strength_sigma = 0.3", "strength_sigma = -0.3"), "thermal[0].strength_sigma", "-0.3"),
    (("strength_sigma = 0.3", "strength_sigma = inf"), "thermal[0].strength_sigma", "inf"),
    (("position_sigma_m = 40.0", "position_sigma = 40.0"), "forecast.position_sigma", "40.0"),
]


@pytest.mark.parametrize("edit, field, value", BAD)
def test_bad_input_names_file_field_and_value(tmp_path, capsys, edit, field, value):
    old, new = edit
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new, 1))
    assert main(["plan", str(path), "-o", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(path) in err and field in err and value in err, err
    assert not (tmp_path / "p.json").exists()


def cup_file(tmp_path: Path) -> Path:
    """Waypoints of every kind around the default origin: three landable within the local frame, one beyond it."""
    frame = LocalFrame(*DEFAULT_ORIGIN)

    def at(name, x, y, style):
        lat, lon, _ = frame.to_geodetic(x, y, 0.0)
        return (name, name[:6], lat, lon, 0.0, style)

    return write_cup(tmp_path / "area.cup", [
        at("Home", 0.0, -500.0, WaypointStyle.GLIDERSITE), at("Farm west", 1200.0, -400.0, WaypointStyle.OUTLANDING),
        at("Strip", 2600.0, 200.0, WaypointStyle.AIRFIELD_SOLID), at("Tower", 2000.0, -300.0, WaypointStyle.COOL_TOWER),
        at("Church", 1500.0, 500.0, WaypointStyle.NORMAL), at("Far", 40_000.0, 0.0, WaypointStyle.AIRFIELD_GRASS)])


def test_a_field_named_from_the_cup_file_and_its_landables(tmp_path):
    cup_file(tmp_path)
    text = GOOD.replace('name = "t"', 'name = "t"\nwaypoints = "area.cup"\ncup_landables = true')
    text = text.replace('id = "f2"\nat = [2500.0, 100.0]', 'id = "f2"\nwaypoint = "Strip"')
    scenario = load_scenario(write(tmp_path, text))
    fields = {f.id: f for f in scenario.landing_fields}
    assert sorted(fields) == ["Farm_west", "Home", "f1", "f2"]      # Strip is f2; the tower, church, far one: not
    assert fields["f2"].radius_m == 250.0 and fields["Home"].radius_m == 100.0
    assert math.dist(fields["f2"].at, (2600.0, 200.0)) < 1.5           # CUP keeps thousandths of a minute
    assert math.dist(fields["Farm_west"].at, (1200.0, -400.0)) < 1.5


CUP_BAD = [
    (('id = "f2"\nat = [2500.0, 100.0]', 'id = "f2"\nwaypoint = "Nowhere"'), "landing_field[1].waypoint", "'Nowhere'"),
    (('id = "f2"\nat = [2500.0, 100.0]', 'id = "f2"\nat = [2500.0, 100.0]\nwaypoint = "Strip"'),
     "landing_field[1]", "at or waypoint"),
    (("cup_landables = true", "cup_landables = 1"), "scenario.cup_landables", "1"),
    (('waypoints = "area.cup"\n', ""), "scenario.cup_landables", "waypoints"),
]


@pytest.mark.parametrize("edit, field, value", CUP_BAD)
def test_bad_cup_fields_name_file_field_and_value(tmp_path, capsys, edit, field, value):
    cup_file(tmp_path)
    text = GOOD.replace('name = "t"', 'name = "t"\nwaypoints = "area.cup"\ncup_landables = true')
    old, new = edit
    assert old in text
    path = write(tmp_path, text.replace(old, new, 1))
    assert main(["plan", str(path), "-o", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(path) in err and field in err and value in err, err


def test_a_sweep_of_the_actual_air_writes_the_forecast_it_gives(tmp_path):
    sweep = load_sweep(RUNS / "sweeps" / "forecast-errors-fields.toml")
    run = tasks(dict(sweep, samples=1), tmp_path, "none")[0]
    doc = tomllib.loads(Path(run.scenario_path).read_text())
    assert doc["forecast"] == pytest.approx({"exists_probability": 0.85,           # 15 % missing
                                             "position_sigma_m": 100.0 / math.sqrt(3),      # rms of uniform [0, 100]
                                             "strength_sigma": 0.7 / math.sqrt(12) / 0.85})  # std/mean of [0.5, 1.2]
    scenario = load_scenario(run.scenario_path)
    assert [t.exists_probability for t in scenario.thermals] == pytest.approx([0.85] * 3)
    assert [f.id for f in scenario.landing_fields] == ["f-mid", "f-east"]


def test_the_base_scenarios_own_forecast_is_kept(tmp_path):
    base = tomllib.loads(GOOD)
    vary = {"thermal_missing_probability": ("uniform", 0.2, 0.4), "thermal_position_error_m": ("normal", 30.0, 40.0)}
    values = {"thermal_missing_probability": 0.3, "thermal_position_error_m": 25.0}
    doc = derive(base, values, np.random.default_rng(3), None, "d", vary=vary)
    assert doc["forecast"] == {"exists_probability": 0.8, "position_sigma_m": 40.0}     # GOOD's own
    del base["forecast"]["position_sigma_m"]
    doc = derive(base, values, np.random.default_rng(3), None, "d", vary=vary)
    assert doc["forecast"] == {"exists_probability": 0.8, "position_sigma_m": 50.0}     # hypot(30, 40)
    assert parse_scenario(doc).thermals[1].position_sigma_m == 50.0


def test_a_sweep_of_the_forecast_alone_writes_no_forecast():
    base = tomllib.loads((RUNS / "thesis" / "s1.toml").read_text())
    vary = {"thermal_jitter_m": ("uniform", 0.0, 50.0)}
    assert "forecast" not in derive(base, {"thermal_jitter_m": 20.0}, np.random.default_rng(3), None, "d", vary=vary)


# --- drawn wherever the scenario is drawn: one real flight of a layout with two fields ----------------------
@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    out = tmp_path_factory.mktemp("fields") / "run"
    assert main(["fly", str(RUNS / "robustness" / "s1.toml"), "-o", str(out)]) in (0, 4)
    return out, load_scenario(RUNS / "robustness" / "s1.toml")


def ring_radii(points, centre) -> list[float]:
    return [math.dist(p[:2], centre) for p in points]


@pytest.mark.flight
def test_the_mcap_scene_has_each_field_its_circle_and_its_id(flown):
    import json

    from mcap.reader import make_reader

    out, scenario = flown
    with open(out / "flight.mcap", "rb") as f:
        _, _, message = next(make_reader(f).iter_messages(topics=["/plan"]))
    entities = {e["id"]: e for e in json.loads(message.data)["entities"]}
    for field in scenario.landing_fields:
        e = entities[f"landing_field/{field.id}"]
        cone = e["cylinders"][0]["pose"]["position"]
        assert (cone["x"], cone["y"]) == field.at
        ring = [(p["x"], p["y"]) for p in e["lines"][0]["points"]]
        assert ring_radii(ring, field.at) == pytest.approx([field.radius_m] * len(ring))
        assert e["texts"][0]["text"] == field.id


@pytest.mark.flight
def test_the_rrd_has_each_field_its_circle_and_its_id(flown):
    import rerun.chunk

    out, scenario = flown
    batches = {c.entity_path: c.to_record_batch() for c in rerun.chunk.RrdReader(str(out / "flight.rrd")).store().stream()
               if c.entity_path.startswith("/world/landing_fields")}
    ids = [f.id for f in scenario.landing_fields]
    points = batches["/world/landing_fields"]
    assert points.column("Points3D:labels").to_pylist() == [ids]
    assert [tuple(p[:2]) for p in points.column("Points3D:positions").to_pylist()[0]] == [f.at for f in scenario.landing_fields]
    circles = batches["/world/landing_fields/radius"]
    assert circles.column("LineStrips3D:labels").to_pylist() == [ids]
    for field, strip in zip(scenario.landing_fields, circles.column("LineStrips3D:strips").to_pylist()[0]):
        assert ring_radii(strip, field.at) == pytest.approx([field.radius_m] * len(strip), rel=1e-6)


@pytest.mark.flight
def test_the_report_names_each_field_and_draws_it_on_the_map(flown):
    out, scenario = flown
    md, page = (out / "report.md").read_text(), (out / "report.html").read_text()
    assert "## Landing fields" in md and "<h3>Landing fields</h3>" in page
    for field in scenario.landing_fields:
        assert f"| {field.id} | {field.at[0]:.0f} | {field.at[1]:.0f} | {field.radius_m:.0f} |" in md
        assert f"<td>{field.id}</td>" in page
    assert (out / "report_map.png").stat().st_size > 0


def test_the_plan_picture_draws_the_fields(tmp_path):
    from dataclasses import replace

    import planner
    from soar.pictures import draw_plan

    scenario = load_scenario(RUNS / "robustness" / "s1.toml")
    plan = planner.plan(scenario, vsp_only=True)
    with_fields = draw_plan(scenario, plan, tmp_path / "with.png").read_bytes()
    without = draw_plan(replace(scenario, landing_fields=()), plan, tmp_path / "without.png").read_bytes()
    assert with_fields.startswith(b"\x89PNG") and with_fields != without
