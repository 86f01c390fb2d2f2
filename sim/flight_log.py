"""What a flight leaves behind: its records at the logging rate, its events, and its outcome (:class:`GliderFlight`),
with every record, event and new route handed on to the recorders as it happens.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

from planner import GliderRoute
from sim.records import FlightRecord, to_columns
from sim.thermalling import ThermalVisit


class Recorder(Protocol):
    """What the runner feeds at the logging rate (``soar.record`` implements it for MCAP and Rerun)."""

    def record(self, glider: str, record: FlightRecord) -> None: ...

    def event(self, glider: str, event: dict) -> None: ...

    def route(self, glider: str, t: float, route: GliderRoute, version: int) -> None: ...   # a replan's new route

    def close(self) -> None: ...


@dataclass
class GliderFlight:
    """Everything one flight produced: outcome, records (columns at the logging rate), events and visits."""

    id: str
    outcome: str = "timeout"
    detail: str = ""
    records: dict = field(default_factory=dict)
    events: list = field(default_factory=list)
    thermals: list[ThermalVisit] = field(default_factory=list)
    ip_closest: dict = field(default_factory=dict)       # interest point -> (closest approach m, time s)
    flown_distance_m: float = 0.0
    start_height_m: float = 0.0
    final_height_m: float = 0.0
    rejoin_max_m: float = 0.0
    landing_field: str | None = None                     # the field it landed at (outcome landed_at_field)
    min_separation: object = None                        # a sim.separation.Approach: the closest teammate
    separation_losses: list = field(default_factory=list)    # each loss of separation it was in (event dicts)
    wall_time_s: float = 0.0
    steps: int = 0                                       # JSBSim steps flown


class FlightLog:
    """One glider's log while it flies; ``finish`` turns it into its :class:`GliderFlight`."""

    def __init__(self, glider: str, recorders: tuple = (), ip_tolerance_m: float = 10.0):
        self.result = GliderFlight(glider)
        self.recorders, self.ip_tolerance_m = recorders, ip_tolerance_m
        self.records: list[FlightRecord] = []

    def record(self, record: FlightRecord) -> None:
        self.records.append(record)
        for recorder in self.recorders:
            recorder.record(self.result.id, record)

    def event(self, event: dict) -> None:
        self.result.events.append(event)
        for recorder in self.recorders:
            recorder.event(self.result.id, event)

    def route(self, t: float, route: GliderRoute, version: int) -> None:
        for recorder in self.recorders:
            recorder.route(self.result.id, t, route, version)

    def approach(self, interest_point: str, distance_m: float, t: float) -> None:
        """A distance to an interest point: the closest approach is kept."""
        if distance_m < self.result.ip_closest.get(interest_point, (math.inf, 0.0))[0]:
            self.result.ip_closest[interest_point] = (distance_m, t)

    def passed_points(self) -> set[str]:
        return {ip for ip, (d, _) in self.result.ip_closest.items() if d <= self.ip_tolerance_m}

    def finish(self, visits: list[ThermalVisit], rejoin_max_m: float) -> GliderFlight:
        """The flight as it ended, its interest points passed or missed told as events, the events in time order."""
        r = self.result
        r.thermals, r.rejoin_max_m = visits, rejoin_max_m
        r.records = to_columns(self.records)
        for ip, (distance, t) in r.ip_closest.items():
            kind = "interest_point_passed" if distance <= self.ip_tolerance_m else "interest_point_missed"
            self.event({"t": t, "type": kind, "id": ip, "closest_m": distance})
        r.events.sort(key=lambda e: e["t"])
        return r
