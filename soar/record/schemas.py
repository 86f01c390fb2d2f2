"""JSON schemas of the MCAP channels: the Foxglove well-known types (recognised by name, so that Foxglove's 3D,
Map, Plot and Log panels work unconfigured) and our own records, under stable names."""
from __future__ import annotations

import json

from sim.records import INTEGER_FIELDS, RECORD_FIELDS

NUMBER, STRING, INTEGER = {"type": "number"}, {"type": "string"}, {"type": "integer"}
TIME = {"type": "object", "properties": {"sec": INTEGER, "nsec": INTEGER}}
VECTOR3 = {"type": "object", "properties": {"x": NUMBER, "y": NUMBER, "z": NUMBER}}
QUATERNION = {"type": "object", "properties": {"x": NUMBER, "y": NUMBER, "z": NUMBER, "w": NUMBER}}
POSE = {"type": "object", "properties": {"position": VECTOR3, "orientation": QUATERNION}}


def _obj(title: str, properties: dict) -> dict:
    return {"title": title, "type": "object", "properties": properties}


SCHEMAS = {
    "foxglove.PoseInFrame": _obj("foxglove.PoseInFrame", {"timestamp": TIME, "frame_id": STRING, "pose": POSE}),
    "foxglove.FrameTransform": _obj("foxglove.FrameTransform", {
        "timestamp": TIME, "parent_frame_id": STRING, "child_frame_id": STRING,
        "translation": VECTOR3, "rotation": QUATERNION}),
    "foxglove.LocationFix": _obj("foxglove.LocationFix", {
        "timestamp": TIME, "frame_id": STRING, "latitude": NUMBER, "longitude": NUMBER, "altitude": NUMBER,
        "position_covariance": {"type": "array", "items": NUMBER}, "position_covariance_type": INTEGER}),
    "foxglove.Log": _obj("foxglove.Log", {
        "timestamp": TIME, "level": INTEGER, "message": STRING, "name": STRING, "file": STRING, "line": INTEGER}),
    "foxglove.SceneUpdate": _obj("foxglove.SceneUpdate", {
        "deletions": {"type": "array"}, "entities": {"type": "array", "items": {"type": "object"}}}),
    "coopsoar.GliderState": _obj("coopsoar.GliderState", {       # a sim.records.FlightRecord, mode named
        **{name: INTEGER if name in INTEGER_FIELDS else NUMBER for name in RECORD_FIELDS},
        "mode": STRING, "mode_code": INTEGER}),
    "coopsoar.SeparationLoss": _obj("coopsoar.SeparationLoss", {     # a sim.separation.SeparationLoss, begun
        "timestamp": TIME, "gliders": {"type": "array", "items": STRING}, "distance_m": NUMBER,
        "horizontal_m": NUMBER, "vertical_m": NUMBER, "modes": {"type": "array", "items": STRING}}),
    "coopsoar.Energy": _obj("coopsoar.Energy", {
        "t": NUMBER, "s_m": NUMBER, "predicted_height_loss_m": NUMBER, "flown_height_loss_m": NUMBER,
        "error_m": NUMBER}),
}


def schema_bytes(name: str) -> bytes:
    return json.dumps(SCHEMAS[name]).encode()
