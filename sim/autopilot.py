"""The autopilot: what one glider decides, from what its sensors read, a navigation tick at a time. No physics
and no JSBSim here: it is given a :class:`sim.sensors.Reading` and returns the path ahead and the airspeed to fly
(``tick``), and an airframe (``sim.airframe``: JSBSim, or the point-mass model that tests its decisions in a
fraction of the time) flies them.

It follows its route (the nearest point, ``sim.route``), circles thermal waypoints (``sim.thermalling``) in the
modes of ``sim.modes``, searches and lands out by the rules of ``sim.tactics``, and, in a team that replans
(``sim.replanning``), reports what it learns of the air and takes the new routes it is given. What it does is
told to the flight log through ``events`` (a callable taking an event dict); the thermals it visited are
``visits``.
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from planner import (
    Glider,
    GliderRoute,
    Scenario,
    ThermalField,
    column_centre,
    compass_deg,
    height_profile,
    planned_gain,
)
from sim.guidance import PathAhead, circle_geometry
from sim.modes import Mode, ModeMachine
from sim.params import AircraftParams
from sim.replanning import CRUISE_LIFT_MPS, SHORT_REASONS, GliderNow, Observation, lift_report, observation_of
from sim.route import Projection, RouteTracker
from sim.sensors import Reading, Sensors
from sim.tactics import SafeLanding, Tactics
from sim.thermalling import Circling, ThermalForecast, ThermalVisit

TACTICS_EVERY_S = 1.0          # how often a glider on its route asks whether it must land out


class Autopilot:
    """One glider's decisions. It knows the forecast (``forecast``: what the planner saw) and what ``sensors``
    read; ``tactics`` its rules (``sim.tactics``); ``team`` is the replanner when the team replans (None: the glider
    flies its plan alone)."""

    def __init__(self, scenario: Scenario, glider: Glider, route: GliderRoute, params: AircraftParams,
                 sensors: Sensors, tactics: Tactics, tick_s: float, events: Callable[[dict], None],
                 forecast: ThermalField | None = None, rejoin_tolerance_m: float = 5.0):
        self.scenario, self.glider, self.params, self.sensors = scenario, glider, params, sensors
        self.tactics, self.tick_s, self.events = tactics, tick_s, events
        self.landing: SafeLanding | None = None               # the field it is landing at (mode LAND)
        self.on_its_own = False                               # the replanner has left it to its own tactics
        self._next_tactics_t = TACTICS_EVERY_S
        self.rejoin_tolerance_m = rejoin_tolerance_m
        self.team = None                                       # set by the flight when the team replans
        self.observations: list[Observation] = []             # for the replanner, taken at each poll
        self.short_climbs: list[ThermalVisit] = []
        self.visits: list[ThermalVisit] = []                  # every thermal visited, in order
        self.rejoin_max_m = 0.0                               # the largest cross-track error while rejoining
        self._lift: tuple[float, complex, float] | None = None     # (peak netto, where, height) of lift in cruise
        self._cruise_netto, self._last_netto_t, self._lift_reports = 0.0, 0.0, 0
        self.speed = scenario.planner.cruise_speed_mps          # circling; each leg has its planned airspeed
        self.bank_limit = math.radians(scenario.planner.bank_limit_deg)
        self.plan_version = 0
        self.modes = ModeMachine()
        self.circling: Circling | None = None
        self.reading: Reading | None = None
        self.projection: Projection | None = None
        self._take_route(route, scenario, forecast if forecast is not None else ThermalField.of(scenario))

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

    @property
    def mode(self) -> Mode:
        return self.modes.mode

    @property
    def id(self) -> str:
        return self.glider.id

    @property
    def first_airspeed_mps(self) -> float:
        """The airspeed the flight starts at (its first leg's), which the airframe is trimmed for."""
        return self.leg_airspeeds[0]

    # --- one tick ------------------------------------------------------------------------------------
    def tick(self, reading: Reading) -> tuple[PathAhead, float]:
        """The path to follow and the true airspeed to fly until the next tick, as the sensors see it now."""
        self.reading = reading
        if self.mode is Mode.THERMAL:
            path, self.projection = self._thermal_guidance(reading), None
        elif self.mode is Mode.LAND:
            return self._landing_guidance(reading)
        else:
            path, self.projection = self._route_guidance(reading)
            self._consider_landing_out(reading)
        return path, self.speed if self.mode is Mode.THERMAL else self.leg_airspeeds[self.leg]

    def _route_guidance(self, reading: Reading) -> tuple[PathAhead, Projection]:
        """The route's nearest point (entering a thermal when a thermal waypoint is passed; back in cruise once
        a rejoin is within its tolerance)."""
        here = reading.position
        if self.team is not None:
            self._feel_for_lift(reading)
        previous = self.leg
        cold = self.mode is Mode.REJOIN and self.t_leg == 0
        projection = self.tracker.project(here, self.leg, self.t_leg, cold=cold)
        self.leg, self.t_leg = projection.leg, projection.t
        if projection.leg != previous and self.legs[previous].end_id in self.thermal_ids:
            self._enter_thermal(reading, self.legs[previous].end_id)
        if self.mode is Mode.REJOIN:
            off = abs(here - projection.point)
            self.rejoin_max_m = max(self.rejoin_max_m, off)
            if off < self.rejoin_tolerance_m:
                self.modes.go(Mode.CRUISE)
        return PathAhead(projection.tangent, projection.curvature, projection.cross_track, 0j,
                         self.bank_limit), projection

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
            if not self.team.knows_lift_near(self.id, at, height, reading.wind, reading.t):
                self._lift_reports += 1
                self.observations.append(lift_report(self.id, self._lift_reports, reading.t, at, height, peak,
                                                     reading.wind, self.known))

    # --- landing out -------------------------------------------------------------------------------------
    def _consider_landing_out(self, reading: Reading) -> None:
        """Once a second on the route: when neither the goal nor a thermal ahead is in reach, land at the best
        field in reach (``Tactics.outlanding``). In a team that replans, the replanner decides first (it knows the
        thermals the team has found, and sends a glider no plan brings home to a field itself): the glider decides
        alone once the replanner has left it to fly on along its plan (``on_its_own``)."""
        if reading.t < self._next_tactics_t or not self.tactics.fields or self.mode is Mode.THERMAL:
            return
        if self.team is not None and not self.on_its_own:
            return
        self._next_tactics_t = reading.t + TACTICS_EVERY_S
        ahead = {leg.end_id for leg in self.legs[self.leg:]}
        thermals = [complex(*t.at) for t in self.known.thermals if t.id in ahead]
        field = self.tactics.outlanding(reading.position, reading.height_m, reading.wind, thermals)
        if field is not None:
            self.land_at(field, reading, "neither the goal nor a thermal ahead is in reach")

    def land_at(self, field: SafeLanding, reading: Reading, reason: str) -> None:
        """Divert to a landing field and land there."""
        self.landing, self.projection = field, None
        self.modes.go(Mode.LAND)
        reach = self.tactics.reach(field, reading.position, reading.height_m, reading.wind)
        self.events({"t": reading.t, "type": "diverted", "field": field.id, "height_m": reading.height_m,
                     "margin_m": reach.margin_m, "reason": reason})

    def _landing_guidance(self, reading: Reading) -> tuple[PathAhead, float]:
        """Straight to the field at the speed to fly for the wind, then around its centre inside its circle."""
        field = self.landing
        track = field.at - reading.position
        airspeed = self.tactics.polar.final_glide(track, reading.wind)[1]
        if abs(track) > 0.5 * field.radius_m:
            return PathAhead(track / abs(track), 0.0, 0.0, 0j, self.bank_limit), airspeed
        tangent, curvature, cross = circle_geometry(reading.position, field.at, 0.5 * field.radius_m)
        return PathAhead(tangent, curvature, cross, 0j, self.bank_limit), airspeed

    def nearest_field_in_reach(self) -> SafeLanding | None:
        """The field in reach above the ground with the most height to spare (None: none, or the glider is not on
        its route: circling, or landing already), for the replanner's landing when no plan brings it home."""
        if self.mode not in (Mode.CRUISE, Mode.REJOIN):
            return None
        r = self.reading
        return self.tactics.best_field(r.position, r.height_m, r.wind)

    # --- thermals ------------------------------------------------------------------------------------
    def _thermal_guidance(self, reading: Reading) -> PathAhead:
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
        return PathAhead(tangent, curvature, cross, drift, circling.bank_limit_rad)

    def _enter_thermal(self, reading: Reading, thermal_id: str) -> None:
        self.modes.go(Mode.THERMAL)
        visit = ThermalVisit(thermal_id, self.planned_gains[thermal_id], reading.t, reading.height_m,
                             planned_exit_height_m=self.planned_exits.get(thermal_id, math.nan))
        leg_out = self.legs[self.leg]                          # the projection has already moved on to it
        exit_tangent = self.tracker.project(leg_out.curve.p0, self.leg, 0.0).tangent
        self.sensors.restart_netto()                           # the thermal's netto average starts here
        self.circling = Circling(self.params.thermal, self.params.centring, visit, self._forecast_of(thermal_id),
                                 self.speed, exit_tangent, reading.wind, self.scenario.planner.ceiling_m,
                                 self.tracker.route.prediction is not None, self._search_floor(thermal_id))
        self.events({"t": reading.t, "type": "thermal_entered", "id": thermal_id, "height_m": reading.height_m})

    def _search_floor(self, thermal_id: str) -> float:
        """The height a search for the thermal must not go below (``Tactics.search_floor``): where the best safe
        landing stops being in final-glide reach with the reserve, or the reserve when none is in reach."""
        r = self.reading
        return self.tactics.search_floor(r.position, r.height_m, r.wind)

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
        self.visits.append(v)
        if self.team is not None:
            self.observations.append(observation_of(self.id, v, circling.forecast, circling.wind))
            if reason in SHORT_REASONS:
                self.short_climbs.append(v)
        self.events({"t": t, "type": "thermal_left", "id": v.id, "height_m": height, "gain_m": v.achieved_gain_m,
                     "reason": reason, "found": v.found, "search_time_s": v.search_time_s})
        self.modes.go(Mode.REJOIN)
        self.t_leg, self.circling = 0.0, None

    def stop(self, t: float, height: float, outcome: str) -> None:
        """The flight has ended (``outcome``): a climb in progress ends with it."""
        if self.circling is not None:
            self._leave_thermal(t, height, outcome)

    # --- what the replanner asks (sim.replanning) --------------------------------------------------------
    @property
    def gliding(self) -> bool:
        """Not circling, not landing, and flying: a glider that can take a new route now."""
        return self.mode not in (Mode.THERMAL, Mode.LAND) and self.reading is not None

    def now(self) -> GliderNow:
        """Where the autopilot believes it is: GPS position and course, altimeter height."""
        r = self.reading
        return GliderNow(self.id, r.position, compass_deg(r.ground_velocity), r.height_m, r.wind)

    def points_ahead(self) -> set[str]:
        """The interest points ahead on the route (the current leg's end included)."""
        ips = {p.id for p in self.scenario.interest_points}
        return {leg.end_id for leg in self.legs[self.leg:] if leg.end_id in ips}

    def searching(self) -> tuple[str, float] | None:
        """(thermal, seconds) while circling a thermal not yet found: how long it has been looked for in vain."""
        circling = self.circling
        if circling is None or circling.visit.found:
            return None
        return circling.visit.id, self.reading.t - circling.visit.entry_t

    def climbed_thermals(self) -> set[str]:
        """The thermals this glider found and climbed (they are not planned again)."""
        return {v.id for v in self.visits if v.found}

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

    def follow(self, route: GliderRoute, known: Scenario, version: int) -> None:
        """Switch to a new route, which starts where the glider is, on its course (replan ``version``)."""
        self.plan_version = version
        self._take_route(route, known, ThermalField.of(known))
        if self.mode is Mode.CRUISE:
            self.modes.go(Mode.REJOIN)                          # a cold projection onto the new route

    def take_observations(self) -> list[Observation]:
        taken, self.observations = self.observations, []
        return taken

    def take_short_climbs(self) -> list[ThermalVisit]:
        taken, self.short_climbs = self.short_climbs, []
        return taken

    def timeout_s(self, margin_s: float) -> float:
        """Twice the cruise time, plus the longest circling at every thermal, plus a margin."""
        cruise = self.tracker.length / self.speed
        return 2.0 * cruise + len(self.thermal_ids) * self.params.thermal.max_time_s + margin_s
