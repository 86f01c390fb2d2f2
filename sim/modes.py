"""Flight modes of the mission runner and their transitions, in one place.

``CRUISE`` follows the planned route; ``THERMAL`` circles a thermal waypoint until the climb is done; ``REJOIN``
flies back onto the route after a thermal, until within the rejoin tolerance (it may meet the next thermal on the
way, and after a replan joins the new route the same way); ``LAND`` flies straight to a landing field once neither
the goal nor a thermal is in reach (``sim.tactics``), and circles over it. The values are the mode codes stored in the flight
records.
"""
from __future__ import annotations

from enum import IntEnum


class Mode(IntEnum):
    CRUISE = 0
    THERMAL = 1
    REJOIN = 2
    LAND = 3


#: the transitions the runner may make; anything else is a bug, raised as one
TRANSITIONS = {
    Mode.CRUISE: {Mode.THERMAL, Mode.REJOIN, Mode.LAND},     # a thermal waypoint; a new plan to join; a field
    Mode.THERMAL: {Mode.REJOIN},                  # the climb is done (gain, weak, time)
    Mode.REJOIN: {Mode.CRUISE, Mode.THERMAL, Mode.LAND},     # back on the route, or at the next thermal first
    Mode.LAND: set(),                             # a glider landing at a field lands there
}


class ModeMachine:
    def __init__(self, mode: Mode = Mode.CRUISE):
        self.mode = mode

    def go(self, new: Mode) -> None:
        if new not in TRANSITIONS[self.mode]:
            raise RuntimeError(f"flight mode {self.mode.name} cannot go to {new.name}")
        self.mode = new
