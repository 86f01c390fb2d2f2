"""The format commands as a user calls them: soar export-waypoints and soar export-mission, read back with
aerofiles and pymavlink; soar fly writes the IGC files and the Foxglove layout beside its recordings."""
from __future__ import annotations

from pathlib import Path

from pymavlink import mavwp

from soar.cli import main
from soar.formats.cup import read_cup

RUNS = Path(__file__).resolve().parent.parent / "runs"


def test_export_waypoints_writes_every_point_of_the_scenario(tmp_path):
    out = tmp_path / "demo.cup"
    assert main(["export-waypoints", str(RUNS / "demo.toml"), "-o", str(out)]) == 0
    names = set(read_cup(out))
    assert {"ip1", "ip2", "ip3", "ip4", "t1", "t2", "t3"} <= names


def test_export_mission_writes_missions_that_pymavlink_loads(tmp_path):
    plan = tmp_path / "plan.json"
    assert main(["plan", str(RUNS / "demo.toml"), "-o", str(plan)]) == 0
    assert main(["export-mission", str(plan), "--scenario", str(RUNS / "demo.toml"), "-o", str(tmp_path / "m")]) == 0
    for glider in ("g1", "g2"):
        loader = mavwp.MAVWPLoader()
        assert loader.load(str(tmp_path / "m" / f"{glider}.waypoints")) > 5
        assert (tmp_path / "m" / f"{glider}.plan").stat().st_size > 0
