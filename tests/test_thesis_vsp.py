"""The behaviours of thesis figures 2.4-2.7, on the scenario files in runs/thesis/, with every solver."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from planner.scenario import load_scenario
from planner.vsp import SOLVERS, plan_visits
from soar.cli import main

pytestmark = pytest.mark.usefixtures("lns_kernel")        # its solvers include lns
THESIS = Path(__file__).resolve().parent.parent / "runs" / "thesis"


def sequences(name: str, solver: str) -> dict[str, list[str]]:
    scenario = load_scenario(THESIS / f"{name}.toml")
    plan = plan_visits(scenario, solver)
    ids = [w.id for w in scenario.waypoints]
    return {g.id: [ids[j] for j in seq] for g, seq in zip(scenario.gliders, plan.sequences)}


solvers = pytest.mark.parametrize("solver", sorted(SOLVERS))


@solvers
def test_fig2_4_order_of_two_points_swaps(solver):
    assert sequences("fig2_4a", solver) == {"g1": ["ip1", "ip2"]}
    assert sequences("fig2_4b", solver) == {"g1": ["ip2", "ip1"]}


@solvers
def test_fig2_5_point_moves_to_other_gliders_route(solver):
    before, after = sequences("fig2_5a", solver), sequences("fig2_5b", solver)
    assert "ip3" in before["g1"] and "ip3" not in before["g2"]
    assert "ip3" in after["g2"] and "ip3" not in after["g1"]
    assert "t1" not in before["g1"] + before["g2"] + after["g1"] + after["g2"]


@solvers
def test_fig2_6_thermal_taken_once_start_energy_no_longer_suffices(solver):
    assert sequences("fig2_6a", solver) == {"g1": ["ip1", "ip2"]}
    after = sequences("fig2_6b", solver)["g1"]
    assert "t1" in after and {"ip1", "ip2"} <= set(after)


@solvers
def test_fig2_7_falling_start_energy(solver):
    assert sequences("fig2_7a", solver) == {"g1": ["ip1", "ip2"]}
    assert sequences("fig2_7b", solver) == {"g1": ["t1", "ip1", "ip2"]}
    low = sequences("fig2_7c", solver)["g1"]
    assert "t1" not in low and len(low) == 1


def test_plan_json_has_the_documented_fields(tmp_path, capsys):
    out = tmp_path / "plan.json"
    assert main(["plan", str(THESIS / "fig2_6b.toml"), "--solver", "blgs", "-o", str(out), "--vsp-only"]) == 0
    doc = json.loads(out.read_text())
    assert doc["scenario"] == "fig2_6b" and doc["solver"] == "blgs"
    glider = doc["vsp"]["gliders"][0]
    assert glider["id"] == "g1" and glider["sequence"][-1] == "goal" and "t1" in glider["sequence"]
    assert glider["energy_m"] == pytest.approx((270.0 - 30.0) * 20.0)
    assert doc["vsp"]["total_cost_m"] == pytest.approx(glider["cost_m"])
    assert doc["vsp"]["unvisited"] == []
    assert {"time_s", "upper_expanded", "lower_expanded"} <= set(doc["vsp"]["stats"])
    printed = capsys.readouterr().out
    assert "start -> ip1 -> t1 -> ip2 -> goal" in printed
