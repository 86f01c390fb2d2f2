"""Thermalling (ours; the thesis plans no climb): circling a thermal waypoint, deciding when the climb is done,
and leaving on the next leg's course.

On reaching a thermal waypoint the glider circles the thermal's centre at its current height (drifted with the
wind) at the thermalling bank until it has gained the planned height (it leaves on the next leg's course at the
pass nearest to that height) or its filtered climb stays weak (it leaves at the next pass of that course).
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

from planner.flight_mechanics import circling_radius
from sim.guidance import circle_geometry
from sim.params import ThermalGains

EXIT_COURSE_DEG = 10.0          # a weak or timed-out climb is left within this of the next leg's course
GAIN_WINDOW_DEG = 60.0          # a climb with its gain is left within this of it (a small turn onto the leg)


@dataclass
class ThermalVisit:
    """One thermal as flown: planned gain, entry and exit (time, height) and why it was left."""

    id: str
    planned_gain_m: float
    entry_t: float
    entry_height_m: float
    exit_t: float = math.nan
    exit_height_m: float = math.nan
    reason: str = ""

    @property
    def achieved_gain_m(self) -> float:
        return self.exit_height_m - self.entry_height_m

    @property
    def time_s(self) -> float:
        return self.exit_t - self.entry_t


class ClimbMonitor:
    """Decides when to leave a thermal: planned gain reached, or the filtered climb stayed weak too long."""

    def __init__(self, gains: ThermalGains, entry_height: float, planned_gain: float, t_entry: float):
        self.gains, self.entry_height, self.planned_gain, self.t_entry = gains, entry_height, planned_gain, t_entry
        self.climb, self.weak_since = 0.0, None

    def step(self, t: float, height: float, climb: float, dt: float) -> str | None:
        """None to keep circling, else why to leave: 'gain', 'weak' or 'time'."""
        self.climb += (climb - self.climb) * dt / self.gains.climb_filter_s
        if height - self.entry_height >= self.planned_gain:
            return "gain"
        if t - self.t_entry >= self.gains.max_time_s:
            return "time"
        if t - self.t_entry < self.gains.settle_s:
            return None
        if self.climb >= self.gains.weak_climb_mps:
            self.weak_since = None
            return None
        self.weak_since = t if self.weak_since is None else self.weak_since
        return "weak" if t - self.weak_since >= self.gains.weak_time_s else None


class Circling:
    """One thermal visit in progress: the circle to fly, the climb monitor, and the exit on course."""

    def __init__(self, gains: ThermalGains, visit: ThermalVisit, airspeed_mps: float, exit_tangent: complex,
                 wind_speed_mps: float = 0.0, nearest_pass: bool = True):
        """The circle is fixed to the ground around the thermal's centre; in a wind its radius is the one the
        circling bank holds at the largest ground speed, airspeed + wind (else the glider is blown off it on
        its downwind side and out of the core); the planner predicts the climb on the same radius."""
        self.gains, self.visit = gains, visit
        self.radius = circling_radius(airspeed_mps + wind_speed_mps, gains.bank_deg)
        self.one_circle_s = 2 * math.pi * self.radius / airspeed_mps
        self.exit_tangent = exit_tangent
        self.monitor = ClimbMonitor(gains, visit.entry_height_m, visit.planned_gain_m, visit.entry_t)
        self.leaving: tuple[str, float] | None = None        # (why, since when) once the climb is done
        self.nearest_pass = nearest_pass

    def circle(self, here: complex, centre: complex) -> tuple[complex, float, float]:
        """Tangent, curvature and cross-track of the thermalling circle around ``centre``."""
        return circle_geometry(here, centre, self.radius)

    def update(self, t: float, height: float, climb: float, dt: float, ground: complex) -> str | None:
        """Feed the climb; the reason to leave, or None to keep circling.

        The glider leaves roughly on the next leg's course: turning onto it from anywhere on the circle would
        take it back through the core and give lift the plan did not count on. With the planned gain it leaves
        within GAIN_WINDOW_DEG of that course, which it passes through once a circle: as soon as the gain is
        made inside the window, else at the window's end when the gain still missing is at most half of what
        the rest of the circle would add (so the achieved gain is within a third of a circle's climb of the
        planned, and unbiased) — the rule of plans that predict the climb (``nearest_pass``). Under the thesis's
        bookkeeping, which credits at least the planned gain, the climb goes on until the gain is made and is left
        at the next pass of the course. A weak or timed-out climb is left within EXIT_COURSE_DEG of the course, or
        after one more circle if the course never lines up."""
        reason = self.monitor.step(t, height, climb, dt)
        course = math.degrees(cmath.phase(ground / self.exit_tangent))      # rises through 0 as the glider turns
        missing = self.visit.planned_gain_m - (height - self.visit.entry_height_m)
        if self.nearest_pass:
            if abs(course) < GAIN_WINDOW_DEG and (missing <= 0.0 or self._window_closing(course, dt, missing)):
                return "gain"
            if reason == "gain":
                return None
        if reason and self.leaving is None:
            self.leaving = (reason, t)
        if self.leaving is None:
            return None
        aligned = abs(course) < EXIT_COURSE_DEG
        return self.leaving[0] if aligned or t - self.leaving[1] > 1.5 * self.one_circle_s else None

    def _window_closing(self, course_deg: float, dt: float, missing: float) -> bool:
        """At the window's last step, is the gain still missing at most half the climb until the next window?"""
        turn_deg = 360.0 * dt / self.one_circle_s
        until_next = (1.0 - 2.0 * GAIN_WINDOW_DEG / 360.0) * self.one_circle_s
        return course_deg > GAIN_WINDOW_DEG - 2.0 * turn_deg and missing <= max(self.monitor.climb, 0.0) * until_next / 2
