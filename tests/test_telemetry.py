"""Telemetry read back with the libraries' own readers: MCAP (mcap) and Rerun (.rrd), plus the recovery of a
run killed mid-write."""
from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import rerun.chunk
from mcap.reader import make_reader

from soar.cli import main
from soar.record.check import json_decoder_factory, recover
from soar.tracks import read_tracks

pytestmark = pytest.mark.flight
RUNS = Path(__file__).resolve().parent.parent / "runs"
FOXGLOVE = {"pose": "foxglove.PoseInFrame", "tf": "foxglove.FrameTransform", "fix": "foxglove.LocationFix",
            "events": "foxglove.Log", "state": "coopsoar.GliderState", "energy": "coopsoar.Energy"}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("telemetry")
    assert main(["fly", str(RUNS / "checks" / "one_thermal.toml"), "-o", str(out), "--seed", "3"]) == 0
    return out, json.loads((out / "summary.json").read_text()), read_tracks(out / "tracks.npz")


def rerun_cli() -> str:
    """The rerun executable installed with rerun-sdk next to this interpreter (PATH may lack it, e.g. pyenv)."""
    beside = Path(sys.executable).parent / "rerun"
    return str(beside) if beside.exists() else (shutil.which("rerun") or "rerun")


def messages(path: Path, topic: str):
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[json_decoder_factory()])
        return [(schema.name, m.log_time, decoded) for schema, _, m, decoded in reader.iter_decoded_messages(topics=[topic])]


def test_mcap_channels_schemas_and_counts(run):
    out, summary, tracks = run
    with open(out / "flight.mcap", "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summ = reader.get_summary()
        counts = {summ.channels[c].topic: n for c, n in summ.statistics.channel_message_counts.items()}
        schema_of = {c.topic: summ.schemas[c.schema_id].name for c in summ.channels.values()}
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = {a.name for a in reader.iter_attachments()}
        assert summ.chunk_indexes and all(c.compression == "zstd" for c in summ.chunk_indexes)
    steps = len(tracks["g1"]["t"])
    for channel, schema in FOXGLOVE.items():
        topic = f"/glider/g1/{channel}"
        assert schema_of[topic] == schema
        if channel != "events":
            assert counts[topic] == steps
    assert schema_of["/plan"] == "foxglove.SceneUpdate"
    assert counts["/glider/g1/events"] >= 3                  # thermal entered, left, goal
    assert metadata["run"]["scenario"] == "one_thermal" and metadata["run"]["seed"] == "3"
    assert {"one_thermal.toml", "plan.json"} <= attachments


def test_mcap_records_agree_with_tracks_and_summary(run):
    out, summary, tracks = run
    glider = summary["gliders"][0]
    state = messages(out / "flight.mcap", "/glider/g1/state")
    energy = messages(out / "flight.mcap", "/glider/g1/energy")
    heights = np.array([m["height_m"] for _, _, m in state])
    assert np.array_equal(heights, tracks["g1"]["height_m"])
    flown = np.array([m["flown_height_loss_m"] for _, _, m in energy])
    assert np.allclose(flown, glider["start_height_m"] - heights)
    last = energy[-1][2]
    # the flight ends on capture 30 m before the goal: 30 m / glide ratio 20 of planned loss are never reached
    assert last["predicted_height_loss_m"] == pytest.approx(glider["predicted_height_loss_m"], abs=30.0 / 20.0 + 0.1)
    assert last["flown_height_loss_m"] == pytest.approx(glider["flown_height_loss_m"], abs=0.5)
    assert all(m["error_m"] == pytest.approx(m["flown_height_loss_m"] - m["predicted_height_loss_m"])
               for _, _, m in energy)
    poses = messages(out / "flight.mcap", "/glider/g1/pose")
    q = poses[0][2]["pose"]["orientation"]
    assert sum(v * v for v in q.values()) == pytest.approx(1.0)
    assert [t for _, t, _ in poses] == sorted(t for _, t, _ in poses)
    scene = messages(out / "flight.mcap", "/plan")[0][2]
    ids = {e["id"] for e in scene["entities"]}
    assert {"route/g1", "thermal/t1"} <= ids


def test_rrd_holds_the_expected_entities_and_rows(run):
    out, summary, tracks = run
    with warnings.catch_warnings():
        warnings.simplefilter("error")                    # a missing footer would warn
        reader = rerun.chunk.RrdReader(str(out / "flight.rrd"))
    (recording,) = reader.recordings()
    rows: dict[str, int] = {}
    for chunk in reader.store().stream():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    steps = len(tracks["g1"]["t"])
    for name in ("height", "planned_height", "energy_error", "airspeed", "bank", "climb"):
        assert rows[f"/plots/{name}/g1"] == steps
    assert rows["/world/gliders/g1"] == steps
    for static in ("/world/routes/g1", "/world/tracks/g1", "/world/thermals/t1", "/world/terrain",
                   "/height_vs_arc/planned/g1", "/height_vs_arc/flown/g1"):
        assert rows[static] >= 1
    assert rows["/events"] >= 3
    verify = subprocess.run([rerun_cli(), "rrd", "verify", str(out / "flight.rrd")], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr


def test_soar_check_says_complete(run, capsys):
    out, _, _ = run
    assert main(["check", str(out)]) == 0
    text = capsys.readouterr().out
    assert "flight.mcap: complete" in text and "flight.rrd: complete" in text


def test_soar_check_finds_zeros_written_into_the_middle_of_the_mcap(run, tmp_path, capsys):
    out = shutil.copytree(run[0], tmp_path / "damaged")
    mcap = out / "flight.mcap"
    data = bytearray(mcap.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(64)
    mcap.write_bytes(bytes(data))
    assert main(["check", str(out)]) == 1
    text = capsys.readouterr().out
    assert "flight.mcap: DAMAGED" in text, text
    assert main(["report", str(out)]) == 1            # the report finds it too
    capsys.readouterr()


def test_the_mcap_and_the_igc_files_share_one_clock(run):
    """The flight's t = 0 is noon UTC of the IGC files' date on the MCAP's clock as well (log times and the
    messages' own time stamps, ns since the Unix epoch): the IGC's first fix and the MCAP's state at that second
    have the same time."""
    import datetime

    from soar.formats.igc import read_igc

    out, _, _ = run
    first_fix = read_igc(out / "igc" / "g1.igc")["fix_records"][1][0]["datetime"].replace(tzinfo=datetime.timezone.utc)
    noon = datetime.datetime.combine(first_fix.date(), datetime.time(12), tzinfo=datetime.timezone.utc)
    with open(out / "flight.mcap", "rb") as f:
        assert make_reader(f).get_summary().statistics.message_start_time == int(noon.timestamp()) * 10 ** 9
    states = messages(out / "flight.mcap", "/glider/g1/state")
    fix_s = (first_fix - noon).total_seconds()
    _, log_time, state = min(states, key=lambda m: abs(m[2]["t"] - fix_s))
    assert log_time == pytest.approx(int(first_fix.timestamp()) * 10 ** 9, abs=1e6)        # within a millisecond
    pose = messages(out / "flight.mcap", "/glider/g1/pose")[states.index((_, log_time, state))][2]
    assert pose["timestamp"]["sec"] * 10 ** 9 + pose["timestamp"]["nsec"] == log_time
    scene = messages(out / "flight.mcap", "/plan")[0][2]
    assert scene["entities"][0]["lifetime"] == {"sec": 0, "nsec": 0}          # a duration: 0 is for ever


def _start_flight(out: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "soar", "fly", str(RUNS / "thesis" / "s1.toml"), "-o",
                             str(out), "--rerun", "off"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _wait_for_chunks(path: Path, size: int, process: subprocess.Popen) -> None:
    deadline = time.monotonic() + 120
    while not (path.exists() and path.stat().st_size > size):
        assert process.poll() is None and time.monotonic() < deadline, "flight ended before the kill"
        time.sleep(0.05)


def test_killed_flight_is_recovered_up_to_the_last_chunk(tmp_path, capsys):
    process = _start_flight(tmp_path)
    _wait_for_chunks(tmp_path / "flight.mcap", 600_000, process)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    with open(tmp_path / "flight.mcap", "rb") as f:
        with pytest.raises(Exception):
            make_reader(f).get_summary().statistics
    recovered = recover(tmp_path / "flight.mcap")
    assert not recovered["complete"] and recovered["messages"] > 1000
    assert recovered["counts"]["/glider/g1/state"] == recovered["counts"]["/glider/g1/energy"] or \
        abs(recovered["counts"]["/glider/g1/state"] - recovered["counts"]["/glider/g1/energy"]) <= 1
    assert recovered["end_s"] > 10.0
    assert main(["check", str(tmp_path)]) == 1
    assert "INCOMPLETE" in capsys.readouterr().out


def test_sigterm_closes_the_mcap_cleanly(tmp_path):
    process = _start_flight(tmp_path)
    _wait_for_chunks(tmp_path / "flight.mcap", 300_000, process)
    process.send_signal(signal.SIGTERM)
    process.wait(timeout=30)
    assert process.returncode != 0
    assert b"Traceback" not in process.stderr.read()
    with open(tmp_path / "flight.mcap", "rb") as f:
        summary = make_reader(f, validate_crcs=True).get_summary()
    assert summary.statistics.message_count > 1000


def test_rerun_connect_streams_to_a_live_receiver_and_still_saves(tmp_path):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    live = tmp_path / "live.rrd"
    # SIGINT ends the receiver cleanly; a test run in the background (CI) inherits SIGINT ignored, so restore it
    receiver = subprocess.Popen([rerun_cli(), "--save", str(live), "--port", str(port)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 30
        while True:                                        # wait until the receiver listens
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
                break
            except OSError:
                assert time.monotonic() < deadline and receiver.poll() is None
                time.sleep(0.1)
        out = tmp_path / "run"
        assert main(["fly", str(RUNS / "checks" / "one_thermal.toml"), "-o", str(out), "--rerun", "connect",
                     f"rerun+http://127.0.0.1:{port}/proxy"]) == 0
        time.sleep(1.0)
    finally:
        receiver.send_signal(signal.SIGINT)
        receiver.wait(timeout=30)
    steps = len(read_tracks(out / "tracks.npz")["g1"]["t"])
    for path in (live, out / "flight.rrd"):                # the viewer side and the file both hold the flight
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            chunks = list(rerun.chunk.RrdReader(str(path)).stream())
        rows = sum(c.num_rows for c in chunks if c.entity_path == "/plots/height/g1")
        assert rows == steps
