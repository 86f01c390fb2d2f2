"""Flying a plan: each glider in its own airframe (JSBSim by default), from its start, trimmed at its first leg's
airspeed, at a fixed step, through the actual air, following its PH route (``fly_plan``).

One :class:`Pilot` per glider flies it a navigation tick at a time (``navigation_hz``): it reads the state,
feeds the physics the actual air's updraft, reads the sensors, asks the autopilot (``sim.autopilot``) for the path
ahead and the airspeed, and lets the airframe fly the tick's steps, in which JSBSim's own flight-control system
runs the guidance law (``sim.guidance``, ``aircraft/systems/path-following.xml``) and the inner loops
(``aircraft/systems/inner-loops.xml``) at every step. The flight log (``sim.flight_log``) keeps the records and
events. Cross-track statistics are over cruise; the rejoin's largest error is reported apart. Every flight ends
with an outcome: ``goal`` (its arrival height where it crossed the capture circle), ``landed_out``, ``diverged``
(non-finite state) or ``timeout``.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

from planner import GlidePolar, GliderRoute, Plan, Scenario, ThermalField, load_polar, point_updraft, start_height_m
from sim.airframe import AirframeStart, start_jsbsim
from sim.autopilot import Autopilot
from sim.flight_log import FlightLog, GliderFlight, Recorder
from sim.geodesy import LocalFrame, scenario_frame
from sim.jsbsim_io import State
from sim.modes import Mode
from sim.params import AircraftParams, SafetyVolume, load_params
from sim.records import FlightRecord
from sim.replanning import GliderNow, Observation, Replanner
from sim.route import Projection
from sim.sensors import Sensors
from sim.separation import SeparationMonitor
from sim.tactics import SafeLanding, Tactics, field_at
from sim.thermalling import ThermalVisit

__all__ = ["FlightConfig", "GliderFlight", "Pilot", "Recorder", "fly_plan", "start_pilots"]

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


class Pilot:
    """One glider in flight: its airframe (the physics, through the actual air ``air``), its sensors, its
    autopilot (``sim.autopilot``: the forecast and what the sensors measure, nothing else) and its flight log.
    It is what the replanner sees of a team member (``sim.replanning.TeamMember``)."""

    def __init__(self, scenario: Scenario, route: GliderRoute, params: AircraftParams, air: ThermalField,
                 frame: LocalFrame, config: FlightConfig, recorders: tuple = (), forecast: ThermalField | None = None,
                 seed: int = 0, start_airframe: AirframeStart = start_jsbsim):
        self.scenario, self.air, self.frame, self.config = scenario, air, frame, config
        self.glider = scenario.glider(route.id)
        self.goal = complex(*self.glider.goal)
        self.steps_per_tick = max(1, int(round(1.0 / (config.navigation_hz * config.dt))))
        self.tick_s = tick_s = config.dt * self.steps_per_tick
        polar = GlidePolar(load_polar(scenario.aircraft))
        self.sensors = Sensors(params.sensors, polar, seed, scenario.gliders.index(self.glider), tick_s)
        self.log = FlightLog(self.glider.id, recorders, config.ip_tolerance_m)
        self.result = self.log.result
        self.tactics = Tactics.of(scenario, self.glider, polar, config.capture_radius_m)
        self.autopilot = Autopilot(scenario, self.glider, route, params, self.sensors, self.tactics, tick_s,
                                   self.log.event, forecast, config.rejoin_tolerance_m)
        self.ip_position = {p.id: complex(*p.at) for p in scenario.interest_points}
        self._count, self._log_every = -1, max(1, int(round(1.0 / (config.log_hz * tick_s))))
        self._updraft = point_updraft(air)                     # = air.updraft_at, compiled (planner.air)
        self._last_fix: tuple | None = None              # (t, distance to the goal, height) at the last tick
        self.wind_east, self.wind_north = float(air.wind[0]), float(air.wind[1])
        self.airframe = start_airframe(scenario, self.glider, params, air, frame, self.autopilot.first_airspeed_mps,
                                       config.dt)
        self.result.start_height_m = start_height_m(scenario, self.glider)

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
        reading = self.sensors.read(state, here)
        path, airspeed = self.autopilot.tick(reading)
        projection = self.autopilot.projection
        self._track_interest_points(t, here, projection)
        self.airframe.follow(path, airspeed, reading.ground_velocity - state.ground_velocity)
        if self._count % self._log_every == 0:
            self._record(state, x, y, updraft, projection)
        self.airframe.run(self.steps_per_tick)
        self.result.steps += self.steps_per_tick
        self.result.flown_distance_m += abs(ground) * self.tick_s
        return self._check_end(t, here, height, projection)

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

    def _track_interest_points(self, t: float, here: complex, projection: Projection | None) -> None:
        """Closest approach (the true position: this is scoring) to each interest point while on the legs into
        and out of it."""
        if projection is None:
            return
        autopilot = self.autopilot
        legs = autopilot.legs
        for j in (autopilot.leg - 1, autopilot.leg):
            if 0 <= j < len(legs) - 1:
                ip = legs[j].end_id
                if ip not in autopilot.thermal_ids:
                    self.log.approach(ip, abs(here - self.ip_position[ip]), t)

    # --- what the replanner asks (sim.replanning.TeamMember) ---------------------------------------------
    @property
    def flying(self) -> bool:
        return not self.result.detail

    @property
    def gliding(self) -> bool:
        """Flying and not circling: a glider that can take a new route now."""
        return self.flying and self.autopilot.gliding

    def now(self) -> GliderNow:
        return self.autopilot.now()

    def take_observations(self) -> list[Observation]:
        return self.autopilot.take_observations()

    def take_short_climbs(self) -> list[ThermalVisit]:
        return self.autopilot.take_short_climbs()

    def passed_points(self) -> set[str]:
        return self.log.passed_points()

    def remaining_points(self) -> set[str]:
        """The interest points still ahead on the route (the current leg's end included)."""
        return self.autopilot.points_ahead() - self.passed_points()

    def climbed_thermals(self) -> set[str]:
        return self.autopilot.climbed_thermals()

    def searching(self) -> tuple[str, float] | None:
        return self.autopilot.searching()

    def remaining_sequence(self) -> tuple[str, ...]:
        return self.autopilot.remaining_sequence()

    def predicted_arrival_m(self) -> float | None:
        return self.autopilot.predicted_arrival_m()

    def goal_in_reach(self) -> bool:
        """Is the goal in final-glide reach above the ground, by what the sensors read?"""
        r = self.autopilot.reading
        return self.tactics.goal_in_reach(r.position, r.height_m, r.wind, with_reserve=False)

    def land_at_field(self, reason: str) -> str | None:
        """Divert to the field in reach with the most height to spare; its id (None: none in reach, and the
        glider flies on by its own tactics, which may still find one)."""
        field = self.autopilot.nearest_field_in_reach()
        if field is None:
            self.autopilot.on_its_own = True
            return None
        self.autopilot.land_at(field, self.autopilot.reading, reason)
        return field.id

    def follow(self, route: GliderRoute, known: Scenario, version: int, t: float) -> None:
        """Switch to a new route, which starts where the glider is, on its course (replan ``version``, at ``t``)."""
        self.autopilot.follow(route, known, version)
        self.log.route(t, route, version)

    def event(self, event: dict) -> None:
        self.log.event(event)

    # --- recording and ending ------------------------------------------------------------------------
    def _record(self, s: State, x: float, y: float, updraft: float, projection: Projection | None) -> None:
        progress = projection.s if projection is not None else math.nan
        cross = projection.cross_track if projection is not None else math.nan
        autopilot = self.autopilot
        self.log.record(FlightRecord(s.t, x, y, s.height_m, s.lat_deg, s.lon_deg, s.airspeed_mps, s.climb_mps,
                                     s.bank_rad, s.pitch_rad, s.heading_rad, s.sideslip_rad, updraft, int(autopilot.mode),
                                     progress, cross, autopilot.leg, *self._thermal_columns(s.height_m),
                                     autopilot.plan_version))

    def _thermal_columns(self, height: float) -> tuple[float, ...]:
        """The estimate (centre, radius, strength) and the actual centre while thermalling, for the records."""
        circling = self.autopilot.circling
        if circling is None:
            return NO_ESTIMATE
        estimate = circling.ekf.estimate
        thermal = circling.visit.id
        actual = self.air.centre_at(thermal, height) if self.air.has(thermal) else complex(math.nan, math.nan)
        return (estimate.centre.real, estimate.centre.imag, estimate.radius_m, estimate.strength_mps, actual.real,
                actual.imag)

    def _check_end(self, t: float, here: complex, height: float, projection: Projection | None) -> bool:
        """The goal is reached inside its capture circle on the route's last leg, flying on (not circling): a route
        that passes by its goal on the way to an interest point, or climbs a thermal beside it, has not arrived."""
        previous, self._last_fix = self._last_fix, (t, abs(here - self.goal), height)
        if self._last_fix[1] <= self.config.capture_radius_m and self._on_the_way_home():
            t, height = self._at_capture_circle(previous, self._last_fix)
            return self._end("goal", f"reached the goal at t = {t:.1f} s, {height:.1f} m above ground", t, height)
        landing = self.autopilot.landing
        if landing is not None and self.tactics.over(landing, here):
            return self._at_field(landing, t, height)
        if height < self.config.floor_m:
            field = field_at(self.tactics.fields, here)
            if field is not None:
                return self._at_field(field, t, height)
            return self._end("landed_out", self._landout_detail(t, here, projection))
        return True

    def _at_field(self, field: SafeLanding, t: float, height: float) -> bool:
        """Over a landing field's circle (diverted to it: at any height; else on landing): a safe landing."""
        self.result.landing_field = field.id
        return self._end("landed_at_field", f"landed at field {field.id} at t = {t:.1f} s, {height:.1f} m above "
                         f"ground, {abs(self.goal - field.at):.0f} m from the goal", t, height)

    def _on_the_way_home(self) -> bool:
        autopilot = self.autopilot
        return autopilot.leg == len(autopilot.legs) - 1 and autopilot.mode is not Mode.THERMAL

    def _landout_detail(self, t: float, here: complex, projection: Projection | None) -> str:
        s = projection.s if projection is not None else math.nan
        leg = self.autopilot.legs[self.autopilot.leg]
        lost = self.result.start_height_m - self.config.floor_m
        ratio = self.result.flown_distance_m / lost if lost > 0 else math.inf
        return (f"landed out at t = {t:.1f} s at ({here.real:.0f}, {here.imag:.0f}) m, {s:.0f} m along the "
                f"planned route on leg {leg.start_id} -> {leg.end_id}, {abs(self.goal - here):.0f} m "
                f"from the goal: it flew {self.result.flown_distance_m:.0f} m on {lost:.0f} m of height (1:{ratio:.1f}) "
                f"where the plan assumed 1:{self.scenario.planner.glide_ratio:.1f}")

    def _at_capture_circle(self, before: tuple | None, after: tuple) -> tuple[float, float]:
        """(time, height) where the glider crossed the goal's capture circle, interpolated between the fixes
        (time, distance to the goal, height) of the ticks either side: the arrival is measured on the circle,
        not up to a tick (1.2 m of flight at 10 Hz) inside it and a tick's flight later. A glider that was inside
        the circle already (it starts there, or was there before its last leg) arrives where it is."""
        if before is None or before[1] <= self.config.capture_radius_m:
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
        self.log.event({"t": now, "type": outcome, "detail": detail})
        self.autopilot.stop(now, r.final_height_m, outcome)
        return False

    def finish(self) -> GliderFlight:
        r = self.result
        if not r.detail:
            r.final_height_m = self.airframe.height_m()
            r.detail = f"no goal after {self.airframe.time_s:.0f} s"
            self.log.event({"t": self.airframe.time_s, "type": "timeout", "detail": r.detail})
        return self.log.finish(self.autopilot.visits, self.autopilot.rejoin_max_m)

    def timeout_s(self) -> float:
        return self.autopilot.timeout_s(self.config.timeout_margin_s)


def fly_plan(scenario: Scenario, plan: Plan, air: ThermalField | None = None, config: FlightConfig = FlightConfig(),
             recorders: tuple = (), seed: int = 0, replanner: Replanner | None = None,
             start_airframe: AirframeStart = start_jsbsim) -> list[GliderFlight]:
    """Fly every glider of a plan (its routes), each in its own airframe, stepped in lockstep so that what the
    recorders receive is in time order. ``air`` is the air the physics flies through (default: the scenario's
    actual air); the autopilot knows the forecast. ``seed`` seeds the sensors' noise; a ``replanner``
    (``sim.replanning``) watches the team between steps and replans; ``start_airframe`` chooses the physics
    (JSBSim, or the point mass of ``sim.point_mass``). The recorders are closed on every path out (exceptions,
    Ctrl-C, and SIGTERM, which ``soar`` turns into SystemExit)."""
    try:
        air = air if air is not None else ThermalField.actual(scenario)
        pilots = start_pilots(scenario, plan, air, config, recorders, seed, start_airframe)
        for pilot in pilots:
            pilot.autopilot.team = replanner
        volume = load_params(scenario.aircraft).safety
        separation = SeparationMonitor(SafetyVolume(*scenario.separation_m) if scenario.separation_m else volume)
        _lockstep(pilots, replanner, separation)
        return [_with_separation(p.finish(), separation) for p in pilots]
    finally:
        for recorder in recorders:
            recorder.close()


def start_pilots(scenario: Scenario, plan: Plan, air: ThermalField, config: FlightConfig, recorders: tuple = (),
                 seed: int = 0, start_airframe: AirframeStart = start_jsbsim) -> list[Pilot]:
    """One pilot per glider of the plan, its airframe started, trimmed and engaged, flying through ``air`` and
    knowing the forecast (``fly_plan``'s start, and ``bench/flight.py``'s replay of a flight)."""
    forecast = ThermalField.of(scenario)
    params = load_params(scenario.aircraft)
    frame = scenario_frame(scenario)
    return [Pilot(scenario, route, params, air, frame, config, recorders, forecast, seed, start_airframe)
            for route in plan.routes.gliders]


def _lockstep(pilots: list[Pilot], replanner: Replanner | None = None,
              separation: SeparationMonitor | None = None) -> None:
    limits = [p.timeout_s() for p in pilots]
    active = list(range(len(pilots)))
    logged = [0] * len(pilots)
    while active:
        for k in list(active):
            pilot = pilots[k]
            started = time.perf_counter()
            flying = pilot.airframe.time_s < limits[k] and pilot.step()
            pilot.result.wall_time_s += time.perf_counter() - started
            if not flying:
                active.remove(k)
        if separation is not None and len(pilots) > 1:
            _watch_separation(pilots, logged, separation)
        if replanner is not None and active:
            replanner.poll(pilots, pilots[active[0]].airframe.time_s)


def _watch_separation(pilots: list[Pilot], logged: list[int], separation: SeparationMonitor) -> None:
    """The records the gliders logged this round (in lockstep: one logging step for all, or none), to the
    separation monitor; a loss of separation is an event of both gliders."""
    new = {}
    for k, pilot in enumerate(pilots):
        if len(pilot.log.records) > logged[k]:
            logged[k] = len(pilot.log.records)
            new[pilot.id] = pilot.log.records[-1]
    for loss in separation.observe(new) if len(new) > 1 else ():
        for pilot in pilots:
            if pilot.id in loss.closest.gliders:
                pilot.log.event(loss.as_event())


def _with_separation(flight: GliderFlight, separation: SeparationMonitor) -> GliderFlight:
    flight.min_separation = separation.closest.get(flight.id)
    flight.separation_losses = [loss.as_event() for loss in separation.losses_of(flight.id)]
    return flight
