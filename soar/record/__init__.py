"""Telemetry of flights: MCAP logs (``mcap_log``) and Rerun recordings (``rerun_log``). Both implement the
simulator's ``sim.flight.Recorder`` protocol — ``record(glider, FlightRecord)`` at the logging rate,
``event(glider, event)`` and ``close()`` — and ``sim.flight.fly_plan`` closes them on every path out."""
from __future__ import annotations

from pathlib import Path

from soar.record.guard import signals_deferred

RECORD_LEVELS = ("none", "mcap", "all")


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


def describe(exc: Exception) -> str:
    """An exception as one line, naming its file when it has one."""
    where = f"{exc.filename}: " if isinstance(exc, OSError) and exc.filename else ""
    text = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
    return where + " ".join(f"{text or type(exc).__name__}".split())


class Isolated:
    """A recorder whose failure costs only its own file: its first exception is kept (``failure``, one line), it
    is closed and then left out, and the flight and the other recorders go on. Ctrl-C and SIGTERM pass through."""

    def __init__(self, recorder, name: str):
        self.recorder, self.name, self.failure = recorder, name, None

    def record(self, glider: str, record) -> None:
        if self.failure is None:
            try:
                self.recorder.record(glider, record)
            except Exception as exc:
                self._failed(exc)

    def event(self, glider: str, event: dict) -> None:
        if self.failure is None:
            try:
                self.recorder.event(glider, event)
            except Exception as exc:
                self._failed(exc)

    def route(self, glider: str, t: float, route, version: int) -> None:
        if self.failure is None:
            try:
                self.recorder.route(glider, t, route, version)
            except Exception as exc:
                self._failed(exc)

    def close(self) -> None:
        try:
            self.recorder.close()
        except Exception as exc:
            self.failure = self.failure or self._text(exc)

    def _failed(self, exc: Exception) -> None:
        self.failure = self._text(exc)
        self.close()

    def _text(self, exc: Exception) -> str:
        text = describe(exc)
        return text if self.name in text else f"{self.name}: {text}"


def recorder_failures(recorders) -> list[str]:
    """One line per recorder that failed (``Isolated.failure``), naming its file."""
    return [r.failure for r in recorders if getattr(r, "failure", None)]


def open_recorders(folder: Path, scenario, plan, seed: int, scenario_file, air, record: str = "all",
                   live: tuple = (), opened: list | None = None) -> list:
    """The recorders of one mission, each ``Isolated``: none, the MCAP log, or the MCAP log and the Rerun
    recording (streamed live too when ``live`` is ("spawn",) or ("connect", url) and the viewer answers). Each is
    appended to ``opened`` as soon as it exists, so that the caller closes it whatever happens next; one that
    fails to open is there with its failure, and the others are opened all the same."""
    recorders = [] if opened is None else opened
    if record == "none":
        return recorders
    from soar.record.mcap_log import McapRecorder

    makers = [("flight.mcap", McapRecorder, (scenario, plan, seed, scenario_file, air))]
    if record == "all":
        from soar.record.rerun_log import RerunRecorder

        makers.append(("flight.rrd", RerunRecorder, (scenario, plan, seed, air, live)))
    try:
        for name, kind, arguments in makers:
            path = Path(folder) / name
            try:
                recorders.append(Isolated(kind(path, *arguments), str(path)))
            except Exception as exc:
                recorders.append(Isolated(_Closed(), str(path)))
                recorders[-1].failure = recorders[-1]._text(exc)
    except BaseException:
        close_all(recorders)
        raise
    return recorders


class _Closed:
    """What stands for a recorder that failed to open."""

    def close(self) -> None:
        pass
