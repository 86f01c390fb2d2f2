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

from soar.record.mcap_log import flight_time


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
                "start_s": flight_time(stats.message_start_time), "end_s": flight_time(stats.message_end_time)}


def stream_records(path: Path):
    """Every record of an MCAP up to the first that cannot be read (a torn file fails in several ways inside
    the reader: McapError, EOFError, struct.error, ValueError, zstd errors...), then stops: never raises on the
    file's contents."""
    try:
        with open(path, "rb") as f:
            records = StreamReader(f, skip_magic=False, validate_crcs=True).records
            while True:
                try:
                    record = next(records)
                except StopIteration:
                    return
                except Exception:
                    return
                yield record
    except OSError:
        return


def recover(path: Path) -> dict:
    """Everything readable up to the last complete record of a torn MCAP."""
    topics: dict[int, str] = {}
    counts: Counter = Counter()
    last = None
    for record in stream_records(path):
        if isinstance(record, Channel):
            topics[record.id] = record.topic
        elif isinstance(record, Message):
            counts[topics.get(record.channel_id, str(record.channel_id))] += 1
            last = record.log_time if last is None else max(last, record.log_time)
    end_s = flight_time(last) if last is not None else 0.0
    return {"complete": False, "counts": dict(counts), "messages": sum(counts.values()), "end_s": end_s}


def read_messages(path: Path, wanted=lambda topic: True) -> tuple[list[tuple[str, dict]], list, bool]:
    """(topic, decoded JSON) of every message on a wanted topic, the attachments, and whether the file was
    complete; a torn file gives what precedes the tear. Raises OSError only when the file cannot be opened."""
    from mcap.records import Attachment

    with open(path, "rb"):
        pass
    try:
        with open(path, "rb") as f:
            reader = make_reader(f, validate_crcs=True, decoder_factories=[json_decoder_factory()])
            if reader.get_summary() is None:
                raise McapError("no summary")
            attachments = list(reader.iter_attachments())
            messages = [(channel.topic, decoded) for _, channel, _, decoded
                        in reader.iter_decoded_messages(log_time_order=False) if wanted(channel.topic)]
            return messages, attachments, True
    except Exception:            # torn: read it record by record, as far as it goes
        pass
    topics: dict[int, str] = {}
    messages, attachments = [], []
    for record in stream_records(path):
        if isinstance(record, Channel):
            topics[record.id] = record.topic
        elif isinstance(record, Attachment):
            attachments.append(record)
        elif isinstance(record, Message) and wanted(topics.get(record.channel_id, "")):
            try:
                messages.append((topics[record.channel_id], json.loads(record.data)))
            except (KeyError, ValueError):
                break
    return messages, attachments, False


def damage(path: Path) -> str | None:
    """What is wrong inside an MCAP that has its summary and footer (None when nothing): every record read in turn,
    each chunk decompressed and its CRC checked, as the reader's ``validate_crcs`` does."""
    try:
        with open(path, "rb") as f:
            for _ in StreamReader(f, skip_magic=False, validate_crcs=True).records:
                pass
    except Exception as exc:     # a CRC mismatch, a zstd frame that does not decompress, a record cut short...
        return f"{type(exc).__name__}: {' '.join(str(exc).split())[:120]}"
    return None


def inspect_mcap(path: Path) -> dict:
    """Counts, time range and state of an MCAP: complete, damaged (a chunk that fails its CRC or does not read)
    with what was recovered before the damage, or torn (no summary/footer) with what precedes the tear."""
    try:
        info = read_complete(path)
    except Exception:            # a torn file fails in several ways inside the reader; recovery decides
        return recover(path)
    problem = damage(path)
    return info if problem is None else {**recover(path), "damage": problem}


def _json_state(path: Path) -> str | None:
    """None when the JSON file is whole, else what is wrong with it."""
    try:
        json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        return f"DAMAGED (not readable JSON: {' '.join(str(exc).split())[:120]})"
    return None


def _npz_state(path: Path) -> str | None:
    import numpy as np

    try:
        with np.load(path) as archive:
            for key in archive.files:
                archive[key]
    except Exception as exc:                 # zipfile.BadZipFile, EOFError, ValueError, zlib.error ...
        return f"DAMAGED (not a readable archive: {type(exc).__name__}: {' '.join(str(exc).split())[:120]})"
    return None


def _manifest_state(folder: Path) -> tuple[list[str], bool]:
    """What the run's manifest (``soar.mission.RunFolder``) says: a run stopped before it finished, or a file it
    wrote that is gone, is not complete."""
    from soar.mission import MANIFEST

    path = folder / MANIFEST
    if not path.exists():
        return [], True
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
        complete, files = bool(manifest["complete"]), [str(f) for f in manifest["files"]]
    except (OSError, UnicodeDecodeError, ValueError, TypeError, KeyError) as exc:
        return [f"{MANIFEST}: DAMAGED (not a run manifest: {' '.join(str(exc).split())[:120]})"], False
    if not complete:
        return [f"{MANIFEST}: INCOMPLETE (the run was stopped, or failed, before it finished)"], False
    missing = [name for name in files if not (folder / name).exists()]
    if missing:
        return [f"{MANIFEST}: {len(missing)} of the run's {len(files)} files MISSING ({missing[0]}, ...)"], False
    return [f"{MANIFEST}: a finished run, its {len(files)} files present"], True


def check_run(folder: str | Path) -> tuple[list[str], bool]:
    """Lines describing the folder, and whether everything in it is complete. Never raises on a damaged file."""
    folder = Path(folder)
    if not folder.is_dir():
        return [f"{folder}: not a folder"], False
    lines, ok = _manifest_state(folder)
    for name, state in (("plan.json", _json_state), ("summary.json", _json_state), ("tracks.npz", _npz_state)):
        path = folder / name
        if not path.exists():
            ok = False
            lines.append(f"{name}: MISSING")
            continue
        problem = state(path)
        ok &= problem is None
        lines.append(f"{name}: {problem or 'present, readable'}")
    mcap = folder / "flight.mcap"
    if mcap.exists():
        info = inspect_mcap(mcap)
        ok &= info["complete"]
        state = ("complete" if info["complete"] else
                 f"DAMAGED ({info['damage']}: recovered up to the damaged chunk)" if "damage" in info else
                 "INCOMPLETE (no summary/footer: recovered up to the last complete chunk)")
        lines.append(f"flight.mcap: {state}, {info['messages']} messages up to t = {info['end_s']:.1f} s")
        lines += [f"  {topic}: {count}" for topic, count in sorted(info["counts"].items())]
    else:
        ok = False
        lines.append("flight.mcap: MISSING")
    rrd = folder / "flight.rrd"
    if rrd.exists():
        state, complete = _rrd_state(rrd)
        ok &= complete
        lines.append(f"flight.rrd: {state}")
    for torn in sorted(folder.glob(".partial-*")):        # a file being written when the run was stopped
        lines.append(f"{torn.name}: left by a run stopped while writing {torn.name.removeprefix('.partial-')} "
                     "(half written; safe to remove)")
    return lines, ok


RRD_HEADER = 12          # "RRF2", version, options; then frames of (kind u64, length u64, payload)
RRD_FRAME_KINDS = {0, 1, 2, 3}   # end of stream, store info, arrow message, blueprint activation


def rrd_readable_prefix(path: Path) -> tuple[int, bool]:
    """(bytes of whole frames at the start of the file, whether the stream ends cleanly) of a .rrd: a file torn
    by a kill is readable up to its last whole frame."""
    import struct

    data = path.read_bytes()
    if len(data) < RRD_HEADER or data[:4] != b"RRF2":
        return 0, False
    offset = RRD_HEADER
    while offset + 16 <= len(data):
        kind, length = struct.unpack_from("<QQ", data, offset)
        if kind not in RRD_FRAME_KINDS or offset + 16 + length > len(data):
            return offset, False
        offset += 16 + length
        if kind == 0:
            return offset, True
    return offset, False


def read_rrd(path: Path):
    """(RrdReader, whole) of a .rrd, a torn one read from a copy cut at its last whole frame (raises
    RuntimeError/ValueError when nothing is readable)."""
    import tempfile
    import warnings

    import rerun.chunk

    size, ended = rrd_readable_prefix(path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if ended or size == path.stat().st_size:
            try:
                reader = rerun.chunk.RrdReader(str(path))
                list(reader.recordings())
                footer = not any("no footer" in str(w.message) for w in caught)
                return reader, footer and ended
            except Exception:
                pass
        if size <= RRD_HEADER:
            raise ValueError("no whole frame")
        copy = tempfile.NamedTemporaryFile(suffix=".rrd", delete=False)
        with open(path, "rb") as f, copy:
            copy.write(f.read(size))
        reader = rerun.chunk.RrdReader(copy.name)
        reader._coopsoar_copy = copy.name                 # removed by the caller when done (rrd_summary)
        return reader, False


def rrd_summary(path: Path) -> dict:
    """Recordings, rows and the last flight time (s) of the time series in a .rrd, torn or not."""
    import os

    reader, whole = read_rrd(path)
    try:
        recordings = len(reader.recordings())
        rows, last = 0, 0.0
        for chunk in reader.stream():
            if chunk.entity_path.startswith("/plots/height/"):
                times = chunk.to_record_batch().column("sim_time")
                rows += chunk.num_rows
                if len(times):
                    last = max(last, max(t.value for t in times if t.is_valid) / 1e9)
        return {"complete": whole, "recordings": recordings, "rows": rows, "end_s": last}
    finally:
        copy = getattr(reader, "_coopsoar_copy", None)
        if copy:
            os.unlink(copy)


def _rrd_state(path: Path) -> tuple[str, bool]:
    try:
        info = rrd_summary(path)
    except Exception as exc:                   # garbage, or not even one whole frame
        return f"DAMAGED (nothing readable: {' '.join(str(exc).split())[:120]})", False
    state = "complete" if info["complete"] else "INCOMPLETE (no footer: read up to the last whole frame)"
    return (f"{state}, {info['recordings']} recording(s), {info['rows']} height rows up to t = "
            f"{info['end_s']:.1f} s"), info["complete"]
