"""Telemetry of flights: MCAP logs (``mcap_log``) and Rerun recordings (``rerun_log``). Both implement the
simulator's ``sim.flight.Recorder`` protocol — ``record(glider, FlightRecord)`` at the logging rate,
``event(glider, event)`` and ``close()`` — and ``sim.flight.fly_plan`` closes them on every path out."""
from __future__ import annotations

from pathlib import Path

RECORD_LEVELS = ("none", "mcap", "all")


def open_recorders(folder: Path, scenario, plan, seed: int, scenario_file, air, record: str = "all",
                   live: tuple = ()) -> list:
    """The recorders of one mission: none, the MCAP log, or the MCAP log and the Rerun recording (streamed
    live too when ``live`` is ("spawn",) or ("connect", address))."""
    if record == "none":
        return []
    from soar.record.mcap_log import McapRecorder

    recorders = [McapRecorder(Path(folder) / "flight.mcap", scenario, plan, seed, scenario_file, air)]
    if record == "all":
        from soar.record.rerun_log import RerunRecorder

        recorders.append(RerunRecorder(Path(folder) / "flight.rrd", scenario, plan, seed, air, live))
    return recorders
