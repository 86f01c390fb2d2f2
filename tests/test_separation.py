"""Separation between teammates as flown (sim.separation): the monitor on hand-made records, and on whole
missions flown on the point mass — two routes that cross at the same time lose separation, routes apart do not."""
from __future__ import annotations

import math

import pytest
import tomli_w

import planner
from planner import ThermalField
from planner.scenario import parse_scenario
from sim.flight import fly_plan
from sim.params import SafetyVolume, load_params
from sim.point_mass import start_point_mass
from sim.records import FlightRecord
from sim.separation import SeparationMonitor

VOLUME = SafetyVolume(50.0, 15.0)


def record(t: float, x: float, y: float, height: float, mode: int = 0) -> FlightRecord:
    return FlightRecord(t, x, y, height, *([0.0] * 9), mode, *([0.0] * 3), *([math.nan] * 6), 0)


def test_a_loss_is_inside_both_distances_from_its_start_to_its_end_at_its_closest():
    monitor = SeparationMonitor(VOLUME)
    assert monitor.observe({"a": record(0.0, 0.0, 0.0, 100.0), "b": record(0.0, 100.0, 0.0, 100.0)}) == []
    assert monitor.observe({"a": record(0.1, 0.0, 0.0, 100.0), "b": record(0.1, 40.0, 0.0, 120.0)}) == []  # above
    (began,) = monitor.observe({"a": record(0.2, 0.0, 0.0, 100.0), "b": record(0.2, 40.0, 0.0, 110.0)})
    monitor.observe({"a": record(0.3, 0.0, 0.0, 100.0), "b": record(0.3, 30.0, 0.0, 105.0, mode=1)})
    monitor.observe({"a": record(0.4, 0.0, 0.0, 100.0), "b": record(0.4, 80.0, 0.0, 105.0)})
    (loss,) = monitor.losses
    assert loss is began and (loss.start_t, loss.end_t, loss.closest.t) == (0.2, 0.3, 0.3)
    assert loss.closest.horizontal_m == 30.0 and loss.closest.vertical_m == 5.0 and loss.modes == ("cruise", "cruise")
    assert monitor.closest["a"].distance_m == pytest.approx(math.hypot(30.0, 5.0))
    assert monitor.closest["b"].other("b") == "a" and monitor.losses_of("a") == monitor.losses_of("b") == [loss]


def test_the_volume_of_each_aircraft_is_its_own():
    assert load_params("coopsoar-uav").safety == SafetyVolume(50.0, 15.0)
    assert load_params("sgs126").safety == SafetyVolume(150.0, 30.0)


def crossing(offset_m: float) -> dict:
    """Two gliders whose straight routes cross at right angles, both 1.5 km from the crossing at the start, at the
    same height: at the same time there, or ``offset_m`` apart along one route."""
    return {"scenario": {"name": "crossing"}, "planner": {"energy_model": "thesis"},
            "glider": [{"id": "g1", "start": [-1500.0, 0.0], "heading_deg": 90.0, "goal": [1500.0, 0.0],
                        "altitude_m": 200.0},
                       {"id": "g2", "start": [0.0, -1500.0 - offset_m], "heading_deg": 0.0, "goal": [0.0, 1500.0],
                        "altitude_m": 200.0}]}


@pytest.mark.parametrize("offset_m, lost", [(0.0, True), (600.0, False)])
def test_routes_that_cross_at_one_time_lose_separation_and_apart_they_do_not(offset_m, lost):
    scenario = parse_scenario(crossing(offset_m))
    flights = fly_plan(scenario, planner.plan(scenario), ThermalField.actual(scenario), start_airframe=start_point_mass)
    g1, g2 = flights
    assert (len(g1.separation_losses) == 1) is lost and g1.separation_losses == g2.separation_losses
    assert g1.min_separation == g2.min_separation and g1.min_separation.other("g1") == "g2"
    events = [e for e in g1.events if e["type"] == "separation_loss"]
    assert len(events) == (1 if lost else 0)
    if lost:
        assert g1.min_separation.distance_m < 15.0 and events[0]["gliders"] == ["g1", "g2"]
    else:
        assert g1.min_separation.distance_m > 400.0


def test_a_scenarios_safety_table_sets_the_volume_and_bad_values_are_one_line(tmp_path):
    from planner import ScenarioError

    doc = crossing(600.0) | {"safety": {"separation_horizontal_m": 700.0, "separation_vertical_m": 30.0}}
    scenario = parse_scenario(doc)
    assert scenario.separation_m == (700.0, 30.0)
    g1, _ = fly_plan(scenario, planner.plan(scenario), ThermalField.actual(scenario), start_airframe=start_point_mass)
    assert len(g1.separation_losses) == 1            # 600 m apart at the crossing: inside a 700 m volume
    for bad in ({"separation_horizontal_m": 2.0, "separation_vertical_m": 30.0}, {"separation_vertical_m": 30.0},
                {"separation_horizontal_m": 50.0, "separation_vertical_m": "high"},
                {"separation_horizontal_m": 50.0, "separation_vertical_m": 15.0, "lateral_m": 3.0}):
        with pytest.raises(ScenarioError) as error:
            parse_scenario(crossing(0.0) | {"safety": bad}, tmp_path / "s.toml")
        assert "safety" in str(error.value) and "\n" not in str(error.value)


def test_the_mcap_has_each_loss_of_separation_on_its_own_topic(tmp_path):
    """The crossing flown with the MCAP recorder: /separation holds the loss once, with both gliders, read back
    with the mcap reader; each glider's event log names it too."""
    import json

    from mcap.reader import make_reader

    from soar.record.mcap_log import McapRecorder

    path = tmp_path / "crossing.toml"
    path.write_text(tomli_w.dumps(crossing(0.0)))
    scenario = parse_scenario(crossing(0.0), path)
    plan, air = planner.plan(scenario), ThermalField.actual(scenario)
    recorder = McapRecorder(tmp_path / "flight.mcap", scenario, plan, 0, path, air)
    fly_plan(scenario, plan, air, recorders=(recorder,), start_airframe=start_point_mass)
    with open(tmp_path / "flight.mcap", "rb") as f:
        messages = [(c.topic, json.loads(m.data)) for _, c, m in make_reader(f).iter_messages()]
    (loss,) = [m for topic, m in messages if topic == "/separation"]
    assert loss["gliders"] == ["g1", "g2"] and loss["horizontal_m"] < 50.0 and loss["vertical_m"] < 15.0
    logged = [m for topic, m in messages if topic.endswith("/events") and "separation_loss" in m["message"]]
    assert len(logged) == 2 and all(m["level"] == 4 for m in logged)


def test_the_rerun_recording_draws_each_loss_of_separation_between_the_two_gliders(tmp_path):
    import rerun.chunk

    from soar.record.rerun_log import RerunRecorder

    scenario = parse_scenario(crossing(0.0))
    plan, air = planner.plan(scenario), ThermalField.actual(scenario)
    recorder = RerunRecorder(tmp_path / "flight.rrd", scenario, plan, 0, air)
    (g1, _) = fly_plan(scenario, plan, air, recorders=(recorder,), start_airframe=start_point_mass)
    chunks = [c for c in rerun.chunk.RrdReader(str(tmp_path / "flight.rrd")).store().stream()
              if c.entity_path == "/world/separation/g1-g2"]
    assert sum(c.num_rows for c in chunks) == len(g1.separation_losses) == 1
