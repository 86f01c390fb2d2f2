"""The one mission pipeline, shared by ``soar fly`` and every batch run: scenario -> plan -> flight ->
telemetry -> summary (the report is built from the folder afterwards, by ``soar.report``)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import planner
from planner.air import ThermalField
from planner.planning import require_flyable
from planner.plans import Plan, read_plan, write_plan
from planner.scenario import Scenario, load_scenario
from sim.flight import GliderFlight, fly_plan
from soar.record import open_recorders
from soar.summary import mission_summary, write_summary
from soar.tracks import write_tracks


@dataclass
class MissionResult:
    scenario: Scenario
    plan: Plan
    flights: list[GliderFlight]
    summary: dict
    folder: Path

    @property
    def all_at_goal(self) -> bool:
        return all(f.outcome == "goal" for f in self.flights)


def run_mission(scenario_path: str | Path, folder: str | Path, seed: int = 0, plan_path: str | Path | None = None,
                record: str = "all", live: tuple = ()) -> MissionResult:
    """Plan the scenario (or read ``plan_path``), fly it, and write plan.json, the recordings (``record``: none,
    mcap or all), summary.json and tracks.npz into ``folder``. Raises ScenarioError on bad input and
    InfeasibleScenario when there is nothing flyable."""
    scenario = load_scenario(scenario_path)
    plan = read_plan(plan_path, scenario) if plan_path else planner.plan(scenario)
    require_flyable(plan)
    folder = Path(folder)
    write_plan(plan, folder / "plan.json")
    air = ThermalField.of(scenario)
    recorders = open_recorders(folder, scenario, plan, seed, scenario_path, air, record, live)
    flights = fly_plan(scenario, plan, air, recorders=tuple(recorders))
    summary = mission_summary(scenario, plan, flights, seed)
    write_summary(summary, folder / "summary.json")
    write_tracks(flights, folder / "tracks.npz")
    return MissionResult(scenario, plan, flights, summary, folder)
