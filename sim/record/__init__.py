"""Telemetry of flights: MCAP logs (``mcap_log``) and Rerun recordings (``rerun_log``), both fed by the mission
runner at the logging rate through the same two calls, ``record(glider, row)`` and ``event(glider, event)``,
and closed in every path (``close``: ``sim.flight.fly_plan`` closes them when the flight ends, however)."""
from __future__ import annotations

from pathlib import Path

RECORD_LEVELS = ("none", "mcap", "all")


def open_recorders(folder: Path, scenario, document: dict, seed: int, scenario_file, air, record: str = "all",
                   live: tuple = ()) -> list:
    """The recorders of one mission: none, the MCAP log, or the MCAP log and the Rerun recording (streamed
    live too when ``live`` is ("spawn",) or ("connect", address))."""
    if record == "none":
        return []
    from sim.record.mcap_log import McapRecorder

    recorders = [McapRecorder(Path(folder) / "flight.mcap", scenario, document, seed, scenario_file, air)]
    if record == "all":
        from sim.record.rerun_log import RerunRecorder

        recorders.append(RerunRecorder(Path(folder) / "flight.rrd", scenario, document, seed, air, live))
    return recorders
