"""MCAP log of a mission (``flight.mcap``), zstd-compressed and chunked, JSON-encoded.

Topics per glider ``/glider/<id>/``: ``state`` (coopsoar.GliderState), ``energy`` (coopsoar.Energy: planned
arc length s at the progress point, the plan's predicted height loss there, the flown loss and their
difference), ``pose`` (foxglove.PoseInFrame), ``tf`` (foxglove.FrameTransform world -> <id>), ``fix``
(foxglove.LocationFix) and ``events`` (foxglove.Log); ``/plan`` (foxglove.SceneUpdate: routes, thermals,
interest points, landing fields). Metadata: scenario, seed, versions, aircraft; attachments: the scenario file and plan.json.
Chunks are small (CHUNK_BYTES) so that a run killed mid-write loses little: see ``soar.record.check``.

Clock: log and publish times and the messages' time stamps are ns since the Unix epoch, the flight's t = 0 being
EPOCH_NS, the IGC files' date at their start time (2000-01-01 12:00 UTC): the simulator has no clock, an IGC file
needs a date, and one epoch for both lets a viewer line the two up (the Unix epoch itself would make the IGC's
two-digit year 70 and every flight start at 1970).
"""
from __future__ import annotations

import contextlib
import datetime
import math
import struct
from importlib.metadata import version
from itertools import chain
from pathlib import Path

import orjson
from mcap.opcode import Opcode
from mcap.records import MessageIndex
from mcap.writer import CompressionType, Writer

from planner import Plan, plan_json
from sim.modes import Mode
from sim.records import FlightRecord
from soar.formats.igc import DEFAULT_DATE, DEFAULT_START_TIME_S
from soar.record.common import (
    PlannedHeight,
    event_text,
    field_circle,
    planned_route_3d,
    route_samples,
    thermal_cylinder,
)
from soar.record.guard import signals_deferred
from soar.record.schemas import SCHEMAS, schema_bytes

CHUNK_BYTES = 256 * 1024
RECORD_TOPICS = (("state", "coopsoar.GliderState"), ("energy", "coopsoar.Energy"), ("pose", "foxglove.PoseInFrame"),
                 ("tf", "foxglove.FrameTransform"), ("fix", "foxglove.LocationFix"))
MODE_NAMES = {mode.value: mode.name.lower() for mode in Mode}
NO_COVARIANCE = [0.0] * 9
LOG_LEVEL = {"landed_out": 4, "diverged": 5, "timeout": 4, "interest_point_missed": 3, "separation_loss": 4}
EPOCH_NS = (int(datetime.datetime.combine(DEFAULT_DATE, datetime.time(), tzinfo=datetime.timezone.utc).timestamp())
            + int(DEFAULT_START_TIME_S)) * 1_000_000_000          # the flight's t = 0, as in the IGC files
FOREVER = {"sec": 0, "nsec": 0}                                   # a scene entity's lifetime: never expires


def _widen_span(record, first: bool, time_ns: int) -> None:
    """Stretch a statistics or chunk record's message time span over ``time_ns`` (as ``Writer.add_message``)."""
    if first or time_ns < record.message_start_time:
        record.message_start_time = time_ns
    if time_ns > record.message_end_time:
        record.message_end_time = time_ns


class _PackedMessageIndex(MessageIndex):
    """A chunk's message index for one channel, written as ``MessageIndex.write`` writes it but with its entries
    packed in one call (mcap writes two 8-byte fields per entry, one call each: a fifth of the recorder's time
    under cProfile)."""

    def write(self, stream) -> None:
        stream.start_record(Opcode.MESSAGE_INDEX)
        stream.write2(self.channel_id)
        stream.write4(len(self.records) * 16)
        stream.write(struct.pack(f"<{2 * len(self.records)}Q", *chain.from_iterable(self.records)))
        stream.finish_record()


class MessageAppender:
    """``Writer.add_message`` for the flight loop, writing the same bytes (a test compares whole files): a message
    record packed in one ``struct.pack`` into the writer's current chunk, with the chunk's index and the file's
    statistics kept as the writer keeps them. Why: ``add_message`` builds a record object and writes it field by
    field through five method calls, which made it most of the recorder's time (five messages per record).
    It reaches into the writer's private chunk builder and statistics (mcap 1.x, pinned in pyproject)."""

    HEADER = struct.Struct("<BQHIQQ")          # opcode, record length, channel, sequence, log time, publish time

    def __init__(self, writer: Writer, chunk_size: int):
        self.writer, self.chunk_size = writer, chunk_size
        self.chunk = writer._Writer__chunk_builder
        self.statistics = writer._Writer__statistics
        self.finalize = writer._Writer__finalize_chunk

    def add_all(self, channel_ids: tuple, time_ns: int, datas: tuple) -> None:
        """Messages at ``time_ns`` (log and publish time alike, sequence 0), one per channel id, in turn, with the
        lookups and the file's time span done once: the flight loop logs five messages per record."""
        stats, chunk, pack, chunk_size = self.statistics, self.chunk, self.HEADER.pack, self.chunk_size
        _widen_span(stats, stats.message_count == 0, time_ns)
        stats.message_count += len(datas)
        counts, indices = stats.channel_message_counts, chunk.message_indices
        buffer = None
        for channel_id, data in zip(channel_ids, datas):
            if buffer is None:                         # a chunk begun, or after one was finalised: a new buffer
                _widen_span(chunk, chunk.num_messages == 0, time_ns)
                buffer = chunk.record_writer._buffer
                offset = buffer.tell()
            counts[channel_id] += 1
            index = indices.get(channel_id)
            if not index:
                index = indices[channel_id] = _PackedMessageIndex(channel_id=channel_id, records=[])
            index.records.append((time_ns, offset))
            chunk.num_messages += 1
            buffer.write(pack(5, 22 + len(data), channel_id, 0, time_ns, time_ns))
            buffer.write(data)
            offset += 31 + len(data)                   # the header's 31 bytes and the message
            if offset > chunk_size:
                self.finalize()
                buffer = None


def ns(t: float) -> int:
    """The MCAP time of the flight's time ``t`` (s)."""
    return EPOCH_NS + int(round(t * 1e9))


def flight_time(log_time_ns: int) -> float:
    """The flight's time (s) of an MCAP time."""
    return (log_time_ns - EPOCH_NS) / 1e9


def stamp(t: float) -> dict:
    n = ns(t)
    return {"sec": n // 1_000_000_000, "nsec": n % 1_000_000_000}


def attitude_quaternion(heading_rad: float, pitch_rad: float, bank_rad: float) -> dict:
    """Body (x forward, y left, z up) in the world frame (x east, y north, z up), from compass heading, pitch
    (nose up positive) and bank (right wing down positive): yaw = pi/2 - heading, then -pitch about y, bank
    about x."""
    half = 0.5 * (math.pi / 2 - heading_rad), -0.5 * pitch_rad, 0.5 * bank_rad
    cy, sy = math.cos(half[0]), math.sin(half[0])
    cp, sp = math.cos(half[1]), math.sin(half[1])
    cr, sr = math.cos(half[2]), math.sin(half[2])
    return {"w": cy * cp * cr + sy * sp * sr, "x": cy * cp * sr - sy * sp * cr,
            "y": cy * sp * cr + sy * cp * sr, "z": sy * cp * cr - cy * sp * sr}


class McapRecorder:
    def __init__(self, path: str | Path, scenario, plan: Plan, seed: int, scenario_file: str | Path, air):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._closed = False
        with signals_deferred():                  # the file and its writer exist together, or neither does
            self._file = open(self.path, "wb")
            self.writer = Writer(self._file, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD)
            self.writer.start(profile="", library=f"coopsoar {version('coopsoar')}")
            self._appender = MessageAppender(self.writer, CHUNK_BYTES)
        try:                                      # a failure or a signal during set-up still closes the file
            self.schemas = {name: self.writer.register_schema(name, "jsonschema", schema_bytes(name))
                            for name in SCHEMAS}
            self.channels: dict[str, int] = {}
            self.glider_channels: dict[str, tuple[int, ...]] = {}
            self.planned = PlannedHeight(scenario, plan)
            self._metadata(scenario, seed, scenario_file, plan)
            self._scene(scenario, plan, air)
        except BaseException:
            self.close()
            raise

    # --- setup ---------------------------------------------------------------------------------------
    def _channel(self, topic: str, schema: str) -> int:
        if topic not in self.channels:
            self.channels[topic] = self.writer.register_channel(topic, "json", self.schemas[schema])
        return self.channels[topic]

    def _write(self, topic: str, schema: str, t: float, message: dict) -> None:
        try:
            self.writer.add_message(self._channel(topic, schema), log_time=ns(t), publish_time=ns(t),
                                    data=orjson.dumps(message, option=orjson.OPT_SERIALIZE_NUMPY))   # 8x json's speed
        except OSError as exc:            # a full disk: name the file
            raise OSError(exc.errno, exc.strerror or str(exc), str(self.path)) from None

    def _metadata(self, scenario, seed, scenario_file, plan: Plan) -> None:
        self.writer.add_metadata("run", {
            "scenario": scenario.name, "seed": str(seed), "aircraft": scenario.aircraft,
            "coopsoar": version("coopsoar"), "jsbsim": version("jsbsim"), "mcap": version("mcap"),
            "gliders": ",".join(g.id for g in scenario.gliders)})
        for name, data, media in ((Path(scenario_file).name, Path(scenario_file).read_bytes(), "application/toml"),
                                  ("plan.json", plan_json(plan).encode(), "application/json")):
            self.writer.add_attachment(create_time=ns(0.0), log_time=ns(0.0), name=name, media_type=media, data=data)

    def _scene(self, scenario, plan: Plan, air) -> None:
        """Routes (line strips at the planned heights), thermal cylinders, interest-point cubes and landing fields
        (a cone in the circle of the field's radius, labelled with its id)."""
        entities = []
        for g in plan.routes.gliders:
            points = _route_points(g, self.planned)
            entities.append({"timestamp": stamp(0), "frame_id": "world", "id": f"route/{g.id}",
                             "lifetime": FOREVER, "frame_locked": False, "metadata": [],
                             "lines": [{"type": 0, "pose": _identity(), "thickness": 2.0, "scale_invariant": True,
                                        "points": points, "color": {"r": 0.1, "g": 0.4, "b": 0.9, "a": 1.0},
                                        "colors": [], "indices": []}]})
        for t in air.thermals:
            top, radius = thermal_cylinder(t)
            entities.append({"timestamp": stamp(0), "frame_id": "world", "id": f"thermal/{t.id}",
                             "lifetime": FOREVER, "frame_locked": False, "metadata": [],
                             "cylinders": [{"pose": {"position": {"x": t.at[0], "y": t.at[1], "z": top / 2},
                                                     "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}},
                                            "size": {"x": 2 * radius, "y": 2 * radius, "z": top}, "bottom_scale": 1.0,
                                            "top_scale": 1.0, "color": {"r": 1.0, "g": 0.5, "b": 0.0, "a": 0.25}}]})
        for p in scenario.interest_points:
            entities.append({"timestamp": stamp(0), "frame_id": "world", "id": f"interest_point/{p.id}",
                             "lifetime": FOREVER, "frame_locked": False, "metadata": [],
                             "cubes": [{"pose": {"position": {"x": p.at[0], "y": p.at[1], "z": 5.0},
                                                 "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}},
                                        "size": {"x": 10.0, "y": 10.0, "z": 10.0},
                                        "color": {"r": 0.2, "g": 0.8, "b": 0.2, "a": 0.9}}]})
        entities += [_field_entity(f) for f in scenario.landing_fields]
        self._write("/plan", "foxglove.SceneUpdate", 0.0, {"deletions": [], "entities": entities})

    # --- per step ------------------------------------------------------------------------------------
    def record(self, glider: str, record: FlightRecord) -> None:
        """The five messages of one record (state, energy, pose, tf, fix), each encoded once with orjson and
        appended together with ``MessageAppender.add_all``; the time stamp and the position are built once for
        all."""
        channels = self.glider_channels.get(glider) or self._glider(glider)
        state = record._asdict()
        t = record.t
        state["mode_code"] = record.mode
        state["mode"] = MODE_NAMES[record.mode]
        s, predicted = self.planned.at(glider, record.s_m)
        flown = self.planned.start[glider] - record.height_m
        position = {"x": record.x, "y": record.y, "z": record.height_m}
        rotation = attitude_quaternion(record.heading_rad, record.pitch_rad, record.bank_rad)
        n = ns(t)
        time_stamp = {"sec": n // 1_000_000_000, "nsec": n % 1_000_000_000}
        dumps = orjson.dumps
        try:
            self._appender.add_all(channels, n, (
                dumps(state),
                dumps({"t": t, "s_m": s, "predicted_height_loss_m": predicted, "flown_height_loss_m": flown,
                       "error_m": flown - predicted}),
                dumps({"timestamp": time_stamp, "frame_id": "world", "pose": {"position": position,
                                                                               "orientation": rotation}}),
                dumps({"timestamp": time_stamp, "parent_frame_id": "world", "child_frame_id": glider,
                       "translation": position, "rotation": rotation}),
                dumps({"timestamp": time_stamp, "frame_id": glider, "latitude": record.lat_deg,
                       "longitude": record.lon_deg, "altitude": record.height_m,
                       "position_covariance": NO_COVARIANCE, "position_covariance_type": 0})))
        except OSError as exc:            # a full disk: name the file
            raise OSError(exc.errno, exc.strerror or str(exc), str(self.path)) from None

    def _glider(self, glider: str) -> tuple[int, ...]:
        """The channel ids of a glider's per-record topics, registered at its first record."""
        base = f"/glider/{glider}/"
        ids = tuple(self._channel(base + topic, schema) for topic, schema in RECORD_TOPICS)
        self.glider_channels[glider] = ids
        return ids

    def route(self, glider: str, t: float, route, version: int) -> None:
        """A replan's new route: the /plan scene's entity of this glider replaced at time ``t`` (drawn at the
        heights its own prediction gives, or at ground level without one)."""
        points = [{"x": z.real, "y": z.imag, "z": h} for z, h in route_samples(route)]
        self._write("/plan", "foxglove.SceneUpdate", t, {"deletions": [], "entities": [{
            "timestamp": stamp(t), "frame_id": "world", "id": f"route/{glider}", "lifetime": FOREVER,
            "frame_locked": False, "metadata": [{"key": "plan", "value": f"plans/{version:03d}.json"}],
            "lines": [{"type": 0, "pose": _identity(), "thickness": 2.0, "scale_invariant": True, "points": points,
                       "color": {"r": 0.1, "g": 0.4, "b": 0.9, "a": 1.0}, "colors": [], "indices": []}]}]})

    def event(self, glider: str, event: dict) -> None:
        text = event_text(event)
        self._write(f"/glider/{glider}/events", "foxglove.Log", event["t"], {
            "timestamp": stamp(event["t"]), "level": LOG_LEVEL.get(event["type"], 2), "name": glider,
            "message": f"{event['type']}: {text}", "file": "", "line": 0})
        if event["type"] == "separation_loss" and glider == event["gliders"][0]:    # each loss once, on its topic
            self._write("/separation", "coopsoar.SeparationLoss", event["t"], {
                "timestamp": stamp(event["t"]), "gliders": event["gliders"], "distance_m": event["distance_m"],
                "horizontal_m": event["horizontal_m"], "vertical_m": event["vertical_m"], "modes": event["modes"]})

    def close(self) -> None:
        """Write the summary and footer (Ctrl-C and SIGTERM held back meanwhile) and close the file."""
        if not self._closed:
            self._closed = True
            with signals_deferred():
                try:
                    self.writer.finish()
                    self._file.close()
                except OSError as exc:        # a full disk: name the file
                    raise OSError(exc.errno, exc.strerror or str(exc), str(self.path)) from None
                finally:
                    if not self._file.closed:
                        with contextlib.suppress(OSError):
                            self._file.close()


def _route_points(route, planned: PlannedHeight) -> list[dict]:
    points = planned_route_3d(route, planned.models[route.id], planned.start[route.id])
    return [{"x": x, "y": y, "z": z} for x, y, z, _ in points.tolist()]


FIELD_COLOUR = {"r": 0.1, "g": 0.6, "b": 0.2, "a": 0.9}


def _field_entity(field) -> dict:
    """A landing field in the scene: a cone 20 m tall at its place, its radius circle on the ground, its id."""
    at = {"x": field.at[0], "y": field.at[1]}
    return {"timestamp": stamp(0), "frame_id": "world", "id": f"landing_field/{field.id}", "lifetime": FOREVER,
            "frame_locked": False, "metadata": [{"key": "radius_m", "value": f"{field.radius_m:g}"}],
            "cylinders": [{"pose": {"position": {**at, "z": 10.0}, "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}},
                           "size": {"x": 12.0, "y": 12.0, "z": 20.0}, "bottom_scale": 1.0, "top_scale": 0.0,
                           "color": FIELD_COLOUR}],
            "lines": [{"type": 0, "pose": _identity(), "thickness": 1.5, "scale_invariant": True,
                       "points": [{"x": x, "y": y, "z": 0.5} for x, y in field_circle(field).tolist()],
                       "color": FIELD_COLOUR, "colors": [], "indices": []}],
            "texts": [{"pose": {"position": {**at, "z": 30.0}, "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}},
                       "billboard": True, "font_size": 14.0, "scale_invariant": True, "color": FIELD_COLOUR,
                       "text": field.id}]}


def _identity() -> dict:
    return {"position": {"x": 0, "y": 0, "z": 0}, "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}
