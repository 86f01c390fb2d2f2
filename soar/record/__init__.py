"""Telemetry of flights: MCAP logs (``mcap_log``) and Rerun recordings (``rerun_log``). Both implement the
simulator's ``sim.flight.Recorder`` protocol — ``record(glider, FlightRecord)`` at the logging rate,
``event(glider, event)`` and ``close()`` — and ``sim.flight.fly_plan`` closes them on every path out."""
from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from pathlib import Path

RECORD_LEVELS = ("none", "mcap", "all")
DEFERRED_SIGNALS = {signal.SIGINT, signal.SIGTERM}


@contextmanager
def signals_deferred():
    """Hold Ctrl-C and SIGTERM back while a file is being finished (its footer written): they are delivered,
    and acted on, right after. Nests; a no-op off the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, DEFERRED_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def close_all(recorders) -> None:
    """Close every recorder (each close is idempotent), with the signals held back until all are closed."""
    with signals_deferred():
        errors = []
        for recorder in recorders:
            try:
                recorder.close()
            except Exception as exc:          # one recorder failing to close must not leave the next open
                errors.append(exc)
        if errors:
            raise errors[0]


def open_recorders(folder: Path, scenario, plan, seed: int, scenario_file, air, record: str = "all",
                   live: tuple = (), opened: list | None = None) -> list:
    """The recorders of one mission: none, the MCAP log, or the MCAP log and the Rerun recording (streamed
    live too when ``live`` is ("spawn",) or ("connect", address)). Each is appended to ``opened`` as soon as it
    exists, so that the caller closes it whatever happens next; if one fails to open, those before it are
    closed here."""
    recorders = [] if opened is None else opened
    if record == "none":
        return recorders
    from soar.record.mcap_log import McapRecorder

    try:
        recorders.append(McapRecorder(Path(folder) / "flight.mcap", scenario, plan, seed, scenario_file, air))
        if record == "all":
            from soar.record.rerun_log import RerunRecorder

            recorders.append(RerunRecorder(Path(folder) / "flight.rrd", scenario, plan, seed, air, live))
    except BaseException:
        close_all(recorders)
        raise
    return recorders
