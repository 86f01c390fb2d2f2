"""The flight record: one definition of what the mission runner logs at the logging rate, read by the recorders,
their schemas, the summary and the report alike; and the bookkeeping done on a flight's records.

A record is a :class:`FlightRecord` (a named tuple: cheap to build in the flight loop, fields by name
everywhere else); a finished flight's records are columns, ``{field: numpy array}``.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from sim.modes import Mode


class FlightRecord(NamedTuple):
    t: float                 # simulated time, s
    x: float                 # local frame, m east of the origin
    y: float                 # m north
    height_m: float          # above ground
    lat_deg: float
    lon_deg: float
    airspeed_mps: float      # true airspeed
    climb_mps: float         # rate of climb
    bank_rad: float          # positive right wing down
    pitch_rad: float
    heading_rad: float       # compass (0 north, clockwise)
    sideslip_rad: float
    updraft_mps: float       # the air's vertical motion at the glider, positive up
    mode: int                # a sim.modes.Mode value
    s_m: float               # planned arc length at the nearest route point (NaN while circling)
    cross_track_m: float     # positive: left of the route (NaN while circling)
    leg: int                 # index of the route leg being flown
    estimate_x: float        # while thermalling: the EKF's thermal centre (m east; NaN otherwise)
    estimate_y: float
    estimate_radius_m: float     # its Gaussian radius R
    estimate_strength_mps: float     # its peak W
    actual_x: float          # the actual air's centre of that thermal at the glider's height (NaN: none there)
    actual_y: float


RECORD_FIELDS = FlightRecord._fields
INTEGER_FIELDS = tuple(name for name, kind in FlightRecord.__annotations__.items() if kind == "int")


def to_columns(records: list[FlightRecord]) -> dict[str, np.ndarray]:
    table = np.array(records, dtype=float).reshape(-1, len(RECORD_FIELDS))
    return {name: table[:, k] for k, name in enumerate(RECORD_FIELDS)}


def cruise_steps(columns: dict) -> np.ndarray:
    """Mask over the intervals between consecutive records that are flown in cruise (neither end circling)."""
    mode = columns["mode"]
    return (mode[1:] != Mode.THERMAL) & (mode[:-1] != Mode.THERMAL)


def height_budget(columns: dict, steps: np.ndarray) -> tuple[float, float]:
    """Over the record intervals selected by ``steps``: the height lost, and the lift the air gave on the way
    (integral of the updraft felt). Their sum is the loss relative to the air that the energy models predict."""
    h, w, t = columns["height_m"], columns["updraft_mps"], columns["t"]
    flown = float(np.sum(-np.diff(h)[steps]))
    lift = float(np.sum((0.5 * (w[1:] + w[:-1]) * np.diff(t))[steps]))
    return flown, lift


class HeldProgress:
    """Planned arc length s reached by each glider: the latest record's, held through circling (where the
    records carry NaN, the glider being off the route at a thermal)."""

    def __init__(self):
        self.s: dict[str, float] = {}

    def update(self, glider: str, s: float) -> float:
        if math.isfinite(s):
            self.s[glider] = s
        return self.s.get(glider, 0.0)
