"""Rerun recording of a mission (``flight.rrd``), with a default blueprint: 3D view (terrain plane, thermals,
planned routes, flown tracks, glider poses), time series of height (planned and flown), energy error, airspeed,
bank and climb rate, height against planned arc length, and the event log.

Rows are buffered and sent with ``send_columns`` (per-call ``log`` would cost more than the flight), only the
rows not sent yet: every SAVE_FLUSH_S (60) simulated seconds when saving, each batch pushed to the file at once,
so that a SIGKILL loses at most that interval of rows, a second or two of the harness's wall time. Each flush costs
about 4 ms whatever its size (a ``send_columns`` call costs ~0.3 ms in Rerun's bindings, and a flush makes 8-13 of
them), so its interval sets the recorder's cost: measured on s1's records, best of 5, 18 us per record every 30 s,
14 us every 60 s, 10 us every 120 s (the flight loop's own tick is about 100 us). Every LIVE_FLUSH_S simulated
seconds when streaming to a viewer. One RecordingStream per mission, its id derived from scenario, seed and glider
set, no wall-clock timeline: the same run gives the same recording.
"""
from __future__ import annotations

import errno
import fcntl
import os
import shutil
import struct
import tempfile
import termios
import threading
import time
import uuid
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from planner import Plan
from sim.records import RECORD_FIELDS, FlightRecord
from soar.record.common import (
    PlannedHeight,
    event_text,
    field_circle,
    planned_route_3d,
    route_samples,
    thermal_cylinder,
)
from soar.record.guard import signals_deferred, warn
from soar.record.viewer import no_display, unanswered

LIVE_FLUSH_S = 5.0
LIVE_CLOSE_S = 5.0           # the final flush waits this long for a live viewer
SAVE_FLUSH_S = float(os.environ.get("COOPSOAR_RRD_FLUSH_S", "60.0"))   # simulated seconds a SIGKILL may lose
VIEWER_PORT = 9876
SERIES = ("height", "planned_height", "energy_error", "airspeed", "bank", "climb")
COLUMN = {name: k for k, name in enumerate(RECORD_FIELDS)}


def recording_id(scenario_name: str, seed: int, gliders: list[str]) -> str:
    return str(uuid.uuid5(uuid.NAMESPACE_URL, f"coopsoar/{scenario_name}/{seed}/{'+'.join(sorted(gliders))}"))


def live_viewer(live: tuple) -> str | None:
    """The URL of the viewer to stream to as well as to the file: ``("connect", url)``'s, or for ``("spawn",)``
    one of our own (started unless one already listens on VIEWER_PORT). None, after a one-line warning, when it
    does not answer: the flight then records to flight.rrd alone."""
    if not live:
        return None
    url = live[1] if live[0] == "connect" else f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy"
    why = unanswered(url) if live[0] == "connect" else _spawned(url)
    if why is not None:
        warn(f"no live Rerun viewer: {why}; recording to flight.rrd only")
        return None
    return url


def _spawned(url: str) -> str | None:
    """Start a viewer (Rerun waits up to about 6 s for it to listen); why it cannot be streamed to, or None."""
    if unanswered(url) is None:              # a viewer is already listening there: stream to it
        return None
    if (why := no_display()) is not None:    # a viewer would exit at once (after Rerun's 6 s wait for it)
        return why
    try:
        rr.spawn(port=VIEWER_PORT, connect=False)
    except Exception as exc:                 # no rerun executable, or it failed to start
        return f"the viewer could not be started ({' '.join(str(exc).split())})"
    return unanswered(url)


def blueprint() -> rrb.Blueprint:
    plots = [rrb.TimeSeriesView(origin=f"/plots/{name}", name=name) for name in SERIES]
    return rrb.Blueprint(rrb.Horizontal(
        rrb.Spatial3DView(origin="/world", name="3D"),
        rrb.Vertical(*plots),
        rrb.Vertical(rrb.Spatial2DView(origin="/height_vs_arc", name="height vs planned arc length"),
                     rrb.TextLogView(origin="/events", name="events")),
        column_shares=[2, 1, 1]))


class RerunRecorder:
    def __init__(self, path: str | Path, scenario, plan: Plan, seed: int, air, live: tuple = ()):
        gliders = [g.id for g in plan.routes.gliders]
        self.rec = rr.RecordingStream("coopsoar", recording_id=recording_id(scenario.name, seed, gliders))
        self.rec.set_log_time_enabled(False)
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        viewer = live_viewer(live)
        self.live = viewer is not None
        self.flush_every = LIVE_FLUSH_S if self.live else SAVE_FLUSH_S
        self.pump = RrdPump(self.path)
        sinks = [rr.FileSink(self.pump.fifo)] + ([rr.GrpcSink(viewer)] if viewer else [])
        self.rows: dict[str, list] = {g: [] for g in gliders}      # every row; the tracks are drawn from them
        self.sent: dict[str, int] = {g: 0 for g in gliders}        # rows already sent as columns
        self.events: list[tuple[float, str]] = []
        self.flushed_at = 0.0
        self._closed = False
        self.rec.set_sinks(*sinks, default_blueprint=blueprint())   # the file always, a viewer when asked
        try:                                      # a failure or a signal during set-up still closes the file
            self.planned = PlannedHeight(scenario, plan)
            self._static(scenario, plan, air)
        except BaseException:
            self.close()
            raise

    def _static(self, scenario, plan: Plan, air) -> None:
        rec = self.rec
        rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        places = np.array([w.at for w in scenario.waypoints + scenario.landing_fields] + [g.start for g in scenario.gliders]
                          + [g.goal for g in scenario.gliders]).reshape(-1, 2)
        centre, half = places.mean(axis=0), (np.ptp(places, axis=0) + 1000.0) / 2
        rec.log("/world/terrain", rr.Boxes3D(centers=[[centre[0], centre[1], -0.5]], half_sizes=[[*half, 0.5]],
                                             colors=[[120, 150, 100]], fill_mode="solid"), static=True)
        for t in air.thermals:
            top, radius = thermal_cylinder(t)
            rec.log(f"/world/thermals/{t.id}", rr.Cylinders3D(lengths=[top], radii=[radius],
                                                              centers=[[t.at[0], t.at[1], top / 2]],
                                                              colors=[[255, 140, 0, 60]]), static=True)
        rec.log("/world/interest_points", rr.Points3D([[p.at[0], p.at[1], 5.0] for p in scenario.interest_points],
                                                      radii=8.0, colors=[[40, 200, 40]],
                                                      labels=[p.id for p in scenario.interest_points]), static=True)
        self._landing_fields(scenario.landing_fields)
        for g in plan.routes.gliders:
            route = planned_route_3d(g, self.planned.models[g.id], self.planned.start[g.id])
            rec.log(f"/world/routes/{g.id}", rr.LineStrips3D([route[:, :3]], colors=[[30, 100, 230]]), static=True)
            rec.log(f"/height_vs_arc/planned/{g.id}", rr.LineStrips2D([route[:, [3, 2]]],
                                                                          colors=[[30, 100, 230]]), static=True)

    def _landing_fields(self, fields) -> None:
        """Each landing field: a marker labelled with its id, and the circle of its radius on the ground."""
        if not fields:
            return
        ids, circles = [f.id for f in fields], [field_circle(f) for f in fields]
        self.rec.log("/world/landing_fields", rr.Points3D([[f.at[0], f.at[1], 2.0] for f in fields], radii=10.0,
                                                          colors=[[30, 150, 50]], labels=ids), static=True)
        self.rec.log("/world/landing_fields/radius", rr.LineStrips3D(
            [np.c_[c, np.full(len(c), 0.5)] for c in circles], colors=[[30, 150, 50]],
            labels=ids), static=True)

    def record(self, glider: str, record: FlightRecord) -> None:
        s, predicted = self.planned.at(glider, record.s_m)
        self.rows[glider].append((*record, s, self.planned.start[glider] - predicted))
        if record.t - self.flushed_at >= self.flush_every:
            self.flushed_at = record.t
            try:
                self.flush()
            except RuntimeError as exc:       # Rerun's file writer failed (a full disk)
                raise OSError(errno.EIO, f"the Rerun recording could not be written ({' '.join(str(exc).split())})",
                              str(self.path)) from None
            self._sync()

    def _sync(self) -> None:
        """Push what was sent through Rerun's batcher to the file now (it would otherwise sit in memory for up to
        its flush tick, and a SIGKILL would lose it); a live sink is not waited for."""
        try:
            self.rec.flush(timeout_sec=0.0 if self.live else 5.0)
        except Exception:                 # a slow sink: the rows are still queued, and the final flush waits
            return
        if not self.live:
            self.pump.drain()

    def route(self, glider: str, t: float, route, version: int) -> None:
        """A replan's new route, on the timeline from ``t`` (the initial plan's stays static beside it)."""
        xyz = [[z.real, z.imag, h] for z, h in route_samples(route)]
        self.rec.set_time("sim_time", duration=t)
        self.rec.log(f"/world/replanned_routes/{glider}", rr.LineStrips3D([xyz], colors=[[120, 200, 255]],
                                                                          labels=[f"plan {version:03d}"]))

    def _send_estimates(self, glider: str, a: np.ndarray) -> None:
        """While thermalling: the EKF's estimate (centre, radius, strength) and the actual centre at the glider's
        height, as points in the 3D view and as plots, so a reviewer can watch the filter converge."""
        c = COLUMN
        rows = a[np.isfinite(a[:, c["estimate_x"]])]
        if not len(rows):
            return
        t = rr.TimeColumn("sim_time", duration=rows[:, c["t"]])
        for name, x, y, colour in (("estimate", "estimate_x", "estimate_y", [250, 200, 0]),
                                   ("actual", "actual_x", "actual_y", [250, 60, 200])):
            xyz = rows[:, [c[x], c[y], c["height_m"]]]
            points = rr.Points3D.columns(positions=xyz, colors=[colour] * len(xyz), radii=[3.0] * len(xyz))
            self.rec.send_columns(f"/world/thermal_{name}/{glider}", indexes=[t], columns=[*points])
        error = np.hypot(rows[:, c["estimate_x"]] - rows[:, c["actual_x"]], rows[:, c["estimate_y"]] - rows[:, c["actual_y"]])
        for name, values in (("estimate_centre_error", error), ("estimate_radius", rows[:, c["estimate_radius_m"]]),
                             ("estimate_strength", rows[:, c["estimate_strength_mps"]])):
            self.rec.send_columns(f"/plots/{name}/{glider}", indexes=[t], columns=rr.Scalars.columns(scalars=values))

    def event(self, glider: str, event: dict) -> None:
        self.events.append((event["t"], f"{glider} {event['type']}: {event_text(event)}"))
        if event["type"] == "separation_loss" and glider == event["gliders"][0]:
            self._separation_loss(event)

    def _separation_loss(self, event: dict) -> None:
        """A loss of separation as it begins: a red line between the two gliders (their latest records: the
        monitor sees the logging step both have just recorded), labelled with the distances."""
        a, b = event["gliders"]
        c = COLUMN
        ends = [[row[c["x"]], row[c["y"]], row[c["height_m"]]] for row in (self.rows[a][-1], self.rows[b][-1])]
        label = f"{a}-{b}: {event['horizontal_m']:.0f} m apart, {event['vertical_m']:.0f} m above"
        self.rec.set_time("sim_time", duration=event["t"])
        self.rec.log(f"/world/separation/{a}-{b}", rr.LineStrips3D([ends], colors=[[230, 30, 30]], labels=[label]))

    def flush(self) -> None:
        """Send the rows not sent yet as columns."""
        for glider, rows in self.rows.items():
            pending, self.sent[glider] = rows[self.sent[glider]:], len(rows)
            if not pending:
                continue
            a = np.array(pending, dtype=float)
            t = rr.TimeColumn("sim_time", duration=a[:, COLUMN["t"]])
            c = COLUMN
            height, planned = a[:, c["height_m"]], a[:, -1]
            series = {"height": height, "planned_height": planned, "energy_error": planned - height,
                      "airspeed": a[:, c["airspeed_mps"]], "bank": np.degrees(a[:, c["bank_rad"]]),
                      "climb": a[:, c["climb_mps"]]}
            for name, values in series.items():
                self.rec.send_columns(f"/plots/{name}/{glider}", indexes=[t], columns=rr.Scalars.columns(scalars=values))
            self.rec.send_columns(f"/world/gliders/{glider}", indexes=[t], columns=rr.Transform3D.columns(
                translation=a[:, [c["x"], c["y"], c["height_m"]]]))
            self._send_estimates(glider, a)
        if self.events:
            times, texts = zip(*sorted(self.events))
            self.rec.send_columns("/events", indexes=[rr.TimeColumn("sim_time", duration=list(times))],
                                  columns=rr.TextLog.columns(text=list(texts)))
            self.events.clear()

    def close(self) -> None:
        """Send what is left and the tracks, and finish the file (Ctrl-C and SIGTERM held back meanwhile)."""
        if self._closed:
            return
        self._closed = True
        with signals_deferred():
            try:
                self._finish()
            except RuntimeError as exc:       # Rerun's file writer failed: an I/O error, naming the file
                raise OSError(errno.EIO, f"the Rerun recording could not be written ({' '.join(str(exc).split())})",
                              str(self.path)) from None
            except OSError as exc:            # our copy of the pipe to the file failed (a full disk)
                raise OSError(exc.errno, f"the Rerun recording could not be written ({exc.strerror})",
                              str(self.path)) from None

    def _finish(self) -> None:
        try:
            self.flush()
            for glider, rows in self.rows.items():
                if rows:
                    a = np.array(rows, dtype=float)
                    c = COLUMN
                    self.rec.log(f"/world/tracks/{glider}", rr.LineStrips3D(
                        [a[:, [c["x"], c["y"], c["height_m"]]]], colors=[[220, 40, 40]]), static=True)
                    self.rec.log(f"/height_vs_arc/flown/{glider}", rr.LineStrips2D(
                        [a[:, [len(RECORD_FIELDS), c["height_m"]]]], colors=[[220, 40, 40]]), static=True)
        finally:
            try:
                self._final_flush()
                self.rec.disconnect()
            finally:
                self.pump.close()

    def _final_flush(self) -> None:
        """Everything to the file; a live viewer that went away meanwhile is waited for LIVE_CLOSE_S at most (Rerun
        would retry for minutes), and only warned about: the file has the whole recording."""
        if not self.live:
            self.rec.flush()
            return
        try:
            self.rec.flush(timeout_sec=LIVE_CLOSE_S)
        except Exception as exc:
            warn(f"the live Rerun viewer did not take the whole recording ({' '.join(str(exc).split())}); "
                 f"{self.path} has it")


class RrdPump:
    """flight.rrd written through a pipe: Rerun's file sink writes into a FIFO and a thread of ours copies it to
    the file. On a full disk Rerun 0.46's own file writer can stall, and then its flush, its disconnect and even
    the interpreter's exit wait for ever (seen on a 1 MiB tmpfs, one run in two). A pipe never fills a disk, and
    the copy keeps draining it after a failed write, so Rerun always finishes and the error is ours to raise."""

    def __init__(self, path: Path):
        self.out = open(path, "wb")
        self.folder = tempfile.mkdtemp(prefix="coopsoar-rrd-")
        self.fifo = os.path.join(self.folder, "flight.rrd")
        os.mkfifo(self.fifo)
        self.read_end = os.open(self.fifo, os.O_RDONLY | os.O_NONBLOCK)    # a blocking open waits for a writer
        os.set_blocking(self.read_end, True)
        self.held_open = os.open(self.fifo, os.O_WRONLY)      # no end of file before Rerun has opened its end
        self.error: OSError | None = None
        self.thread = threading.Thread(target=self._copy, name="coopsoar-rrd", daemon=True)
        self.thread.start()

    def _copy(self) -> None:
        while data := os.read(self.read_end, 1 << 16):
            if self.error is None:
                try:
                    self.out.write(data)
                    self.out.flush()
                except (OSError, ValueError) as exc:       # ValueError: closed by close() after its wait
                    self.error = exc if isinstance(exc, OSError) else OSError(errno.EIO, "Rerun wrote after its end")

    def drain(self, timeout_s: float = 2.0) -> None:
        """Wait (a little) until what Rerun has written into the pipe is in the file: a SIGKILL then keeps it."""
        deadline = time.monotonic() + timeout_s
        while _unread(self.read_end) and time.monotonic() < deadline:
            time.sleep(0.001)

    def close(self) -> None:
        """Once Rerun has let go of the pipe: the last bytes, then the copy's error, if any."""
        os.close(self.held_open)
        self.thread.join(timeout=60.0)
        if self.thread.is_alive():          # the copy is left to end with the process (its pipe stays open)
            self.error = self.error or OSError(errno.ETIMEDOUT, "Rerun did not finish writing within 60 s")
        else:
            os.close(self.read_end)
        shutil.rmtree(self.folder, ignore_errors=True)
        try:
            self.out.close()
        except OSError as exc:
            self.error = self.error or exc
        if self.error is not None:
            raise self.error


def _unread(fd: int) -> int:
    """Bytes waiting in a pipe."""
    return struct.unpack("i", fcntl.ioctl(fd, termios.FIONREAD, b"\0\0\0\0"))[0]
