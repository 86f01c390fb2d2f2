"""Recorders never cost the run: a live Rerun viewer that cannot be reached is a one-line warning at the start
and the flight records to flight.rrd; a recording that fails is isolated (every other file is written, exit 6)."""
from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from soar.cli import EXIT_RECORDER_FAILED, main
from soar.formats.igc import read_igc_fixes
from soar.record.check import rrd_summary

RUNS = Path(__file__).resolve().parent.parent / "runs"
DEMO = RUNS / "demo.toml"
SHORT = RUNS / "checks" / "one_thermal.toml"


def assert_every_other_file_written(out: Path, rrd_complete: bool = True) -> None:
    summary = json.loads((out / "summary.json").read_text())
    assert summary["gliders"] and (out / "report.md").exists() and (out / "report.html").exists()
    for g in summary["gliders"]:
        assert len(read_igc_fixes(out / "igc" / f"{g['id']}.igc")["t"]) > 10
    with open(out / "flight.mcap", "rb") as f:
        assert make_reader(f, validate_crcs=True).get_summary().statistics.message_count > 1000
    if rrd_complete:
        assert rrd_summary(out / "flight.rrd")["complete"]


def fly_timed(argv: list[str], env: dict) -> tuple[int, float, list[tuple[float, str]]]:
    """Run ``soar fly`` in a process: exit code, wall time, and each stderr line with when it came."""
    start = time.monotonic()
    process = subprocess.Popen([sys.executable, "-m", "soar", "fly", *argv], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True, env=env)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend((time.monotonic() - start, line.strip())
                                                          for line in process.stderr))
    reader.start()
    try:
        code = process.wait(timeout=120)
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGKILL)
        reader.join(5)
    return code, time.monotonic() - start, lines


@pytest.mark.flight
@pytest.mark.parametrize("live", [["connect", "127.0.0.1:1"], ["spawn"]], ids=["closed-port", "no-display"])
def test_an_unreachable_viewer_is_a_warning_at_the_start_and_the_demo_completes(tmp_path, live):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")}
    out = tmp_path / "run"
    code, wall_s, lines = fly_timed([str(DEMO), "-o", str(out), "--rerun", *live], env)
    assert code == 0, lines
    assert wall_s < 30.0, (wall_s, lines)
    warnings = [(t, line) for t, line in lines if line.startswith("warning:")]
    assert len(warnings) == 1 and len(lines) == 1, lines
    assert warnings[0][0] < 15.0, warnings    # at the start: after the interpreter and the planner (3-9 s on 2 busy cores)
    assert "no live Rerun viewer" in warnings[0][1] and "flight.rrd" in warnings[0][1]
    assert_every_other_file_written(out)


@pytest.fixture
def silent_port():
    """A port that accepts connections and never answers: the case in which Rerun's gRPC sink waits for ever."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held = []
    threading.Thread(target=lambda: held.extend(server.accept() for _ in iter(int, 1)), daemon=True).start()
    yield server.getsockname()[1]
    server.close()


@pytest.mark.flight
def test_a_port_that_is_not_a_viewer_is_a_warning_and_nothing_waits(tmp_path, silent_port, capsys):
    start = time.monotonic()
    assert main(["fly", str(SHORT), "-o", str(tmp_path / "run"), "--rerun", "connect", f"127.0.0.1:{silent_port}"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "does not answer as a Rerun viewer" in err[0], err
    assert time.monotonic() - start < 60.0
    assert_every_other_file_written(tmp_path / "run")


@pytest.mark.flight
def test_a_failing_rerun_recording_costs_only_flight_rrd(tmp_path, monkeypatch, capsys):
    import rerun as rr

    def writer_failed(*args, **kwargs):            # what Rerun raises when its file sink cannot write
        raise RuntimeError("failed to write to sink: No space left on device")

    monkeypatch.setattr(rr.RecordingStream, "send_columns", writer_failed)
    out = tmp_path / "run"
    assert main(["fly", str(SHORT), "-o", str(out)]) == EXIT_RECORDER_FAILED
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "recording failed" in err[0] and str(out / "flight.rrd") in err[0], err
    assert_every_other_file_written(out, rrd_complete=False)


@pytest.mark.flight
def test_a_failing_mcap_costs_only_flight_mcap(tmp_path, monkeypatch, capsys):
    from soar.record.mcap_log import McapRecorder

    def disk_full(self, glider, record):           # the OSError a full disk gives the MCAP writer
        raise OSError(28, "No space left on device", str(self.path))

    monkeypatch.setattr(McapRecorder, "record", disk_full)
    out = tmp_path / "run"
    assert main(["fly", str(SHORT), "-o", str(out)]) == EXIT_RECORDER_FAILED
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(out / "flight.mcap") in err[0] and "No space left" in err[0], err
    assert json.loads((out / "summary.json").read_text())["gliders"]
    assert (out / "report.html").exists() and list((out / "igc").glob("*.igc"))
    assert rrd_summary(out / "flight.rrd")["complete"]


def test_a_real_viewer_answers_the_probe(tmp_path):
    from soar.record.viewer import unanswered

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = subprocess.Popen(["rerun", "--serve-grpc", "--port", str(port)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)     # the CLI runs the viewer as a child
    try:
        url = f"rerun+http://127.0.0.1:{port}/proxy"
        deadline = time.monotonic() + 20.0
        while unanswered(url, timeout_s=0.5) is not None and time.monotonic() < deadline:
            time.sleep(0.2)
        assert unanswered(url) is None
    finally:
        os.killpg(server.pid, signal.SIGKILL)
        server.wait()
    assert unanswered(url) is not None                    # gone: no longer a viewer
