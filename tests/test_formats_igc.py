"""IGC files of a real flight read back with aerofiles' reader: header, task, times and positions."""
from __future__ import annotations

import datetime
import json

import numpy as np
import pymap3d
import pytest
from demo_run import RUNS, flown_demo

from planner.scenario import load_scenario
from soar.formats.foxglove import layout_for
from soar.formats.hooks import LAYOUT_NAME
from soar.formats.igc import (
    read_igc,
    read_igc_fixes,
    split_coordinate,
    write_igc,
)
from soar.tracks import read_tracks


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = flown_demo(tmp_path_factory)
    scenario = load_scenario(RUNS / "demo.toml")
    document = json.loads((folder / "plan.json").read_text())
    tracks = read_tracks(folder / "tracks.npz")
    assert scenario.name == document["scenario"] and (folder / LAYOUT_NAME).exists()
    return folder, document, tracks, sorted((folder / "igc").glob("*.igc"))      # written by soar fly itself


@pytest.mark.flight
def test_every_glider_has_an_igc_file_that_aerofiles_reads_without_errors(run):
    _, _, tracks, paths = run
    assert sorted(p.name for p in paths) == sorted(f"{g}.igc" for g in tracks)
    for path in paths:
        parsed = read_igc(path)
        for section in ("header", "fix_records", "task", "fix_record_extensions"):
            assert parsed[section][0] == [], (path.name, section, parsed[section][0])
        header = parsed["header"][1]
        assert header["utc_date"] == datetime.date(2000, 1, 1)
        assert header["glider_model"] == "coopsoar-uav" and header["glider_registration"] == path.stem


@pytest.mark.flight
def test_the_layout_is_written_beside_the_recording(run):
    folder, _, tracks, _ = run
    assert json.loads((folder / LAYOUT_NAME).read_text()) == layout_for(list(tracks))


@pytest.mark.flight
def test_task_declaration_lists_the_planned_waypoints(run):
    _, document, _, paths = run
    for g, path in zip(document["vsp"]["gliders"], sorted(paths)):
        task = read_igc(path)["task"][1]
        names = [w["description"] for w in task["waypoints"]]
        assert names == ([f"TAKEOFF {g['id']}-start", f"START {g['id']}-start"]
                         + [f"TURN {n}" for n in g["sequence"][:-1]] + ["FINISH goal", "LANDING goal"])
        assert task["num_turnpoints"] == len(g["sequence"]) - 1


@pytest.mark.flight
def test_fixes_are_1hz_and_within_a_metre_of_the_tracks(run):
    _, _, tracks, paths = run
    for path in paths:
        track, fixes = tracks[path.stem], read_igc_fixes(path)
        assert np.all(np.diff(fixes["t"]) == 1.0)
        assert fixes["t"][0] <= track["t"][0] + 1.0 and fixes["t"][-1] >= track["t"][-1] - 1.0
        lat = np.interp(fixes["t"], track["t"], track["lat_deg"])
        lon = np.interp(fixes["t"], track["t"], track["lon_deg"])
        east, north, _ = pymap3d.geodetic2enu(fixes["lat_deg"], fixes["lon_deg"], 0.0, lat, lon, 0.0)
        error = np.hypot(east, north)
        assert error.max() < 0.05, error.max()          # LAD/LOD: 1.9 cm digits; plain B records: 1.85 m
        height = np.interp(fixes["t"], track["t"], track["height_m"])
        assert np.abs(fixes["gnss_alt_m"] - height).max() <= 0.5
        assert np.array_equal(fixes["pressure_alt_m"], fixes["gnss_alt_m"])


@pytest.mark.flight
def test_without_extensions_a_reader_still_gets_the_thousandth_minute(run):
    """The B record's body holds the truncated coordinate, so LAD/LOD only ever add (spec 4.1)."""
    paths = run[3]
    plain = read_igc(paths[0])["fix_records"][1]
    refined = read_igc_fixes(paths[0])
    body = np.array([f["lat"] for f in plain])
    assert np.all(refined["lat_deg"] - body >= 0) and np.all(refined["lat_deg"] - body < 1 / 60000)
    assert np.all(np.abs(refined["lon_deg"]) - np.abs([f["lon"] for f in plain]) >= 0)


@pytest.mark.parametrize("value", [36.62, -116.02, -33.999999, 0.0000004, 47.123456789, -0.5])
def test_split_coordinate_reassembles(value):
    body, extra = split_coordinate(value)
    assert abs(body) <= abs(value) + 1e-12
    assert abs(abs(body) + extra / 6e6 - abs(value)) <= 0.5 / 6e6 + 1e-12


def test_southern_western_hemisphere_and_given_date(tmp_path):
    t = np.arange(0.0, 5.01, 0.1)
    lat, lon = -33.5 - 1e-5 * t, -70.6 - 2e-5 * t
    path = write_igc(tmp_path / "s.igc", glider_id="x1", aircraft="sgs126", date=datetime.date(2026, 12, 14),
                     start_time_s=23 * 3600 + 59 * 60 + 58, times_s=t, lat_deg=lat, lon_deg=lon,
                     pressure_alt_m=100 + t, gnss_alt_m=120 + t, task=[("a", -33.5, -70.6), ("b", -33.6, -70.7)])
    fixes = read_igc_fixes(path, start_time_s=23 * 3600 + 59 * 60 + 58)
    assert list(fixes["t"]) == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]      # across midnight, aerofiles rolls the date
    assert np.abs(fixes["lat_deg"] - np.interp(fixes["t"], t, lat)).max() < 2e-7
    assert np.abs(fixes["lon_deg"] - np.interp(fixes["t"], t, lon)).max() < 2e-7
    assert list(fixes["gnss_alt_m"]) == [120.0, 121.0, 122.0, 123.0, 124.0, 125.0]
    assert read_igc(path)["header"][1]["utc_date"] == datetime.date(2026, 12, 14)


def test_a_task_needs_two_points(tmp_path):
    with pytest.raises(ValueError, match="start and a finish"):
        write_igc(tmp_path / "x.igc", glider_id="g", aircraft="a", times_s=[0, 1], lat_deg=[0, 0], lon_deg=[0, 0],
                  pressure_alt_m=[0, 0], gnss_alt_m=[0, 0], task=[("a", 0.0, 0.0)])
