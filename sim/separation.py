"""Separation between the gliders of a team, as flown: the 3-D distance between every pair at every logging step,
each glider's closest approach to a teammate, and every loss of separation — a time inside both the horizontal
and the vertical distance of the safety volume (``sim.params.SafetyVolume``: 50 m and 15 m for our small UAVs,
EUROCONTROL's 150 m and 30 m for the sgs126) — from its start to its end, at its closest.

This is scoring, like the goal's capture circle: it reads the true positions of the records, not the sensors.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

from sim.modes import Mode
from sim.params import SafetyVolume
from sim.records import FlightRecord


@dataclass(frozen=True)
class Approach:
    """Two gliders at one time: the 3-D distance, and its horizontal and vertical parts, in m."""

    t: float
    gliders: tuple[str, str]
    distance_m: float
    horizontal_m: float
    vertical_m: float

    def other(self, glider: str) -> str:
        return self.gliders[1] if self.gliders[0] == glider else self.gliders[0]


@dataclass
class SeparationLoss:
    """One loss of separation: when it began and ended, the pair's closest approach within it and their modes
    when it began."""

    start_t: float
    end_t: float
    closest: Approach
    modes: tuple[str, str]

    def as_event(self) -> dict:
        a, b = self.closest.gliders
        return {"t": self.start_t, "type": "separation_loss", "gliders": [a, b], "end_t": self.end_t,
                "closest_t": self.closest.t, "distance_m": self.closest.distance_m,
                "horizontal_m": self.closest.horizontal_m, "vertical_m": self.closest.vertical_m,
                "modes": list(self.modes)}


class SeparationMonitor:
    """Watches a team's records, logging step by logging step (``observe``)."""

    def __init__(self, volume: SafetyVolume):
        self.volume = volume
        self.closest: dict[str, Approach] = {}
        self.losses: list[SeparationLoss] = []
        self._open: dict[tuple[str, str], SeparationLoss] = {}

    def observe(self, records: dict[str, FlightRecord]) -> list[SeparationLoss]:
        """The gliders' records of one logging step; the losses of separation that began at it."""
        began = []
        for a, b in combinations(sorted(records), 2):
            ra, rb = records[a], records[b]
            horizontal, vertical = math.hypot(ra.x - rb.x, ra.y - rb.y), abs(ra.height_m - rb.height_m)
            approach = Approach(ra.t, (a, b), math.hypot(horizontal, vertical), horizontal, vertical)
            for glider in (a, b):
                if glider not in self.closest or approach.distance_m < self.closest[glider].distance_m:
                    self.closest[glider] = approach
            inside = horizontal < self.volume.separation_horizontal_m and vertical < self.volume.separation_vertical_m
            loss = self._open.get((a, b))
            if inside and loss is None:
                loss = SeparationLoss(ra.t, ra.t, approach, (Mode(ra.mode).name.lower(), Mode(rb.mode).name.lower()))
                self._open[(a, b)] = loss
                self.losses.append(loss)
                began.append(loss)
            elif inside:
                loss.end_t = ra.t
                if approach.distance_m < loss.closest.distance_m:
                    loss.closest = approach
            elif loss is not None:
                del self._open[(a, b)]
        return began

    def losses_of(self, glider: str) -> list[SeparationLoss]:
        return [loss for loss in self.losses if glider in loss.closest.gliders]
