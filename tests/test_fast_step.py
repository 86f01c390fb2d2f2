"""The fast forms of the flight step's parts against the models they stand for."""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import orjson
import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from planner import point_updraft
from planner.air import ThermalField
from planner.scenario import Thermal, wind_vector
from soar.cli import main
from soar.record.mcap_log import MessageAppender


def spec(ident, at, model, strength, size, top) -> Thermal:
    return Thermal(ident, at, 0.0, None, model, strength, size, top)


def test_the_point_field_is_compiled_once_per_field_and_is_what_the_field_answers():
    """The flight asks the compiled one-point field (``point_updraft``) at every tick: it is built once per field,
    and ``updraft_at`` is that function (test_one_home holds it to the vectorised definition)."""
    rng = np.random.default_rng(17)
    specs = [spec("a", (0.0, 0.0), "allen", 2.5, 1200.0, 1200.0), spec("b", (700.0, 300.0), "gaussian", 3.0, 60.0, 900.0)]
    for field in (ThermalField(specs, wind_vector(200.0, 3.0), 0.2, 4000.0 ** 2), ThermalField([], sink_mps=0.5)):
        fast = point_updraft(field)
        assert point_updraft(field) is fast
        x, y, z = rng.uniform(-900, 1500, 50), rng.uniform(-600, 1300, 50), rng.uniform(-5, 2600, 50)
        assert [fast(*p) for p in zip(x.tolist(), y.tolist(), z.tolist())] == \
            [field.updraft_at(*p) for p in zip(x.tolist(), y.tolist(), z.tolist())]


@pytest.mark.flight
def test_report_from_the_flight_in_memory_equals_the_report_read_back_from_the_mcap(s1_run, tmp_path):
    """soar fly builds its report from the records it has just flown; soar report on the folder reads the MCAP
    back: the two reports are the same, text and pictures."""
    out = shutil.copytree(s1_run, tmp_path / "s1")
    from_memory = {p.name: p.read_bytes() for p in out.glob("report*")}
    for path in out.glob("report*"):
        path.unlink()
    assert main(["report", str(out)]) == 0
    assert {p.name: p.read_bytes() for p in out.glob("report*")} == from_memory
    assert len(from_memory) >= 4                                  # md, html, map and a height picture per glider


def _mcap_bytes(path: Path, fast: bool) -> bytes:
    """A file of 3000 messages on three channels over several chunks, three at a time, out of time order now and
    then, written through MessageAppender or through mcap's own Writer.add_message."""
    rng = np.random.default_rng(3)
    with open(path, "wb") as f:
        writer = Writer(f, chunk_size=4096, compression=CompressionType.ZSTD)
        writer.start(profile="", library="test")
        schema = writer.register_schema("s", "jsonschema", b"{}")
        channels = tuple(writer.register_channel(f"/c{k}", "json", schema) for k in range(3))
        appender = MessageAppender(writer, 4096)
        for k in range(1000):
            t = int(k * 3e8) + int(rng.integers(0, 9e8))
            datas = tuple(orjson.dumps({"k": k, "x": float(rng.normal()), "pad": "x" * int(rng.integers(0, 300))})
                          for _ in channels)
            if fast:
                appender.add_all(channels, t, datas)
            else:
                for channel, data in zip(channels, datas):
                    writer.add_message(channel, log_time=t, data=data, publish_time=t)
        writer.finish()
    return path.read_bytes()


def test_message_appender_writes_what_the_mcap_writer_writes(tmp_path):
    fast, reference = _mcap_bytes(tmp_path / "fast.mcap", True), _mcap_bytes(tmp_path / "ref.mcap", False)
    assert fast == reference
    with open(tmp_path / "fast.mcap", "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        assert sum(reader.get_summary().statistics.channel_message_counts.values()) == 3000
        assert len(list(reader.iter_messages(topics=["/c1"]))) == 1000
