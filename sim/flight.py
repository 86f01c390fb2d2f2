"""Flying a plan in JSBSim (``soar fly``): each glider in its own JSBSim instance, from its start, trimmed at the
planned cruise speed, at a fixed step, through the thermal field, following its PH route.

Modes: ``cruise`` (following the route), ``thermal`` (circling a thermal waypoint until the planned gain is
made or the climb stays weak) and ``rejoin`` (back onto the route after a thermal, until within
``rejoin_tolerance_m``). Cross-track statistics are over cruise; the rejoin's largest error is reported apart.
Every flight ends with an outcome: ``goal``, ``landed_out``, ``diverged`` (non-finite state) or ``timeout``.
"""
from __future__ import annotations

import cmath
import math
import time
from dataclasses import dataclass, field

import numpy as np

from planner.scenario import Scenario
from sim.aircraft import AirWriter, InitialState, new_fdm, set_air
from sim.autopilot import (ClimbMonitor, circle_geometry, circling_radius, guidance_gains, lateral_bank,
                           thermal_gains)
from sim.control import InnerLoops
from sim.energy import planned_gain, start_height_m
from sim.geodesy import DEFAULT_ORIGIN, LocalFrame
from sim.route import PlannedRoute
from sim.thermals import ThermalField
from sim.trim import trim_glider
from sim.units import FPS, FT

MODES = ("cruise", "thermal", "rejoin")
EXIT_COURSE_DEG = 10.0
RECORD_FIELDS = ("t", "x", "y", "height_m", "lat_deg", "lon_deg", "airspeed_mps", "climb_mps", "bank_rad",
                 "pitch_rad", "heading_rad", "sideslip_rad", "updraft_mps", "mode", "s_m", "cross_track_m", "leg")


@dataclass(frozen=True)
class FlightConfig:
    dt: float = 1.0 / 120.0
    log_hz: float = 10.0
    guidance_hz: float = 60.0        # path following and thermalling logic (ArduPilot runs L1 at 50 Hz)
    capture_radius_m: float = 30.0
    floor_m: float = 2.0
    ip_tolerance_m: float = 10.0
    rejoin_tolerance_m: float = 5.0
    timeout_margin_s: float = 300.0


@dataclass
class ThermalVisit:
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


@dataclass
class GliderFlight:
    """Everything one flight produced: outcome, records at the logging rate, events and visits."""

    id: str
    outcome: str = "timeout"
    detail: str = ""
    records: dict = field(default_factory=dict)
    events: list = field(default_factory=list)
    thermals: list = field(default_factory=list)
    ip_closest: dict = field(default_factory=dict)       # interest point -> closest approach (m)
    flown_distance_m: float = 0.0
    start_height_m: float = 0.0
    final_height_m: float = 0.0
    rejoin_max_m: float = 0.0
    wall_time_s: float = 0.0


class _Pilot:
    """One glider's flight: JSBSim instance, autopilot state and recording."""

    def __init__(self, scenario: Scenario, epp_glider: dict, air: ThermalField, frame: LocalFrame,
                 config: FlightConfig, recorders: tuple = ()):
        self.scenario, self.air, self.frame, self.config = scenario, air, frame, config
        self.recorders = recorders
        self.glider = scenario.glider(epp_glider["id"])
        self.route = PlannedRoute.from_plan(epp_glider)
        self.thermal_ids = {t.id for t in scenario.thermals}
        self.ip_position = {p.id: complex(*p.at) for p in scenario.interest_points}
        self.planned_gain = {t.id: planned_gain(scenario, t.id) for t in scenario.thermals}
        self.speed = scenario.planner.cruise_speed_mps
        self.bank_limit = math.radians(scenario.planner.bank_limit_deg)
        self.gains, self.thermal_gains = guidance_gains(scenario.aircraft), thermal_gains(scenario.aircraft)
        self.result = GliderFlight(self.glider.id)
        self.mode, self.leg, self.t_leg = "cruise", 0, 0.0
        self.visit: ThermalVisit | None = None
        self.leaving: tuple[str, float] | None = None        # (why, since when) once the climb is done
        self.monitor: ClimbMonitor | None = None
        self.rows: list[tuple] = []
        self._count, self._log_every = -1, max(1, int(round(1.0 / (config.log_hz * config.dt))))
        self._guidance_every = max(1, int(round(1.0 / (config.guidance_hz * config.dt))))
        self.bank, self.projection = 0.0, None
        self._start_fdm()

    def _start_fdm(self) -> None:
        lat, lon, _ = self.frame.to_geodetic(*self.glider.start)
        self.fdm = new_fdm(self.scenario.aircraft, self.config.dt)
        height = start_height_m(self.scenario, self.glider)
        wind = self.air.wind
        set_air(self.fdm, self.air.updraft_at(*self.glider.start, height), wind[0], wind[1])   # before run_ic
        trim = trim_glider(self.fdm, InitialState(height, self.speed, self.glider.heading_deg, lat_deg=lat,
                                                  lon_deg=lon))
        self.loops = InnerLoops.after_trim(self.fdm, self.scenario.aircraft, trim.elevator)
        self.air_writer = AirWriter(self.fdm)
        self.wind_east, self.wind_north = float(wind[0]), float(wind[1])
        self.result.start_height_m = height

    # --- one step ------------------------------------------------------------------------------------
    def step(self, t: float) -> bool:
        """Fly one step; False once the flight has ended."""
        fdm = self.fdm
        lat, lon = fdm["position/lat-geod-deg"], fdm["position/long-gc-deg"]
        height = fdm["position/h-agl-ft"] * FT
        if not math.isfinite(lat + lon + height + fdm["velocities/vtrue-fps"]):
            return self._end("diverged", f"non-finite state at t = {t:.2f} s")
        x, y = self.frame.to_local(lat, lon)
        here = complex(x, y)
        updraft = self.air.updraft_at(x, y, height)
        self.air_writer.set(updraft, self.wind_east, self.wind_north)
        ground = complex(fdm["velocities/v-east-fps"], fdm["velocities/v-north-fps"]) * FPS
        self._count += 1
        if self._count % self._guidance_every == 0:           # outer loop at guidance_hz, inner loops every step
            self.bank, self.projection = self._guidance(t, here, height, ground)
            self._track_interest_points(here, self.projection)
        bank, projection = self.bank, self.projection
        self.loops.step(fdm, bank, self.speed, self.config.dt)
        if self._count % self._log_every == 0:
            self._record(t, x, y, height, lat, lon, updraft, projection)
        fdm.run()
        self.result.flown_distance_m += abs(ground) * self.config.dt
        return self._check_end(t, here, height, projection)

    def _guidance(self, t, here, height, ground):
        if self.mode == "thermal":
            centre = self.air.centre_at(self.visit.id, height)
            tangent, curvature, cross = circle_geometry(here, centre, self.radius)
            bank = lateral_bank(self.gains, ground, tangent, curvature, cross, self.bank_limit)
            reason = self.monitor.step(t, height, self.fdm["velocities/h-dot-fps"] * FPS,
                                       self.config.dt * self._guidance_every)
            if reason and self.leaving is None:
                self.leaving = (reason, t)
            if self.leaving and self._on_exit_course(t, ground):
                self._leave_thermal(t, height, self.leaving[0])
            return bank, None
        previous = self.leg
        projection = self.route.project(here, self.leg, self.t_leg, cold=self.mode == "rejoin" and self.t_leg == 0)
        self.leg, self.t_leg = projection.leg, projection.t
        if projection.leg != previous and self.route.legs[previous].end_id in self.thermal_ids:
            self._enter_thermal(t, height, self.route.legs[previous].end_id)
        if self.mode == "rejoin":
            off = abs(here - projection.point)
            self.result.rejoin_max_m = max(self.result.rejoin_max_m, off)
            if off < self.config.rejoin_tolerance_m:
                self.mode = "cruise"
        bank = lateral_bank(self.gains, ground, projection.tangent, projection.curvature, projection.cross_track,
                            self.bank_limit)
        return bank, projection

    # --- thermals ------------------------------------------------------------------------------------
    def _enter_thermal(self, t: float, height: float, thermal_id: str) -> None:
        self.mode = "thermal"
        self.visit = ThermalVisit(thermal_id, self.planned_gain[thermal_id], t, height)
        self.monitor = ClimbMonitor(self.thermal_gains, height, self.visit.planned_gain_m, t)
        self.radius = circling_radius(self.speed, self.thermal_gains.bank_deg)
        leg_out = self.route.legs[self.leg]                    # the projection has already moved on to it
        self.exit_tangent = self.route.project(leg_out.curve.p0, self.leg, 0.0).tangent
        self._event({"t": t, "type": "thermal_entered", "id": thermal_id, "height_m": height})

    def _on_exit_course(self, t: float, ground: complex) -> bool:
        """Leave the circle heading along the next leg (within EXIT_COURSE_DEG), or after one more circle."""
        aligned = abs(cmath.phase(ground / self.exit_tangent)) < math.radians(EXIT_COURSE_DEG)
        one_circle = 2 * math.pi * self.radius / self.speed
        return aligned or t - self.leaving[1] > 1.5 * one_circle

    def _leave_thermal(self, t: float, height: float, reason: str) -> None:
        v = self.visit
        v.exit_t, v.exit_height_m, v.reason = t, height, reason
        self.result.thermals.append(v)
        self._event({"t": t, "type": "thermal_left", "id": v.id, "height_m": height, "gain_m": v.achieved_gain_m,
                     "reason": reason})
        self.mode, self.t_leg, self.visit, self.leaving = "rejoin", 0.0, None, None

    # --- interest points -----------------------------------------------------------------------------
    def _track_interest_points(self, here: complex, projection) -> None:
        """Closest approach to each interest point while on the legs into and out of it."""
        if projection is None:
            return
        for j in (self.leg - 1, self.leg):
            if 0 <= j < len(self.route.legs) - 1:
                ip = self.route.legs[j].end_id
                if ip in self.thermal_ids:
                    continue
                target = self.ip_position[ip]
                best = self.result.ip_closest.get(ip, (math.inf, 0.0))
                distance = abs(here - target)
                if distance < best[0]:
                    self.result.ip_closest[ip] = (distance, self.fdm["simulation/sim-time-sec"])

    # --- recording and ending ------------------------------------------------------------------------
    def _record(self, t, x, y, height, lat, lon, updraft, projection) -> None:
        fdm = self.fdm
        s = projection.s if projection is not None else math.nan
        cross = projection.cross_track if projection is not None else math.nan
        row = (t, x, y, height, lat, lon, fdm["velocities/vtrue-fps"] * FPS, fdm["velocities/h-dot-fps"] * FPS,
               fdm["attitude/phi-rad"], fdm["attitude/theta-rad"], fdm["attitude/psi-rad"], fdm["aero/beta-rad"],
               updraft, MODES.index(self.mode), s, cross, self.leg)
        self.rows.append(row)
        for recorder in self.recorders:
            recorder.record(self.result.id, row)

    def _event(self, event: dict) -> None:
        self.result.events.append(event)
        for recorder in self.recorders:
            recorder.event(self.result.id, event)

    def _check_end(self, t: float, here: complex, height: float, projection) -> bool:
        goal = complex(*self.glider.goal)
        if abs(here - goal) <= self.config.capture_radius_m:
            return self._end("goal", f"reached the goal at t = {t:.1f} s, {height:.1f} m above ground")
        if height < self.config.floor_m:
            return self._end("landed_out", self._landout_detail(t, here, projection))
        return True

    def _landout_detail(self, t: float, here: complex, projection) -> str:
        s = projection.s if projection is not None else math.nan
        leg = self.route.legs[self.leg]
        lost = self.result.start_height_m - self.config.floor_m
        ratio = self.result.flown_distance_m / lost if lost > 0 else math.inf
        return (f"landed out at t = {t:.1f} s at ({here.real:.0f}, {here.imag:.0f}) m, {s:.0f} m along the "
                f"planned route on leg {leg.start_id} -> {leg.end_id}, {abs(complex(*self.glider.goal) - here):.0f} m "
                f"from the goal: it flew {self.result.flown_distance_m:.0f} m on {lost:.0f} m of height (1:{ratio:.1f}) "
                f"where the plan assumed 1:{self.scenario.planner.glide_ratio:.1f}")

    def _end(self, outcome: str, detail: str) -> bool:
        r = self.result
        r.outcome, r.detail = outcome, detail
        r.final_height_m = self.fdm["position/h-agl-ft"] * FT
        self._event({"t": self.fdm["simulation/sim-time-sec"], "type": outcome, "detail": detail})
        if self.visit is not None:                      # ended while circling
            self._leave_thermal(self.fdm["simulation/sim-time-sec"], r.final_height_m, outcome)
        return False

    def finish(self) -> GliderFlight:
        r = self.result
        if not r.detail:
            r.final_height_m = self.fdm["position/h-agl-ft"] * FT
            r.detail = f"no goal after {self.fdm['simulation/sim-time-sec']:.0f} s"
            self._event({"t": self.fdm["simulation/sim-time-sec"], "type": "timeout", "detail": r.detail})
        table = np.array(self.rows, dtype=float).reshape(-1, len(RECORD_FIELDS))
        r.records = {name: table[:, k] for k, name in enumerate(RECORD_FIELDS)}
        for ip, (distance, t) in r.ip_closest.items():
            kind = "interest_point_passed" if distance <= self.config.ip_tolerance_m else "interest_point_missed"
            self._event({"t": t, "type": kind, "id": ip, "closest_m": distance})
        r.events.sort(key=lambda e: e["t"])
        return r

    def timeout_s(self) -> float:
        cruise = self.route.length / self.speed
        return 2.0 * cruise + len(self.thermal_ids) * self.thermal_gains.max_time_s + self.config.timeout_margin_s


def fly_plan(scenario: Scenario, document: dict, air: ThermalField, config: FlightConfig = FlightConfig(),
             recorders: tuple = ()) -> list[GliderFlight]:
    """Fly every glider of a plan, each in its own JSBSim instance, stepped in lockstep so that what the
    recorders receive is in time order. The recorders are closed on every path out (exceptions, Ctrl-C, and
    SIGTERM, which ``soar`` turns into SystemExit)."""
    try:
        frame = LocalFrame(*(scenario.origin or DEFAULT_ORIGIN))
        pilots = [_Pilot(scenario, g, air, frame, config, recorders) for g in document["epp"]["gliders"]]
        limits = [p.timeout_s() for p in pilots]
        active = list(range(len(pilots)))
        while active:
            for k in list(active):
                pilot = pilots[k]
                started = time.perf_counter()
                t = pilot.fdm["simulation/sim-time-sec"]
                flying = t < limits[k] and pilot.step(t)
                pilot.result.wall_time_s += time.perf_counter() - started
                if not flying:
                    active.remove(k)
        return [p.finish() for p in pilots]
    finally:
        for recorder in recorders:
            recorder.close()
