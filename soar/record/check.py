"""``soar check DIR``: what a run folder holds and whether its files are complete.

A complete MCAP has a summary and footer; one cut short by a kill has neither, and is read record by record
(``StreamReader``) up to its last complete chunk.
"""
from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader


def json_decoder_factory():
    from mcap.decoder import DecoderFactory

    class JsonDecoderFactory(DecoderFactory):
        def decoder_for(self, message_encoding, schema):
            return (lambda data: json.loads(data)) if message_encoding == "json" else None

    return JsonDecoderFactory()


def read_complete(path: Path) -> dict:
    """Channel message counts and time range of a complete MCAP (raises on a torn one)."""
    with open(path, "rb") as f:
        summary = make_reader(f, validate_crcs=True).get_summary()
        if summary is None or summary.statistics is None:
            raise McapError("no summary")
        channels = {c.id: c.topic for c in summary.channels.values()}
        stats = summary.statistics
        counts = {channels[k]: v for k, v in stats.channel_message_counts.items()}
        return {"complete": True, "counts": counts, "messages": stats.message_count,
                "start_s": stats.message_start_time / 1e9, "end_s": stats.message_end_time / 1e9}


def recover(path: Path) -> dict:
    """Everything readable up to the last complete record of a torn MCAP."""
    topics: dict[int, str] = {}
    counts: Counter = Counter()
    last = 0
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False, validate_crcs=True).records:
                if isinstance(record, Channel):
                    topics[record.id] = record.topic
                elif isinstance(record, Message):
                    counts[topics.get(record.channel_id, str(record.channel_id))] += 1
                    last = max(last, record.log_time)
        except (McapError, EOFError, ValueError):
            pass
    return {"complete": False, "counts": dict(counts), "messages": sum(counts.values()), "end_s": last / 1e9}


def inspect_mcap(path: Path) -> dict:
    try:
        return read_complete(path)
    except Exception:            # a torn file fails in several ways inside the reader; recovery decides
        return recover(path)


def check_run(folder: str | Path) -> tuple[list[str], bool]:
    """Lines describing the folder, and whether everything in it is complete."""
    folder = Path(folder)
    lines, ok = [], True
    for name in ("plan.json", "summary.json", "tracks.npz"):
        present = (folder / name).exists()
        ok &= present
        lines.append(f"{name}: {'present' if present else 'MISSING'}")
    mcap = folder / "flight.mcap"
    if mcap.exists():
        info = inspect_mcap(mcap)
        ok &= info["complete"]
        state = "complete" if info["complete"] else "INCOMPLETE (no summary/footer: recovered up to the last complete chunk)"
        lines.append(f"flight.mcap: {state}, {info['messages']} messages up to t = {info['end_s']:.1f} s")
        lines += [f"  {topic}: {count}" for topic, count in sorted(info["counts"].items())]
    else:
        ok = False
        lines.append("flight.mcap: MISSING")
    rrd = folder / "flight.rrd"
    if rrd.exists():
        lines.append(f"flight.rrd: {_rrd_state(rrd)}")
    return lines, ok


def _rrd_state(path: Path) -> str:
    import warnings

    import rerun.chunk

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        reader = rerun.chunk.RrdReader(str(path))
        recordings = reader.recordings()
    torn = any("no footer" in str(w.message) for w in caught)
    return f"{'INCOMPLETE (no footer)' if torn else 'complete'}, {len(recordings)} recording(s)"
