"""Flying a plan in JSBSim: each glider in its own JSBSim instance, from its start, trimmed at the planned cruise
speed, at a fixed step, through the thermal field, following its PH route (``fly_plan``).

One :class:`Pilot` per glider flies it a navigation tick at a time (``navigation_hz``): it reads the state,
feeds the physics the field's updraft, reads the sensors, finds the path to follow (the route's nearest point;
thermalling, ``sim.thermalling``, at thermal waypoints, in the modes of ``sim.modes``) and lets JSBSim fly the
tick's steps, in which JSBSim's own flight-control system runs the guidance law (``sim.guidance``,
``aircraft/systems/path-following.xml``) and the inner loops (``aircraft/systems/inner-loops.xml``) at every
step. Cross-track statistics are over cruise; the rejoin's largest error is reported apart. Every flight ends with
an outcome: ``goal`` (its arrival height where it crossed the capture circle), ``landed_out``, ``diverged``
(non-finite state) or ``timeout``.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from planner.air import ThermalField, column_centre
from planner.air_point import point_updraft
from planner.aircraft import load_polar
from planner.energy import planned_gain, start_height_m
from planner.glide import GlidePolar
from planner.plans import Plan
from planner.prediction import height_profile
from planner.routes import GliderRoute
from planner.scenario import Scenario
from sim.geodesy import DEFAULT_ORIGIN, LocalFrame
from sim.guidance import PathAhead, circle_geometry
from sim.jsbsim_io import Airframe, InitialState, State
from sim.modes import Mode, ModeMachine
from sim.params import AircraftParams, load_params
from sim.records import FlightRecord, to_columns
from sim.replanning import (
    CRUISE_LIFT_MPS,
    SHORT_REASONS,
    GliderNow,
    Observation,
    Replanner,
    compass_deg,
    lift_report,
    observation_of,
)
from sim.route import Projection, RouteTracker
from sim.sensors import Reading, Sensors
from sim.thermalling import Circling, ThermalForecast, ThermalVisit
from sim.trim import trim_glider

NO_ESTIMATE = (math.nan,) * 6            # the thermal columns of a record flown outside a thermal


@dataclass(frozen=True)
class FlightConfig:
    dt: float = 1.0 / 120.0
    log_hz: float = 10.0
    navigation_hz: float = 10.0      # sensors, the path to follow, modes, thermalling (ArduPlane's navigation
    #                                  rate; divides the 120 Hz physics); the guidance law runs in JSBSim
    capture_radius_m: float = 30.0
    floor_m: float = 2.0
    ip_tolerance_m: float = 10.0
    rejoin_tolerance_m: float = 5.0
    timeout_margin_s: float = 300.0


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
    wall_time_s: float = 0.0
    steps: int = 0                                       # JSBSim steps flown


class Pilot:
    """One glider's flight: its airframe, sensors, autopilot state and records. The physics flies through the
    actual air (``air``); the autopilot knows the forecast (``forecast``) and what its sensors measure."""

    def __init__(self, scenario: Scenario, route: GliderRoute, params: AircraftParams, air: ThermalField,
                 frame: LocalFrame, config: FlightConfig, recorders: tuple = (), forecast: ThermalField | None = None,
                 seed: int = 0):
        self.scenario, self.air, self.frame, self.config = scenario, air, frame, config
        self.forecast = forecast if forecast is not None else ThermalField.of(scenario)
        self.params, self.recorders = params, recorders
        self.glider = scenario.glider(route.id)
        self.goal = complex(*self.glider.goal)
        self.known = scenario                                  # the thermals the autopilot believes in
        self.replanner = None                                  # set by fly_plan when the team replans
        self.observations, self.short_climbs = [], []          # for the replanner, taken at each poll
        self._lift: tuple[float, complex, float] | None = None     # (peak netto, where, height) of lift in cruise
        self._cruise_netto, self._last_netto_t, self._lift_reports = 0.0, 0.0, 0
        self.steps_per_tick = max(1, int(round(1.0 / (config.navigation_hz * config.dt))))
        self.tick_s = tick_s = config.dt * self.steps_per_tick
        polar = load_polar(scenario.aircraft)
        self.best_glide_ratio = polar["best_glide_ratio"]
        self.sensors = Sensors(params.sensors, GlidePolar(polar), seed,
                               scenario.gliders.index(self.glider), tick_s)
        self.reading: Reading | None = None
        self.ip_position = {p.id: complex(*p.at) for p in scenario.interest_points}
        self.speed = scenario.planner.cruise_speed_mps          # circling; each leg has its planned airspeed
        self.plan_version = 0
        self._take_route(route, scenario, self.forecast)
        self.bank_limit = math.radians(scenario.planner.bank_limit_deg)
        self.result = GliderFlight(self.glider.id)
        self.modes = ModeMachine()
        self.leg, self.t_leg = 0, 0.0
        self.circling: Circling | None = None
        self.records: list[FlightRecord] = []
        self._count, self._log_every = -1, max(1, int(round(1.0 / (config.log_hz * tick_s))))
        self._updraft = point_updraft(air)                     # = air.updraft_at, compiled (planner.air_point)
        self.projection = None
        self._last_fix: tuple | None = None              # (t, distance to the goal, height) at the last tick
        self._start()

    def _start(self) -> None:
        lat, lon, _ = self.frame.to_geodetic(*self.glider.start)
        self.airframe = Airframe(self.scenario.aircraft, self.config.dt)
        height = start_height_m(self.scenario, self.glider)
        self.wind_east, self.wind_north = float(self.air.wind[0]), float(self.air.wind[1])
        self.airframe.set_air(self.air.updraft_at(*self.glider.start, height), self.wind_east, self.wind_north)
        start = InitialState(height, self.leg_airspeeds[0], self.glider.heading_deg, lat_deg=lat, lon_deg=lon)
        trim = trim_glider(self.airframe, start)                      # in the air mass: the wind changes nothing
        if self.wind_east or self.wind_north:                         # then moving with the air
            self.airframe.start(replace(start, gamma_deg=trim.gamma_deg), trim.alpha_deg,
                                (self.wind_east, self.wind_north))
        self.airframe.engage(self.params.inner, trim.elevator, self.airframe.state().pitch_rad, self.params.guidance)
        self.result.start_height_m = height

    def _take_route(self, route: GliderRoute, known: Scenario, field: ThermalField) -> None:
        """Follow ``route`` from its start, knowing the thermals of ``known`` (the forecast, or a replan's map)
        and their ``field``."""
        self.known, self.forecast, self.tracker, self.legs = known, field, RouteTracker(route), route.legs
        self.thermal_ids = {t.id for t in known.thermals}
        self.leg_airspeeds = [leg.airspeed_mps or self.speed for leg in route.legs]
        self.planned_gains = {t.id: planned_gain(known, t.id) for t in known.thermals}
        self.planned_exits: dict[str, float] = {}
        if route.prediction is not None:                        # the physical model says what each climb gives
            self.planned_gains |= {t.id: t.gain_m for t in route.prediction.thermals}
            self.planned_exits = {t.id: t.exit_height_m for t in route.prediction.thermals}
        self.leg, self.t_leg, self._profile = 0, 0.0, None

    # --- what the replanner asks (sim.replanning) --------------------------------------------------------
    @property
    def flying(self) -> bool:
        return not self.result.detail

    @property
    def gliding(self) -> bool:
        """Flying and not circling: a glider that can take a new route now."""
        return self.flying and self.mode is not Mode.THERMAL and self.reading is not None

    def take_observations(self) -> list[Observation]:
        taken, self.observations = self.observations, []
        return taken

    def take_short_climbs(self) -> list[ThermalVisit]:
        taken, self.short_climbs = self.short_climbs, []
        return taken

    def now(self) -> GliderNow:
        """Where the autopilot believes it is: GPS position and course, altimeter height."""
        r = self.reading
        return GliderNow(self.id, r.position, compass_deg(r.ground_velocity), r.height_m, r.wind)

    def passed_points(self) -> set[str]:
        return {ip for ip, (d, _) in self.result.ip_closest.items() if d <= self.config.ip_tolerance_m}

    def remaining_points(self) -> set[str]:
        """The interest points still ahead on the route (the current leg's end included)."""
        return {leg.end_id for leg in self.legs[self.leg:] if leg.end_id in self.ip_position} - self.passed_points()

    def climbed_thermals(self) -> set[str]:
        """The thermals this glider found and climbed (they are not planned again)."""
        return {v.id for v in self.result.thermals if v.found}

    def remaining_sequence(self) -> tuple[str, ...]:
        return tuple(leg.end_id for leg in self.legs[self.leg:])

    def predicted_arrival_m(self) -> float | None:
        """The plan's predicted arrival height, moved by how far the glider is now above or below the height the
        plan predicted at its progress point (None without a physical prediction or while off the route)."""
        route = self.tracker.route
        if route.prediction is None or self.projection is None or self.mode is not Mode.CRUISE:
            return None
        if self._profile is None:
            self._profile = height_profile(self.known, route)
        planned_here = float(np.interp(self.projection.s, *self._profile))
        return route.prediction.arrival_height_m + self.reading.height_m - planned_here

    def follow(self, route: GliderRoute, known: Scenario, version: int, t: float) -> None:
        """Switch to a new route, which starts where the glider is, on its course (replan ``version``, at ``t``)."""
        self.plan_version = version
        self._take_route(route, known, ThermalField.of(known))
        for recorder in self.recorders:
            recorder.route(self.id, t, route, version)
        if self.mode is Mode.CRUISE:
            self.modes.go(Mode.REJOIN)                          # a cold projection onto the new route

    def event(self, event: dict) -> None:
        self._event(event)

    def _feel_for_lift(self, reading: Reading) -> None:
        """In cruise, lift the map does not know (filtered netto above CRUISE_LIFT_MPS) is reported once the
        glider is through it, at the point of its strongest netto."""
        if reading.t - self._last_netto_t < 0.1 - 1e-9:
            return
        dt, self._last_netto_t = reading.t - self._last_netto_t, reading.t
        netto = self.sensors.netto_since_last(reading.bank_rad)
        self._cruise_netto += (netto - self._cruise_netto) * min(dt / self.params.centring.netto_filter_s, 1.0)
        if self._cruise_netto >= CRUISE_LIFT_MPS:
            if self._lift is None or self._cruise_netto > self._lift[0]:
                self._lift = (self._cruise_netto, reading.position, reading.height_m)
        elif self._lift is not None:
            peak, at, height = self._lift
            self._lift = None
            if not self.replanner.knows_lift_near(self.id, at, height, reading.wind, reading.t):
                self._lift_reports += 1
                self.observations.append(lift_report(self.id, self._lift_reports, reading.t, at, height, peak,
                                                     reading.wind, self.known))

    @property
    def mode(self) -> Mode:
        return self.modes.mode

    @property
    def id(self) -> str:
        return self.glider.id

    # --- one step ------------------------------------------------------------------------------------
    def step(self) -> bool:
        """Fly one navigation tick; False once the flight has ended."""
        state = self.airframe.state()
        t, height = state.t, state.height_m
        if not state.finite:
            return self._end("diverged", f"non-finite state at t = {t:.2f} s")
        x, y = self.frame.to_local(state.lat_deg, state.lon_deg)
        here, ground = complex(x, y), state.ground_velocity
        updraft = self._tick_updraft(x, y, height, ground, state.climb_mps)
        self._count += 1
        self.reading = self.sensors.read(state, here)
        path, self.projection = self._guidance(state, self.reading)
        self._track_interest_points(t, here, self.projection)
        self.airframe.follow(path, self.speed if self.mode is Mode.THERMAL else self.leg_airspeeds[self.leg])
        if self._count % self._log_every == 0:
            self._record(state, x, y, updraft, self.projection)
        self.airframe.run(self.steps_per_tick)
        self.result.steps += self.steps_per_tick
        self.result.flown_distance_m += abs(ground) * self.tick_s
        return self._check_end(t, here, height, self.projection)

    def _tick_updraft(self, x: float, y: float, height: float, ground: complex, climb: float) -> float:
        """Give the physics the actual air's updraft for this tick's steps: the field at the middle of the tick's
        flight (the midpoint rule: the height gained over the tick is that of the field sampled at every step
        to second order in the tick, 1.2 m of flight at 10 Hz)."""
        half = 0.5 * self.tick_s
        updraft = self._updraft(x + ground.real * half, y + ground.imag * half, height + climb * half)
        if self._count < 0:                                    # the wind once (run_ic set it from the ic/ values),
            self.airframe.set_air(updraft, self.wind_east, self.wind_north)
        else:                                                  # then JSBSim keeps it: the updraft alone
            self.airframe.set_updraft(updraft)
        return updraft

    def _guidance(self, state: State, reading: Reading) -> tuple[PathAhead, Projection | None]:
        """The path to follow, the route (or the thermalling circle), as the sensors see it."""
        velocity_error = reading.ground_velocity - state.ground_velocity
        if self.mode is Mode.THERMAL:
            return self._thermal_guidance(reading, velocity_error), None
        here = reading.position
        if self.replanner is not None:
            self._feel_for_lift(reading)
        previous = self.leg
        cold = self.mode is Mode.REJOIN and self.t_leg == 0
        projection = self.tracker.project(here, self.leg, self.t_leg, cold=cold)
        self.leg, self.t_leg = projection.leg, projection.t
        if projection.leg != previous and self.legs[previous].end_id in self.thermal_ids:
            self._enter_thermal(state, self.legs[previous].end_id)
        if self.mode is Mode.REJOIN:
            off = abs(here - projection.point)
            self.result.rejoin_max_m = max(self.result.rejoin_max_m, off)
            if off < self.config.rejoin_tolerance_m:
                self.modes.go(Mode.CRUISE)
        return PathAhead(projection.tangent, projection.curvature, projection.cross_track, velocity_error, 0j,
                         self.bank_limit), projection

    # --- thermals ------------------------------------------------------------------------------------
    def _thermal_guidance(self, reading: Reading, velocity_error: complex) -> PathAhead:
        """Circle the estimated centre (or fly the search spiral) relative to the centre's own motion."""
        circling = self.circling
        dt = self.tick_s
        if circling.ekf_due(reading.t):
            circling.measure(reading, self.sensors.netto_since_last(reading.bank_rad))
        centre, radius, drift = circling.target(reading, dt)
        tangent, curvature, cross = circle_geometry(reading.position, centre, radius)
        reason = circling.update(reading, dt)
        if reason:
            self._leave_thermal(reading.t, reading.height_m, reason)
        return PathAhead(tangent, curvature, cross, velocity_error, drift, circling.bank_limit_rad)

    def _enter_thermal(self, state: State, thermal_id: str) -> None:
        self.modes.go(Mode.THERMAL)
        visit = ThermalVisit(thermal_id, self.planned_gains[thermal_id], state.t, state.height_m,
                             planned_exit_height_m=self.planned_exits.get(thermal_id, math.nan))
        leg_out = self.legs[self.leg]                          # the projection has already moved on to it
        exit_tangent = self.tracker.project(leg_out.curve.p0, self.leg, 0.0).tangent
        self.sensors.restart_netto()                           # the thermal's netto average starts here
        self.circling = Circling(self.params.thermal, self.params.centring, visit, self._forecast_of(thermal_id),
                                 self.speed, exit_tangent, self.reading.wind, self.scenario.planner.ceiling_m,
                                 self.tracker.route.prediction is not None, self._search_floor(thermal_id))
        self._event({"t": state.t, "type": "thermal_entered", "id": thermal_id, "height_m": state.height_m})

    def _search_floor(self, thermal_id: str) -> float:
        """With a team that replans, the height a search for a thermal must not go below: enough to glide at the
        polar's best ratio (still air) to the goal or to the nearest other thermal believed in, plus the reserve.
        Below it a search only buys a land-out, above it the replan after ``not_found`` still has a way on.
        Without replanning the route needs this thermal, and the search goes on to its end."""
        if self.replanner is None:
            return -math.inf
        here = self.reading.position
        ways_on = [complex(*self.glider.goal)] + [complex(*t.at) for t in self.known.thermals if t.id != thermal_id]
        return self.scenario.planner.reserve_m + min(abs(w - here) for w in ways_on) / self.best_glide_ratio

    def _forecast_of(self, thermal_id: str) -> ThermalForecast:
        """What the autopilot believes of a thermal (the forecast, or the map of the last replan): its foot, rise
        rate and peak at the glider's height, the column leaning in the wind the glider measures (a forecast wind
        3 m/s off puts the centre 360 m off at 300 m, beyond any search)."""
        field, thermal = self.forecast, next(t for t in self.known.thermals if t.id == thermal_id)
        forecast_centre = field.centre_at(thermal_id, self.reading.height_m)
        peak = field.updraft_at(forecast_centre.real, forecast_centre.imag, self.reading.height_m) + field.sink_mps
        foot, wind, rise = complex(*thermal.at), self.reading.wind, thermal.rise_rate_mps
        return ThermalForecast(lambda z: column_centre(foot, wind, z, rise), rise, peak)

    def _leave_thermal(self, t: float, height: float, reason: str) -> None:
        circling = self.circling
        v = circling.finish(t, height, reason)
        self.result.thermals.append(v)
        if self.replanner is not None:
            self.observations.append(observation_of(self.id, v, circling.forecast, circling.wind))
            if reason in SHORT_REASONS:
                self.short_climbs.append(v)
        self._event({"t": t, "type": "thermal_left", "id": v.id, "height_m": height, "gain_m": v.achieved_gain_m,
                     "reason": reason, "found": v.found, "search_time_s": v.search_time_s})
        self.modes.go(Mode.REJOIN)
        self.t_leg, self.circling = 0.0, None

    # --- interest points -----------------------------------------------------------------------------
    def _track_interest_points(self, t: float, here: complex, projection: Projection | None) -> None:
        """Closest approach to each interest point while on the legs into and out of it."""
        if projection is None:
            return
        for j in (self.leg - 1, self.leg):
            if 0 <= j < len(self.legs) - 1:
                ip = self.legs[j].end_id
                if ip in self.thermal_ids:
                    continue
                distance = abs(here - self.ip_position[ip])
                if distance < self.result.ip_closest.get(ip, (math.inf, 0.0))[0]:
                    self.result.ip_closest[ip] = (distance, t)

    # --- recording and ending ------------------------------------------------------------------------
    def _record(self, s: State, x: float, y: float, updraft: float, projection: Projection | None) -> None:
        progress = projection.s if projection is not None else math.nan
        cross = projection.cross_track if projection is not None else math.nan
        record = FlightRecord(s.t, x, y, s.height_m, s.lat_deg, s.lon_deg, s.airspeed_mps, s.climb_mps, s.bank_rad,
                              s.pitch_rad, s.heading_rad, s.sideslip_rad, updraft, int(self.mode), progress, cross,
                              self.leg, *self._thermal_columns(s.height_m), self.plan_version)
        self.records.append(record)
        for recorder in self.recorders:
            recorder.record(self.result.id, record)

    def _thermal_columns(self, height: float) -> tuple[float, ...]:
        """The estimate (centre, radius, strength) and the actual centre while thermalling, for the records."""
        if self.circling is None:
            return NO_ESTIMATE
        estimate = self.circling.ekf.estimate
        thermal = self.circling.visit.id
        actual = self.air.centre_at(thermal, height) if self.air.has(thermal) else complex(math.nan, math.nan)
        return (estimate.centre.real, estimate.centre.imag, estimate.radius_m, estimate.strength_mps, actual.real,
                actual.imag)

    def _event(self, event: dict) -> None:
        self.result.events.append(event)
        for recorder in self.recorders:
            recorder.event(self.result.id, event)

    def _check_end(self, t: float, here: complex, height: float, projection: Projection | None) -> bool:
        previous, self._last_fix = self._last_fix, (t, abs(here - self.goal), height)
        if self._last_fix[1] <= self.config.capture_radius_m:
            t, height = self._at_capture_circle(previous, self._last_fix)
            return self._end("goal", f"reached the goal at t = {t:.1f} s, {height:.1f} m above ground", t, height)
        if height < self.config.floor_m:
            return self._end("landed_out", self._landout_detail(t, here, projection))
        return True

    def _landout_detail(self, t: float, here: complex, projection: Projection | None) -> str:
        s = projection.s if projection is not None else math.nan
        leg = self.legs[self.leg]
        lost = self.result.start_height_m - self.config.floor_m
        ratio = self.result.flown_distance_m / lost if lost > 0 else math.inf
        return (f"landed out at t = {t:.1f} s at ({here.real:.0f}, {here.imag:.0f}) m, {s:.0f} m along the "
                f"planned route on leg {leg.start_id} -> {leg.end_id}, {abs(complex(*self.glider.goal) - here):.0f} m "
                f"from the goal: it flew {self.result.flown_distance_m:.0f} m on {lost:.0f} m of height (1:{ratio:.1f}) "
                f"where the plan assumed 1:{self.scenario.planner.glide_ratio:.1f}")

    def _at_capture_circle(self, before: tuple | None, after: tuple) -> tuple[float, float]:
        """(time, height) where the glider crossed the goal's capture circle, interpolated between the fixes
        (time, distance to the goal, height) of the ticks either side: the arrival is measured on the circle,
        not up to a tick (1.2 m of flight at 10 Hz) inside it and a tick's flight later. A glider that starts
        inside the circle (no fix ``before``) arrives where it starts."""
        if before is None:
            return after[0], after[2]
        (t0, d0, h0), (t1, d1, h1) = before, after
        f = (d0 - self.config.capture_radius_m) / (d0 - d1)
        return t0 + f * (t1 - t0), h0 + f * (h1 - h0)

    def _end(self, outcome: str, detail: str, now: float | None = None, height: float | None = None) -> bool:
        """End the flight; ``now`` and ``height`` default to the airframe's."""
        r = self.result
        r.outcome, r.detail = outcome, detail
        r.final_height_m = self.airframe.height_m() if height is None else height
        now = self.airframe.time_s if now is None else now
        self._event({"t": now, "type": outcome, "detail": detail})
        if self.circling is not None:                      # ended while circling
            self._leave_thermal(now, r.final_height_m, outcome)
        return False

    def finish(self) -> GliderFlight:
        r = self.result
        if not r.detail:
            r.final_height_m = self.airframe.height_m()
            r.detail = f"no goal after {self.airframe.time_s:.0f} s"
            self._event({"t": self.airframe.time_s, "type": "timeout", "detail": r.detail})
        r.records = to_columns(self.records)
        for ip, (distance, t) in r.ip_closest.items():
            kind = "interest_point_passed" if distance <= self.config.ip_tolerance_m else "interest_point_missed"
            self._event({"t": t, "type": kind, "id": ip, "closest_m": distance})
        r.events.sort(key=lambda e: e["t"])
        return r

    def timeout_s(self) -> float:
        """Twice the cruise time, plus the longest circling at every thermal, plus a margin."""
        cruise = self.tracker.length / self.speed
        return 2.0 * cruise + len(self.thermal_ids) * self.params.thermal.max_time_s + self.config.timeout_margin_s


def fly_plan(scenario: Scenario, plan: Plan, air: ThermalField | None = None, config: FlightConfig = FlightConfig(),
             recorders: tuple = (), seed: int = 0, replanner: Replanner | None = None) -> list[GliderFlight]:
    """Fly every glider of a plan (its routes), each in its own JSBSim instance, stepped in lockstep so that
    what the recorders receive is in time order. ``air`` is the air the physics flies through (default: the
    scenario's actual air); the autopilot knows the forecast. ``seed`` seeds the sensors' noise; a
    ``replanner`` (``sim.replanning``) watches the team between steps and replans. The recorders are closed on
    every path out (exceptions, Ctrl-C, and SIGTERM, which ``soar`` turns into SystemExit)."""
    try:
        air = air if air is not None else ThermalField.actual(scenario)
        pilots = start_pilots(scenario, plan, air, config, recorders, seed)
        for pilot in pilots:
            pilot.replanner = replanner
        _lockstep(pilots, replanner)
        return [p.finish() for p in pilots]
    finally:
        for recorder in recorders:
            recorder.close()


def start_pilots(scenario: Scenario, plan: Plan, air: ThermalField, config: FlightConfig, recorders: tuple = (),
                 seed: int = 0) -> list[Pilot]:
    """One pilot per glider of the plan, its airframe started, trimmed and engaged, flying through ``air`` and
    knowing the forecast (``fly_plan``'s start, and ``bench/flight.py``'s replay of a flight)."""
    forecast = ThermalField.of(scenario)
    params = load_params(scenario.aircraft)
    frame = LocalFrame(*(scenario.origin or DEFAULT_ORIGIN))
    return [Pilot(scenario, route, params, air, frame, config, recorders, forecast, seed)
            for route in plan.routes.gliders]


def _lockstep(pilots: list[Pilot], replanner: Replanner | None = None) -> None:
    limits = [p.timeout_s() for p in pilots]
    active = list(range(len(pilots)))
    while active:
        for k in list(active):
            pilot = pilots[k]
            started = time.perf_counter()
            flying = pilot.airframe.time_s < limits[k] and pilot.step()
            pilot.result.wall_time_s += time.perf_counter() - started
            if not flying:
                active.remove(k)
        if replanner is not None and active:
            replanner.poll(pilots, pilots[active[0]].airframe.time_s)
