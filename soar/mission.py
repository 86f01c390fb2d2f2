"""The one mission pipeline, shared by ``soar fly`` and every batch run: scenario -> plan -> flight ->
telemetry -> summary (the report is built from the folder afterwards, by ``soar.report``)."""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import planner
from planner.air import ThermalField
from planner.planning import require_flyable
from planner.plans import Plan, plan_to_dict, read_plan, write_plan
from planner.scenario import Scenario, ScenarioError
from sim.flight import GliderFlight, fly_plan
from sim.params import check_flyable
from sim.replanning import Replanner
from soar.formats.cup import load_scenario, resolved_scenario_text
from soar.formats.hooks import LAYOUT_NAME, write_flight_files
from soar.record import close_all, open_recorders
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


#: What a run writes into its folder (and ``--overwrite`` removes before a re-run: nothing else is touched).
RUN_FILES = ("plan.json", "summary.json", "tracks.npz", "flight.mcap", "flight.rrd", "report.md", "report.html",
             LAYOUT_NAME)
RUN_PATTERNS = ("report_*.png", "scenario-*.toml", ".partial-*", "igc/*.igc", "plans/*.json")


def run_files(folder: Path) -> list[Path]:
    """The files of an earlier run in a folder."""
    found = [folder / name for name in RUN_FILES if (folder / name).exists()]
    return found + [p for pattern in RUN_PATTERNS for p in sorted(folder.glob(pattern))]


def prepare_folder(folder: Path, overwrite: bool) -> None:
    """A folder that holds an earlier run is refused (ScenarioError, exit 2) unless ``overwrite``, which removes
    that run's files first, so a new run is never mixed with an old one (a killed re-run leaves only its own
    files). Other files in the folder are kept."""
    if folder.exists() and not folder.is_dir():
        raise ScenarioError(folder, "output", str(folder), "is a file, not a folder")
    old = run_files(folder) if folder.is_dir() else []
    if old and not overwrite:
        raise ScenarioError(folder, "output", str(folder), f"holds an earlier run ({old[0].name}, ...): give "
                            "--overwrite to replace it, or another -o folder")
    for path in old:
        path.unlink()
    folder.mkdir(parents=True, exist_ok=True)


def run_mission(scenario_path: str | Path, folder: str | Path, seed: int = 0, plan_path: str | Path | None = None,
                record: str = "all", live: tuple = (), overwrite: bool = False, replan: bool = True,
                share_thermals: bool = True) -> MissionResult:
    """Plan the scenario (or read ``plan_path``), fly it (replanning in flight unless ``replan`` is off, on a
    thermal map the team shares unless ``share_thermals`` is off), and write plan.json, plans/NNN.json (the
    initial plan and every replan), the recordings (``record``: none, mcap or all), summary.json and tracks.npz
    into ``folder``. Raises ScenarioError on bad input (and on a folder
    holding an earlier run, unless ``overwrite``), AircraftError on an aircraft that cannot fly, and
    InfeasibleScenario when there is nothing flyable. Everything is checked before the first file is written;
    the recorders are closed on every path out, set-up included."""
    scenario, plan = flyable_plan(scenario_path, plan_path)
    air = ThermalField.actual(scenario)                   # the physics' air; the planner and autopilot see the forecast
    folder = Path(folder)
    prepare_folder(folder, overwrite)
    write_plan(plan, folder / "plan.json")
    recorders: list = []
    replanner = Replanner(scenario, plan, share_thermals) if replan else None
    try:
        open_recorders(folder, scenario, plan, seed, _self_describing(scenario_path, folder), air, record, live,
                       opened=recorders)
        flights = fly_plan(scenario, plan, air, recorders=tuple(recorders), seed=seed, replanner=replanner)
    finally:
        close_all(recorders)
    versions = replanner.versions if replanner else [plan]
    for k, version in enumerate(versions):
        write_plan(version, folder / "plans" / f"{k:03d}.json")
    summary = mission_summary(scenario, plan, flights, seed)
    summary["replanning"] = {"replan": replan, "share_thermals": share_thermals}
    summary["replans"] = [r.as_dict() for r in replanner.log] if replanner else []
    _atomic(folder / "summary.json", lambda path: write_summary(summary, path))
    _atomic(folder / "tracks.npz", lambda path: write_tracks(flights, path))
    write_flight_files(folder, scenario, plan_to_dict(plan), {f.id: f.records for f in flights})
    return MissionResult(scenario, plan, flights, summary, folder)


def flyable_plan(scenario_path: str | Path, plan_path: str | Path | None = None) -> tuple[Scenario, Plan]:
    """The scenario as every part of the application reads it, its aircraft checked flyable, and its plan (made, or
    read from ``plan_path``) checked to have routes within their limits: what ``run_mission`` flies. Raises
    ScenarioError, AircraftError or InfeasibleScenario."""
    scenario = load_scenario(scenario_path)
    check_flyable(scenario.aircraft)
    plan = read_plan(plan_path, scenario) if plan_path else planner.plan(scenario)
    require_flyable(plan)
    return scenario, plan


def _self_describing(scenario_path: str | Path, folder: Path) -> Path:
    """The scenario file the run attaches to its recording: the file itself, or, when it names SeeYou
    waypoints, a copy with the names resolved (the run folder then needs no CUP file to be reported)."""
    text = resolved_scenario_text(scenario_path)
    if text is None:
        return Path(scenario_path)
    path = folder / f"scenario-{Path(scenario_path).stem}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _atomic(path: Path, write) -> None:
    """Write through a temporary file and rename: a kill never leaves the file half written."""
    tmp = path.with_name(".partial-" + path.name)
    write(tmp)
    os.replace(tmp, path)
