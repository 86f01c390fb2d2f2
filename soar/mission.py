"""The one mission pipeline, shared by ``soar fly`` and every batch run: scenario -> plan -> flight ->
telemetry -> summary (the report is built from the folder afterwards, by ``soar.report``)."""
from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass, field
from pathlib import Path

import planner
from planner import Plan, Scenario, ScenarioError, ThermalField, plan_to_dict, read_plan, require_flyable, write_plan
from sim.flight import GliderFlight, fly_plan
from sim.params import check_flyable
from sim.replanning import Replanner
from soar.formats.cup import load_scenario, resolved_scenario_text, scenario_digest
from soar.formats.hooks import LAYOUT_NAME, write_flight_files
from soar.locks import locked
from soar.record import close_all, open_recorders, recorder_failures
from soar.summary import RunSummary, mission_summary, write_summary
from soar.tracks import write_tracks


@dataclass
class MissionResult:
    scenario: Scenario
    plan: Plan
    flights: list[GliderFlight]
    summary: RunSummary
    folder: Path
    recorder_failures: list[str] = field(default_factory=list)   # one line each: the recordings that failed

    @property
    def all_at_goal(self) -> bool:
        return all(f.outcome == "goal" for f in self.flights)


#: The files a run writes under fixed names. One that is in a folder without being listed in its manifest is the
#: user's: a run into that folder is refused (it would write over it), ``--overwrite`` or not.
RUN_FILES = ("plan.json", "summary.json", "tracks.npz", "flight.mcap", "flight.rrd", "report.md", "report.html",
             LAYOUT_NAME)
MANIFEST = ".coopsoar-run.json"      # what a run wrote, and for which scenario (``RunFolder``)
STAGING = ".coopsoar-new"            # a run that replaces another is written here, and moved in once complete
LOCK = ".coopsoar.lock"              # held (flock) by the run writing into the folder
RUN_PATTERNS = (".partial-*", "report_*.png", "scenario-*.toml", "igc/*.igc", "plans/*.json", "plans/.partial-*",
                "igc/.partial-*")   # the names of the rest of what a run writes: the manifest tells whose they are


def planned_here(folder: Path, digest: str) -> Path | None:
    """``folder/plan.json`` when ``soar plan`` wrote it for the scenario of ``digest`` and no run has been recorded
    in the folder since (a plan a run wrote belongs to that run)."""
    path = folder / "plan.json"
    return path if not (folder / MANIFEST).exists() and _plan_digest(path) == digest else None


def _plan_digest(path: Path) -> str | None:
    """The scenario digest a plan.json records, or None (no such file, not a plan, no digest)."""
    import json

    try:
        digest = json.loads(path.read_text(encoding="utf-8")).get("scenario_digest")
    except (OSError, UnicodeDecodeError, ValueError, AttributeError):
        return None
    return digest if isinstance(digest, str) else None


def _files(folder: Path) -> set[str]:
    """The files under ``folder`` (relative, posix) named as a run names its files, our own bookkeeping left out."""
    found = [folder / name for name in RUN_FILES] + [p for pattern in RUN_PATTERNS for p in folder.glob(pattern)]
    return {p.relative_to(folder).as_posix() for p in found if p.is_file() and p.name != ".partial-" + MANIFEST}


def _read_manifest(folder: Path) -> dict | None:
    import json

    try:
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ScenarioError(folder / MANIFEST, "file", str(folder / MANIFEST), f"not readable ({exc}): remove it "
                            "and the run's files by hand, or choose another -o folder") from None
    if not isinstance(manifest, dict) or not all(isinstance(manifest.get(k, []), list) for k in ("files", "kept")):
        raise ScenarioError(folder / MANIFEST, "document", None, "not a run manifest")
    return manifest


def earlier_run(folder: Path) -> set[str]:
    """The files of the run recorded in ``folder``: those its manifest lists or, when that run never finished
    (killed), every file but those that were there before it; without a manifest, a plan.json that soar plan
    wrote (it records its scenario's digest)."""
    manifest = _read_manifest(folder) if folder.is_dir() else None
    if manifest is None:
        return {"plan.json"} if _plan_digest(folder / "plan.json") is not None else set()
    present = _files(folder)
    if manifest.get("complete"):
        return present & set(map(str, manifest["files"]))
    return present - set(map(str, manifest["kept"]))


class RunFolder:
    """The output folder of one run, as a context manager: locked against a second run for as long as this one
    writes (``flock``, released on exit and by the kernel on a kill); refused when it holds an earlier run unless
    ``overwrite``, or a file of the user's a run would write over; written in place when it holds no run, else
    in ``STAGING`` inside it, and moved in, replacing only the earlier run's files, once complete. ``path`` is
    where to write. The scenario being flown is never removed; the plan being flown (``plan``) is not an earlier
    run's file, and becomes this run's (it writes plan.json). The manifest lists what the run wrote: written first
    (``complete`` false, with the files that were there before), then on every way out of an in-place run, and
    on completion of a staged one."""

    def __init__(self, folder: str | Path, overwrite: bool, digest: str, scenario: str | Path,
                 plan: str | Path | None = None):
        self.folder, self.overwrite, self.digest = Path(folder), overwrite, digest
        self.keep = {Path(k).resolve() for k in (scenario, plan) if k is not None}
        self.plan = Path(plan).resolve() if plan is not None else None
        self.path = self.folder

    def __enter__(self) -> RunFolder:
        folder = self.folder
        if folder.exists() and not folder.is_dir():
            raise ScenarioError(folder, "output", str(folder), "is a file, not a folder")
        folder.mkdir(parents=True, exist_ok=True)
        self._lock = locked(folder, LOCK, "soar run")
        try:
            self.old = {name for name in earlier_run(folder) if (folder / name).resolve() not in self.keep}
            self._refuse_unless_free()
            if self.old:
                import shutil

                self.path = folder / STAGING
                shutil.rmtree(self.path, ignore_errors=True)        # a replacement killed before it completed
                self.path.mkdir()
            self.before = {name for name in _files(self.path) if (self.path / name).resolve() != self.plan}
            self._write_manifest(complete=False)
        except BaseException:
            self._lock.close()
            raise
        return self

    def _refuse_unless_free(self) -> None:
        folder = self.folder
        if self.old and not self.overwrite:
            raise ScenarioError(folder, "output", str(folder), f"holds an earlier run ({sorted(self.old)[0]}, ...): "
                                "give --overwrite to replace it, or another -o folder")
        theirs = [name for name in RUN_FILES if (folder / name).exists() and name not in self.old
                  and (folder / name).resolve() not in self.keep]
        if theirs:
            raise ScenarioError(folder, "output", str(folder), f"holds {theirs[0]}, which no run of ours recorded "
                                "writing (no manifest lists it): a run would write over it; move it, or choose "
                                "another -o folder")

    def __exit__(self, kind, exc, traceback) -> None:
        try:
            if self.path == self.folder and kind is None:
                self._write_manifest(complete=True)
            elif self.path == self.folder:
                with contextlib.suppress(OSError):     # a full disk: the manifest written first says "incomplete"
                    self._write_manifest(complete=False)
            elif kind is None:
                self._swap_in()
        finally:
            self._lock.close()

    def _write_manifest(self, complete: bool, files: set[str] | None = None) -> None:
        import json

        files = _files(self.path) - self.before if files is None else files
        manifest = {"format_version": 1, "complete": complete, "scenario_digest": self.digest,
                    "files": sorted(files) if complete else [], "kept": sorted(self.before)}
        path = self.path / MANIFEST
        try:
            _atomic(path, lambda tmp: tmp.write_text(json.dumps(manifest, indent=1) + "\n"))
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None

    def _swap_in(self) -> None:
        """Replace the earlier run by the complete new one: its files removed (but for those being flown), the new
        ones renamed over, the manifest last."""
        import shutil

        new = _files(self.path)
        for name in sorted(self.old - new):
            if (self.folder / name).resolve() not in self.keep:
                (self.folder / name).unlink(missing_ok=True)
        for name in sorted(new):
            (self.folder / name).parent.mkdir(parents=True, exist_ok=True)
            os.replace(self.path / name, self.folder / name)
        self.path = self.folder
        self._write_manifest(complete=True, files=new)
        shutil.rmtree(self.folder / STAGING, ignore_errors=True)
        for folder in sorted({(self.folder / n).parent for n in self.old}, reverse=True):
            with contextlib.suppress(OSError):
                folder.rmdir()                              # plans/, igc/ when nothing is left in them


def run_mission(scenario_path: str | Path, folder: str | Path, seed: int = 0, plan_path: str | Path | None = None,
                record: str = "all", live: tuple = (), overwrite: bool = False, replan: bool = True,
                share_thermals: bool = True, then=None) -> MissionResult:
    """Plan the scenario (or read ``plan_path``), fly it (replanning in flight unless ``replan`` is off, on a
    thermal map the team shares unless ``share_thermals`` is off), and write plan.json, plans/NNN.json (the
    initial plan and every replan), the recordings (``record``: none, mcap or all), summary.json and tracks.npz
    into ``folder``, with the manifest of a :class:`RunFolder`; ``then(result)`` writes more of the run (the
    report) before it counts as complete. Raises ScenarioError on bad input (and on a folder holding an earlier
    run, unless ``overwrite``, or one another run is writing), AircraftError on an aircraft that cannot fly, and
    InfeasibleScenario when there is nothing flyable. Everything is checked before the first file is written;
    the recorders are closed on every path out, set-up included."""
    scenario, plan = flyable_plan(scenario_path, plan_path)
    digest = scenario_digest(scenario_path)
    with RunFolder(folder, overwrite, digest, scenario_path, plan_path) as run:
        result = _mission_into(run.path, scenario_path, scenario, plan, digest, seed, record, live, replan,
                               share_thermals)
        if then is not None:
            then(result)
    result.folder = Path(folder)
    return result


def _mission_into(folder: Path, scenario_path: str | Path, scenario: Scenario, plan: Plan, digest: str, seed: int,
                  record: str, live: tuple, replan: bool, share_thermals: bool) -> MissionResult:
    """Fly the plan, writing every file of the run into ``folder``."""
    air = ThermalField.actual(scenario)                   # the physics' air; the planner and autopilot see the forecast
    write_plan(plan, folder / "plan.json", digest)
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
    summary = mission_summary(scenario, plan, flights, seed, {"replan": replan, "share_thermals": share_thermals},
                              [r.as_dict() for r in replanner.log] if replanner else [])
    _atomic(folder / "summary.json", lambda path: write_summary(summary, path))
    _atomic(folder / "tracks.npz", lambda path: write_tracks(flights, path))
    write_flight_files(folder, scenario, plan_to_dict(plan), {f.id: f.records for f in flights})
    return MissionResult(scenario, plan, flights, summary, folder, recorder_failures(recorders))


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
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:                 # a full disk, a late SIGTERM: no torn temporary file left behind
        tmp.unlink(missing_ok=True)
        raise
