"""Replanning in flight and the shared thermal map, end to end in real JSBSim: the scripted cases flown with
replanning on and off, sharing on and off, and what the run folder says of the replans. The cases are built here;
their decisions (the landing of a glider no plan brings home, the search floor) are tested on the point mass in
test_decisions."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from planner import load_scenario
from planner.scenario import Thermal
from sim.modes import Mode
from sim.replanning import LIFETIME_S, GliderNow, Observation, Replanner, ThermalMap
from soar.cli import main


def case_missing_thermal() -> dict:
    """g1's planned thermal t1 is not there; t2, 700 m off its line, is. Under a 450 m ceiling one climb brings
    g1 home and a second gives it too little to be worth the detour, so the plan takes t1 alone (with t2 nearer,
    the plan took it too for a few metres, and without replanning g1 climbed back to its plan's height there)."""
    return {"scenario": {"name": "missing"}, "planner": {"reserve_m": 20.0, "ceiling_m": 450.0},
            "glider": [{"id": "g1", "start": [0.0, 0.0], "heading_deg": 90.0, "goal": [8000.0, 0.0],
                        "altitude_m": 300.0}],
            "thermal": [{"id": "t1", "at": [1500.0, 0.0], "gain_m": 250.0, "w_star_mps": 2.5, "zi_m": 1000.0,
                         "actual": {"exists": False}},
                        {"id": "t2", "at": [2400.0, 700.0], "gain_m": 250.0, "w_star_mps": 2.5, "zi_m": 1000.0}]}


def case_shared_lift() -> dict:
    """g2's forecast thermal t2 is not there; the only lift it can still reach is x1, missing from the forecast,
    on g1's route, which g1 flies through first."""
    return {"scenario": {"name": "shared"}, "planner": {"reserve_m": 20.0},
            "glider": [{"id": "g1", "start": [0.0, 0.0], "heading_deg": 90.0, "goal": [4000.0, 0.0],
                        "altitude_m": 300.0},
                       {"id": "g2", "start": [0.0, 600.0], "heading_deg": 90.0, "goal": [8000.0, 600.0],
                        "altitude_m": 300.0}],
            "thermal": [{"id": "t2", "at": [2000.0, 600.0], "gain_m": 300.0, "w_star_mps": 2.5, "zi_m": 1000.0,
                         "actual": {"exists": False}}],
            "actual_thermal": [{"id": "x1", "at": [1500.0, 0.0], "w_star_mps": 2.5, "zi_m": 1000.0}]}


def case_no_way_home(goal_m: float) -> dict:
    """g1's only thermal t1 is not there; the plan took t1 for the height to visit ip1 on the way. Without it no
    route reaches the goal above the 40 m reserve, and the plan's own route, by ip1, lands out (ip1 800 m off the
    line home: at 700 m, with the 4 km goal, the plan's route arrived 2 m below or 7 m above the ground, as the
    search's end fell)."""
    return {"scenario": {"name": f"no-way-home-{goal_m:.0f}"}, "planner": {"reserve_m": 40.0, "ceiling_m": 450.0},
            "glider": [{"id": "g1", "start": [0.0, 0.0], "heading_deg": 90.0, "goal": [goal_m, 0.0],
                        "altitude_m": 300.0}],
            "interest_point": [{"id": "ip1", "at": [0.6 * goal_m, 800.0]}],
            "thermal": [{"id": "t1", "at": [1500.0, 0.0], "gain_m": 250.0, "w_star_mps": 2.5, "zi_m": 1000.0,
                         "actual": {"exists": False}}]}


def fly(tmp_path, doc: dict, name: str, *flags: str) -> tuple[dict, object]:
    path = tmp_path / f"{doc['scenario']['name']}.toml"
    path.write_text(tomli_w.dumps(doc))
    out = tmp_path / name
    main(["fly", str(path), "-o", str(out), "--rerun", "off", *flags])
    return json.loads((out / "summary.json").read_text()), out


def glider(summary: dict, gid: str) -> dict:
    return next(g for g in summary["gliders"] if g["id"] == gid)


@pytest.fixture(scope="module")
def missing(tmp_path_factory):
    folder = tmp_path_factory.mktemp("missing")
    off, _ = fly(folder, case_missing_thermal(), "off", "--replan", "off")
    on, out = fly(folder, case_missing_thermal(), "on", "--rerun", "save")
    return off, on, out


@pytest.mark.flight
def test_a_missing_thermal_is_searched_for_then_the_glider_replans_to_another_and_reaches_its_goal(missing):
    off, on, out = missing
    assert glider(off, "g1")["thermals"][0]["left_because"] == "not_found"
    assert glider(off, "g1")["outcome"] == "landed_out" and off["replans"] == []
    g1 = glider(on, "g1")
    assert [t["left_because"] for t in g1["thermals"]][0] == "not_found"
    assert g1["outcome"] == "goal" and g1["first_replan_feasible"] is True
    first = on["replans"][0]
    assert first["glider"] == "g1" and "t1 left not_found" in first["trigger"]
    assert first["after"][0] == "t2" and "t1" not in first["after"]
    assert (out / "plans" / "000.json").exists() and (out / first["plan"]).exists()
    assert all(r["latency_s"] < 30.0 for r in on["replans"])


@pytest.mark.flight
def test_the_switch_to_a_new_route_keeps_the_bank_within_its_limit(missing):
    from soar.tracks import read_tracks

    _, on, out = missing
    g1 = read_tracks(out / "tracks.npz")["g1"]
    switch = int(np.argmax(g1["plan"] > 0))
    assert switch > 0 and g1["mode"][switch] != Mode.THERMAL
    after = slice(switch, switch + int(np.searchsorted(g1["t"], g1["t"][switch] + 30.0) - switch))
    limit = math.radians(load_scenario(out.parent / "missing.toml").planner.bank_limit_deg)
    assert np.max(np.abs(g1["bank_rad"][after])) <= limit + math.radians(3.0)
    assert np.max(np.abs(np.diff(g1["bank_rad"][after]) / np.diff(g1["t"][after]))) < math.radians(60.0)


@pytest.mark.flight
def test_the_recordings_and_the_report_carry_each_plan_version(missing):
    import rerun.chunk
    from mcap.reader import make_reader

    from soar.record.mcap_log import flight_time

    _, on, out = missing
    with open(out / "flight.mcap", "rb") as f:
        scenes = [(m.log_time, json.loads(m.data)) for _, _, m in make_reader(f).iter_messages(topics=["/plan"])]
    assert len(scenes) == 1 + len(on["replans"])
    assert flight_time(scenes[-1][0]) == pytest.approx(on["replans"][-1]["t_s"], abs=1e-3)
    assert scenes[-1][1]["entities"][0]["metadata"][0]["value"] == on["replans"][-1]["plan"]
    versions = sum(chunk.num_rows for chunk in rerun.chunk.RrdReader(str(out / "flight.rrd")).store().stream()
                   if chunk.entity_path == "/world/replanned_routes/g1")
    assert versions == len(on["replans"])
    assert main(["report", str(out)]) == 0
    replans = (out / "report.md").read_text().split("## Replans")[1]
    assert "t1 left not_found" in replans and "plans/001.json" in replans


@pytest.mark.flight
def test_lift_met_by_one_glider_brings_another_home_only_when_shared(tmp_path):
    alone, _ = fly(tmp_path, case_shared_lift(), "alone", "--share-thermals", "off")
    assert glider(alone, "g2")["outcome"] == "landed_out"
    shared, _ = fly(tmp_path, case_shared_lift(), "shared")
    g2 = glider(shared, "g2")
    # at g1's report g2 either keeps t2 (not there: not found) or goes for g1's lift at once, as the heights fall
    # (both seen: 8cd1053 kept t2, the 10 Hz navigation went at once); it never climbs in t2
    assert not any(t["id"] == "t2" and t["found"] for t in g2["thermals"])
    assert any(t["id"].startswith("lift-g1") and t["found"] for t in g2["thermals"])
    assert g2["outcome"] == "goal"
    assert any("report from g1" in r["trigger"] for r in shared["replans"])


def test_the_thermal_map_drops_duds_moves_found_thermals_and_forgets_old_observations():
    forecast = (Thermal("t1", (0.0, 0.0), 0.0, 100.0), Thermal("t2", (500.0, 0.0), 0.0, 100.0))
    team = ThermalMap(forecast)
    assert team.observe(Observation("t1", 10.0, "g1", False))
    assert team.observe(Observation("t2", 20.0, "g2", True, (530.0, 10.0), 1.5))
    assert team.observe(Observation("lift-g1-1", 30.0, "g1", True, (900.0, 0.0), 2.2, new=True))
    believed = {t.id: t for t in team.thermals(40.0, 150.0)}
    assert set(believed) == {"t2", "lift-g1-1"}
    assert believed["t2"].at == (530.0, 10.0) and believed["t2"].strength_mps == 1.5
    assert believed["lift-g1-1"].gain_m == 150.0
    assert not team.observe(Observation("t1", 50.0, "g2", False))          # nothing new
    later = {t.id: t for t in team.thermals(50.0 + LIFETIME_S + 1.0, 150.0)}
    assert set(later) == {"t1", "t2"} and later["t2"].at == (500.0, 0.0)   # back to the forecast


def case_point_via_a_thermal(goal_m: float) -> dict:
    """ip1 lies off the way, out of reach without t1's climb; the goal is within a glide when 4 km away, not
    when 8 km away."""
    return {"scenario": {"name": "via"}, "planner": {"reserve_m": 40.0, "ceiling_m": 450.0},
            "glider": [{"id": "g1", "start": [0.0, 0.0], "heading_deg": 90.0, "goal": [goal_m, 0.0],
                        "altitude_m": 300.0}],
            "interest_point": [{"id": "ip1", "at": [2400.0, 2500.0]}],
            "thermal": [{"id": "t1", "at": [1500.0, 0.0], "gain_m": 250.0, "w_star_mps": 2.5, "zi_m": 1000.0}]}


@pytest.mark.parametrize("goal_m", [4000.0, 8000.0])
def test_a_replan_stakes_a_landing_on_an_unconfirmed_thermal_only_when_there_is_no_other_way(tmp_path, goal_m):
    path = tmp_path / "via.toml"
    path.write_text(tomli_w.dumps(case_point_via_a_thermal(goal_m)))
    scenario = load_scenario(path)
    replanner = Replanner(scenario, None)
    now = [GliderNow("g1", 0j, 90.0, 300.0, 0j)]
    forecast_only = replanner._solve_confirmed_first(now, {"ip1"}, scenario.thermals, [])
    confirmed = replanner._solve_confirmed_first(now, {"ip1"}, scenario.thermals, list(scenario.thermals))
    assert confirmed.plan.visits.glider("g1").sequence == ("t1", "ip1", "goal")
    expected = ("goal",) if goal_m == 4000.0 else ("t1", "ip1", "goal")      # home without t1, else with it
    assert forecast_only.plan.visits.glider("g1").sequence == expected


@pytest.mark.parametrize("flag", ["--replan", "--share-thermals"])
def test_bad_replanning_flags_are_refused(tmp_path, flag, capsys):
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps(case_missing_thermal()))
    with pytest.raises(SystemExit) as exit_:
        main(["fly", str(path), "-o", str(tmp_path / "x"), flag, "maybe"])
    assert exit_.value.code == 2


@pytest.mark.flight
def test_a_sweep_flies_every_sample_each_way(tmp_path):
    from soar.batch import load_sweep, tasks

    base = tmp_path / "base.toml"
    base.write_text(tomli_w.dumps(case_missing_thermal()))
    sweep_file = tmp_path / "sweep.toml"
    sweep_file.write_text('[sweep]\nname = "ways"\nbase = "base.toml"\nsamples = 2\nreplan = [true, false]\n'
                          'share_thermals = [true, false]\n[vary]\nthermal_position_error_m = { uniform = [0, 50] }\n')
    sweep = load_sweep(sweep_file)
    assert sweep["modes"] == [(True, True), (True, False), (False, False)]
    runs = tasks(sweep, tmp_path / "out", "none")
    assert len(runs) == 6 and {(t.replan, t.share_thermals) for t in runs} == set(sweep["modes"])
    assert {t.run_id.split("-")[-3] for t in runs} == {"shared", "alone", "noreplan"}
    by_sample = {}
    for t in runs:                                     # each way flies the same derived scenario and seed
        text = Path(t.scenario_path).read_text().replace(t.run_id, "RUN")
        by_sample.setdefault(t.run_id.split("-")[-2], set()).add((text, t.seed))
    assert len(by_sample) == 2 and all(len(ways) == 1 for ways in by_sample.values())


def test_a_bad_replan_list_in_a_sweep_is_named(tmp_path):
    from planner.scenario import ScenarioError
    from soar.batch import load_sweep

    base = tmp_path / "base.toml"
    base.write_text(tomli_w.dumps(case_missing_thermal()))
    sweep_file = tmp_path / "sweep.toml"
    sweep_file.write_text('[sweep]\nname = "w"\nbase = "base.toml"\nsamples = 1\nreplan = ["yes"]\n')
    with pytest.raises(ScenarioError, match="sweep.replan"):
        load_sweep(sweep_file)
