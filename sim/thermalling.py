"""Thermalling (ours; the thesis plans no climb): finding a thermal where the forecast put it, centring it from the
netto variometer, deciding when the climb is done, and leaving on the next leg's course.

On reaching a thermal waypoint the glider circles the forecast centre (at its height, leaning with the forecast
wind) while an EKF (``sim.centring``), seeded with the forecast, folds in the netto readings; the circle follows
the estimate. If the filtered netto has not found lift after ``SEARCH_AFTER_CIRCLES`` circles, it searches: an
Archimedean spiral out from the forecast centre, ``search_spacing_m`` between turns, until lift is felt (the EKF
starts again where it was), ``search_radius_m`` is reached or ``search_time_s`` has passed (``not_found``).

The circle is flown around the estimated centre, which moves as the glider climbs through a column that leans
downwind (wind x climb / rise rate); the guidance steers relative to that motion, so the bank varies only with
the wind relative to the thermal, within ``max_bank_deg``. It leaves with a reason: ``gain`` (the plan's exit
height, or under the thesis's bookkeeping its gain, at the pass of the next leg's course nearest to it),
``ceiling`` (``[planner] ceiling_m``), ``weak`` (the filtered climb below ``weak_climb_mps`` for ``weak_time_s``
after ``settle_s``), ``not_found`` (search timed out, left at once) or ``time`` (``max_time_s``).
"""
from __future__ import annotations

import cmath
import math
from collections.abc import Callable
from dataclasses import dataclass

from planner import thermalling_radius
from sim.centring import ThermalEKF, ThermalEstimate
from sim.params import CentringGains, ThermalGains
from sim.sensors import Reading

EXIT_COURSE_DEG = 10.0          # a weak or timed-out climb is left within this of the next leg's course
GAIN_WINDOW_DEG = 60.0          # a climb with its gain is left within this of it (a small turn onto the leg)
SEARCH_AFTER_CIRCLES = 1.5      # circles flown around the forecast centre before searching
CEILING_MARGIN_M = 5.0          # a climb is left this far below the ceiling


@dataclass
class ThermalVisit:
    """One thermal as flown: planned gain, entry and exit (time, height), why it was left, and what the glider
    found there (when, after how long a search, and its final estimate)."""

    id: str
    planned_gain_m: float
    entry_t: float
    entry_height_m: float
    forecast_centre: complex = complex(math.nan, math.nan)     # at the entry height
    exit_t: float = math.nan
    exit_height_m: float = math.nan
    reason: str = ""
    found_t: float = math.nan
    found_height_m: float = math.nan
    search_time_s: float = 0.0
    estimate: ThermalEstimate | None = None
    planned_exit_height_m: float = math.nan                      # the plan's height on leaving (physical model)

    @property
    def target_height_m(self) -> float:
        """Where the climb is done: the plan's exit height, so that a glider met low climbs back onto its plan's
        heights (its approach to the core is not what the plan flew); under the thesis's bookkeeping, the
        planned gain above the entry."""
        if math.isfinite(self.planned_exit_height_m):
            return self.planned_exit_height_m
        return self.entry_height_m + self.planned_gain_m

    @property
    def achieved_gain_m(self) -> float:
        return self.exit_height_m - self.entry_height_m

    @property
    def time_s(self) -> float:
        return self.exit_t - self.entry_t

    @property
    def found(self) -> bool:
        return math.isfinite(self.found_t)

    @property
    def climb_mps(self) -> float:
        """Mean climb from finding the thermal to leaving it (NaN if never found)."""
        span = self.exit_t - self.found_t
        return (self.exit_height_m - self.found_height_m) / span if self.found and span > 0 else math.nan


@dataclass(frozen=True)
class ThermalForecast:
    """What the autopilot knows of a thermal before it gets there: the forecast's centre at a height, its rise
    rate (how steeply the column leans) and its peak updraft at the entry height."""

    centre_at: Callable[[float], complex]      # height -> the centre there
    rise_rate_mps: float
    strength_mps: float


class Circling:
    """One thermal visit in progress: the circle to fly, the search, the estimate and the exit."""

    def __init__(self, gains: ThermalGains, centring: CentringGains, visit: ThermalVisit, forecast: ThermalForecast,
                 airspeed_mps: float, exit_tangent: complex, wind: complex, ceiling_m: float = math.inf,
                 nearest_pass: bool = True, search_floor_m: float = -math.inf):
        self.gains, self.centring, self.visit, self.forecast = gains, centring, visit, forecast
        self.airspeed, self.exit_tangent, self.wind = airspeed_mps, exit_tangent, wind
        self.ceiling_m, self.nearest_pass, self.search_floor_m = ceiling_m, nearest_pass, search_floor_m
        self.radius = thermalling_radius(airspeed_mps, abs(wind), gains.bank_deg, centring.max_bank_deg)
        self.one_circle_s = 2 * math.pi * self.radius / airspeed_mps
        self.bank_limit_rad = math.radians(centring.max_bank_deg)
        visit.forecast_centre = forecast.centre_at(visit.entry_height_m)
        prior = ThermalEstimate(max(forecast.strength_mps, centring.found_netto_mps), centring.initial_radius_m,
                                visit.forecast_centre)
        self.ekf = ThermalEKF(centring, prior)
        self.netto = 0.0                   # filtered netto, finds the thermal
        self.climb = 0.0                   # filtered total-energy climb, judges it
        self.searching_since: float | None = None
        self.spiral_radius = self.radius
        self.weak_since: float | None = None
        self.leaving: tuple[str, float] | None = None        # (why, since when) once the climb is done
        self.in_window = False             # was the last step's course within GAIN_WINDOW_DEG of the exit course?
        self._last_ekf_t = visit.entry_t

    # --- measuring ---------------------------------------------------------------------------------------
    def ekf_due(self, t: float) -> bool:
        return t - self._last_ekf_t >= 1.0 / self.centring.ekf_hz - 1e-9

    def measure(self, reading: Reading, netto_mps: float) -> None:
        """Fold a netto reading into the estimate; lift felt while searching starts the estimate again there."""
        dt, self._last_ekf_t = reading.t - self._last_ekf_t, reading.t
        self.wind = reading.wind
        self.netto += (netto_mps - self.netto) * min(dt / self.centring.netto_filter_s, 1.0)
        self.ekf.predict(self.drift(), dt)
        self.ekf.update(reading.position, netto_mps)
        if self.visit.found or self.netto < self.centring.found_netto_mps:
            return
        self.visit.found_t, self.visit.found_height_m = reading.t, reading.height_m
        if self.searching_since is not None:
            self.visit.search_time_s = reading.t - self.searching_since
            self.searching_since = None
            prior = ThermalEstimate(self.netto, self.centring.initial_radius_m, reading.position)
            self.ekf = ThermalEKF(self.centring, prior, centre_sd_m=self.centring.initial_radius_m)

    def drift(self) -> complex:
        """Velocity of the thermal's centre at the glider's height: the column leans downwind by
        wind x height / rise rate, and the glider climbs through it."""
        return self.wind * max(self.climb, 0.0) / self.forecast.rise_rate_mps

    # --- steering ----------------------------------------------------------------------------------------
    def target(self, reading: Reading, dt: float) -> tuple[complex, float, complex]:
        """The circle to fly now: (centre, radius, velocity of the centre)."""
        if self.searching_since is None:
            return self.ekf.estimate.centre, self.radius, self.drift()
        self.spiral_radius += self.centring.search_spacing_m * self.airspeed * dt / (2 * math.pi * self.spiral_radius)
        return self.forecast.centre_at(reading.height_m), self.spiral_radius, 0j

    # --- deciding ----------------------------------------------------------------------------------------
    def update(self, reading: Reading, dt: float) -> str | None:
        """Feed the climb; the reason to leave, or None to keep circling.

        The glider leaves roughly on the next leg's course: turning onto it from anywhere on the circle would
        take it back through the core and give lift the plan did not count on. With the planned gain it leaves
        within GAIN_WINDOW_DEG of that course, which it passes through once a circle: as soon as the gain is
        made inside the window, else at the window's end when the gain still missing is at most half of what
        the rest of the circle would add (so the achieved gain is within a third of a circle's climb of the
        planned, and unbiased) — the rule of plans that predict the climb (``nearest_pass``). Under the thesis's
        bookkeeping, which credits at least the planned gain, the climb goes on until the gain is made and is left
        at the next pass of the course. A weak, capped or timed-out climb is left within EXIT_COURSE_DEG of the
        course, or after one more circle if the course never lines up; a search that found nothing at once."""
        self.climb += (reading.vario_mps - self.climb) * dt / self.gains.climb_filter_s
        t, height = reading.t, reading.height_m
        if self._search_over(t, height):
            return "not_found"
        reason = self._reason(t, height)
        course = math.degrees(cmath.phase(reading.ground_velocity / self.exit_tangent))   # rises through 0 as it turns
        missing = self.visit.target_height_m - height
        inside, was_inside = abs(course) < GAIN_WINDOW_DEG, self.in_window
        self.in_window = inside
        if self.nearest_pass:
            if (inside and missing <= 0.0) or (was_inside and course >= GAIN_WINDOW_DEG and self._near_enough(missing)):
                return "gain"
            if reason == "gain":
                return None
        if reason and self.leaving is None:
            self.leaving = (reason, t)
        if self.leaving is None:
            return None
        aligned = abs(course) < EXIT_COURSE_DEG
        return self.leaving[0] if aligned or t - self.leaving[1] > 1.5 * self.one_circle_s else None

    def _search_over(self, t: float, height: float) -> bool:
        """Start the search when no lift was found around the forecast centre; True once it has timed out, or
        gone below its floor (``search_floor_m``: the height the way on needs)."""
        if self.visit.found:
            return False
        if self.searching_since is None:
            if t - self.visit.entry_t >= SEARCH_AFTER_CIRCLES * self.one_circle_s:
                self.searching_since = t
            return False
        self.visit.search_time_s = t - self.searching_since
        return (self.spiral_radius > self.centring.search_radius_m or height < self.search_floor_m
                or self.visit.search_time_s >= self.centring.search_time_s)

    def _reason(self, t: float, height: float) -> str | None:
        """Why the climb is done, if it is: 'gain', 'ceiling', 'time' or 'weak'."""
        if height >= self.visit.target_height_m:
            return "gain"
        if height >= self.ceiling_m - CEILING_MARGIN_M:
            return "ceiling"
        if t - self.visit.entry_t >= self.gains.max_time_s:
            return "time"
        if not self.visit.found or t - self.visit.found_t < self.gains.settle_s:
            return None
        if self.climb >= self.gains.weak_climb_mps:
            self.weak_since = None
            return None
        self.weak_since = t if self.weak_since is None else self.weak_since
        return "weak" if t - self.weak_since >= self.gains.weak_time_s else None

    def _near_enough(self, missing: float) -> bool:
        """Just past the window's end (decided on the first step out of it: the measured course jitters by a
        degree, more than a step turns): is the gain still missing at most half the climb until the next window?"""
        until_next = (1.0 - 2.0 * GAIN_WINDOW_DEG / 360.0) * self.one_circle_s
        return missing <= max(self.climb, 0.0) * until_next / 2

    def finish(self, t: float, height: float, reason: str) -> ThermalVisit:
        v = self.visit
        v.exit_t, v.exit_height_m, v.reason = t, height, reason
        v.estimate = self.ekf.estimate if v.found else None
        return v
