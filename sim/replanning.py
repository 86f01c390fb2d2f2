"""Replanning in flight (ours: the thesis plans once, offline; ArduPilot soars one aircraft and has no team plan):
the team watches each glider against its plan and plans again, from where every glider is, on what it has learnt
about the air.

Triggers, each logged with its reason: a thermal left short of its planned gain (``weak``, ``not_found``,
``ceiling``); the predicted arrival height, from the glider's height now along the rest of its route, more than
``ARRIVAL_MARGIN_M`` below the reserve (checked every ``CHECK_EVERY_S``: the periodic check); and, with sharing, a
report from another glider that changed the thermal map (a dud, a thermal found more than ``MOVED_M`` from where
the map had it, lift met in cruise).

A replan is joint: VSP over every glider still gliding (not circling, not landed) from its current state (the
autopilot's: GPS position, GPS course, altimeter), in the wind the gliders measure, over the interest points nobody
has passed yet and no circling glider still has to visit, and the thermals the map believes in that no glider has
climbed yet (a thermal gives its gain once, as in the plan: VSP lets a thermal serve one glider); EPP from each
current position and course. Thermals a glider has found (or lift met) come first: the team is planned on those
alone, and on the forecast's unconfirmed thermals too only when no plan brings every glider home without them (a
forecast thermal may be a dud, 15 % of them in the forecast-errors sweep: a glider that needs none should not stake
its landing on one, even for another interest point). A glider whose new plan has no feasible route keeps the one it
has (and the event says so). A glider that cannot reach its goal above the reserve even alone, with no interest
point, is told so and sent to its best landing: the goal below the reserve if a route reaches it at all, else the
point of its plan nearest the goal that it can reach (it flies on along its plan); it is not replanned again, and
the others are planned without it.
Without sharing each glider replans alone, on its own observations, over the points no other glider is planned to
visit.

The thermal map (:class:`ThermalMap`): the forecast thermals, amended by observations. A thermal left
``not_found`` is dropped; one found is moved to where its EKF put it (the column's foot: the estimated centre less
the lean, wind x height / rise rate) with its strength scaled by estimated over forecast peak; lift met in cruise
(filtered netto above ``CRUISE_LIFT_MPS`` farther than ``KNOWN_RADIUS_M`` from any thermal known) becomes a new
thermal there. Observations age: after ``LIFETIME_S`` (Allen's thermals live 10-30 minutes) an amendment lapses
and the thermal is believed as forecast again (a lift report is forgotten).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Protocol

from planner import Glider, Plan, Scenario, Thermal, column_centre, column_foot, range_of_height

LIFETIME_S = 1200.0            # an observation is trusted this long
ARRIVAL_MARGIN_M = 10.0        # predicted arrival this far below the reserve triggers a replan
CHECK_EVERY_S = 30.0           # the periodic check of the predicted arrival
CRUISE_LIFT_MPS = 1.0          # filtered netto in cruise above this is lift worth reporting
KNOWN_RADIUS_M = 150.0         # lift met within this of a thermal the map knows is that thermal
MOVED_M = 30.0                 # a thermal found farther than this from where the map had it is news
START_CLEARANCE_M = 40.0       # waypoints this close to a replanning glider are left out of its replan
SHORT_REASONS = {"weak", "not_found", "ceiling"}
DOUBT_TIME_S = 45.0            # a teammate's vain search for this long halves the odds that a thermal is there
DOUBT_FRESH_S = 2.0            # a search report older than this is over (the searcher left, or found it)
BELIEVED = 0.5                 # a thermal believed less than this is not planned


@dataclass(frozen=True)
class Observation:
    """What one glider learnt of one thermal: found or not, and (found) its foot and strength in the thermal
    model's own units (w* for Allen, peak for Gaussian)."""

    thermal_id: str
    t: float
    glider: str
    found: bool
    at: tuple[float, float] | None = None
    strength_mps: float | None = None
    new: bool = False              # lift the map did not know (met in cruise)


@dataclass
class ThermalMap:
    """The thermals a glider (or the team, shared) believes in: the forecast, amended by observations."""

    forecast: tuple[Thermal, ...]
    observations: dict[str, Observation] = field(default_factory=dict)
    searches: dict[str, tuple[float, float]] = field(default_factory=dict)   # thermal -> (searched s, reported t)

    def searched(self, thermal_id: str, seconds: float, t: float) -> bool:
        """A teammate has searched this thermal for ``seconds`` without finding it (reported at ``t``); True when
        that makes the thermal no longer believed in (a replan for it is due)."""
        before = self.belief(thermal_id, t)
        self.searches[thermal_id] = (seconds, t)
        return before >= BELIEVED > self.belief(thermal_id, t)

    def belief(self, thermal_id: str, t: float) -> float:
        """The probability that the thermal is there: 1 once found (or met as lift), 0 once searched for in vain,
        else the forecast's ``exists_probability``, its odds halved for every DOUBT_TIME_S a teammate is now
        searching for it without success (Bayes, with a search that finds an existing thermal at a constant
        rate)."""
        seen = self._fresh(thermal_id, t)
        if seen is not None:
            return 1.0 if seen.found else 0.0
        forecast = next((th for th in self.forecast if th.id == thermal_id), None)
        prior = forecast.exists_probability if forecast is not None else 0.0
        seconds, reported = self.searches.get(thermal_id, (0.0, -math.inf))
        if t - reported > DOUBT_FRESH_S:
            return prior
        kept = 0.5 ** (seconds / DOUBT_TIME_S)
        return prior * kept / (prior * kept + 1.0 - prior) if prior < 1.0 else kept

    def observe(self, observation: Observation) -> bool:
        """Take an observation; True when it changes what the map believes enough to replan for: a thermal gone
        or back, new lift, or a thermal moved more than MOVED_M (a found thermal's new strength is kept, and used
        by the next replan, without triggering one)."""
        before = self.observations.get(observation.thermal_id)
        if before is None:
            forecast = next((t for t in self.forecast if t.id == observation.thermal_id), None)
            before = Observation(observation.thermal_id, -math.inf, "", True, forecast.at) if forecast else None
        self.observations[observation.thermal_id] = observation
        if before is None or before.found != observation.found:
            return True
        return observation.found and math.dist(before.at, observation.at) > MOVED_M

    def thermals(self, t: float, default_gain_m: float) -> tuple[Thermal, ...]:
        """The thermals believed in at time ``t``."""
        believed = []
        for thermal in self.forecast:
            seen = self._fresh(thermal.id, t)
            if seen is None:
                if self.belief(thermal.id, t) >= BELIEVED:
                    believed.append(thermal)
            elif seen.found:
                believed.append(replace(thermal, at=seen.at, strength_mps=seen.strength_mps))
        for seen in self.observations.values():
            if seen.new and seen.found and self._fresh(seen.thermal_id, t):
                believed.append(Thermal(seen.thermal_id, seen.at, 0.0, default_gain_m, "allen", seen.strength_mps,
                                        self.forecast[0].size_m if self.forecast else 1200.0,
                                        self.forecast[0].top_m if self.forecast else 1200.0))
        return tuple(believed)

    def confirmed(self, thermal_id: str, t: float) -> bool:
        """Has a glider found this thermal (or met this lift) within its lifetime?"""
        seen = self._fresh(thermal_id, t)
        return seen is not None and seen.found

    def _fresh(self, thermal_id: str, t: float) -> Observation | None:
        seen = self.observations.get(thermal_id)
        return seen if seen is not None and t - seen.t <= LIFETIME_S else None

    def knows_lift_near(self, at: complex, height_m: float, wind: complex, t: float, default_gain_m: float) -> bool:
        """Is lift felt at ``at``, ``height_m`` up, a thermal the map knows? Its column leans in the wind, so it is
        compared with each column's centre at that height, not with its foot."""
        return any(abs(column_centre(complex(*th.at), wind, height_m, th.rise_rate_mps) - at) < KNOWN_RADIUS_M
                   for th in self.thermals(t, default_gain_m))


@dataclass(frozen=True)
class GliderNow:
    """A glider as its autopilot knows it at the moment of a replan."""

    id: str
    position: complex
    course_deg: float              # compass
    height_m: float
    wind: complex                  # its wind estimate


def replan_scenario(scenario: Scenario, now: list[GliderNow], interest_points: set[str],
                    thermals: tuple[Thermal, ...]) -> Scenario:
    """The planning problem of a replan: the gliders from where they are, the interest points still to visit,
    the thermals believed in (without those too close to a glider to be a waypoint of its route), and the wind
    the gliders measure (their mean estimate) in place of the forecast's."""
    starts = [g.position for g in now]
    wind = sum((g.wind for g in now), 0j) / len(now)
    gliders = tuple(Glider(g.id, (g.position.real, g.position.imag), g.course_deg, scenario.glider(g.id).goal,
                           _energy(scenario, g.height_m), g.height_m, scenario.glider(g.id).goal_heading_deg)
                    for g in now)
    clear = (lambda at: all(abs(complex(*at) - s) >= START_CLEARANCE_M for s in starts))
    ips = tuple(p for p in scenario.interest_points if p.id in interest_points and clear(p.at))
    return replace(scenario, gliders=gliders, interest_points=ips, thermals=tuple(t for t in thermals if clear(t.at)),
                   actual=None, environment=replace(scenario.environment, wind_mps=(wind.real, wind.imag)))


def _energy(scenario: Scenario, height_m: float) -> float:
    """The range the thesis's bookkeeping gives a height (the physical model reads the height itself)."""
    reserve = scenario.planner.reserve_m
    return range_of_height(max(height_m, reserve), reserve, scenario.planner.glide_ratio)


class TeamMember(Protocol):
    """What the replanner needs of a glider in flight (``sim.flight.Pilot`` is one): whether it flies and can take
    a route now, what it observed and where it believes it is, what it has done and still holds, and the means to
    give it a new route and to log what was decided for it."""

    id: str
    flying: bool
    gliding: bool

    def take_observations(self) -> list[Observation]: ...

    def take_short_climbs(self) -> list: ...

    def now(self) -> GliderNow: ...

    def passed_points(self) -> set[str]: ...

    def remaining_points(self) -> set[str]: ...

    def climbed_thermals(self) -> set[str]: ...

    def remaining_sequence(self) -> tuple[str, ...]: ...

    def predicted_arrival_m(self) -> float | None: ...

    def goal_in_reach(self) -> bool: ...

    def searching(self) -> tuple[str, float] | None: ...

    def land_at_field(self, reason: str) -> str | None: ...

    def follow(self, route, known: Scenario, version: int, t: float) -> None: ...

    def event(self, event: dict) -> None: ...


@dataclass
class Replan:
    """One replan, as summary.json lists it (one entry per glider whose plan it changed)."""

    t_s: float
    trigger: str
    glider: str
    before: tuple[str, ...]
    after: tuple[str, ...]
    predicted_arrival_height_m: float | None
    latency_s: float
    version: int                   # plans/NNN.json
    landing: str | None = None     # set when no plan brings the glider home: where it is sent to land

    def as_dict(self) -> dict:
        return {"t_s": self.t_s, "trigger": self.trigger, "glider": self.glider, "before": list(self.before),
                "after": list(self.after), "predicted_arrival_height_m": self.predicted_arrival_height_m,
                "latency_s": self.latency_s, "plan": f"plans/{self.version:03d}.json", "landing": self.landing}


class Replanner:
    """Watches every pilot against its plan and replans on triggers (see the module docstring). ``poll`` runs
    between lockstep rounds; ``versions`` holds every plan flown (the first is the initial plan) and ``log``
    every replan."""

    def __init__(self, scenario: Scenario, plan, share: bool = True, solver: str = "auto"):
        from planner import planned_gain

        self.scenario, self.share, self.solver = scenario, share, solver
        shared = ThermalMap(scenario.thermals)
        self.maps = {g.id: shared if share else ThermalMap(scenario.thermals) for g in scenario.gliders}
        self.default_gain_m = max((planned_gain(scenario, t.id) for t in scenario.thermals), default=150.0)
        self.versions, self.log = [plan], []
        self.pending: dict[str, list[str]] = {}
        self.landing: set[str] = set()                  # gliders sent to land: no more replans
        self.homeward: set[str] = set()                 # gliders told to keep going home on final glide
        self._next_check = {g.id: CHECK_EVERY_S for g in scenario.gliders}

    def knows_lift_near(self, glider: str, at: complex, height_m: float, wind: complex, t: float) -> bool:
        return self.maps[glider].knows_lift_near(at, height_m, wind, t, self.default_gain_m)

    def poll(self, pilots: list[TeamMember], t: float) -> None:
        """Take what the pilots observed, collect the triggers, and replan if any fired for a gliding glider."""
        flying = [p for p in pilots if p.flying]
        for p in flying:
            for observation in p.take_observations():
                self._observe(p, observation, flying)
            for visit in p.take_short_climbs():
                self._trigger(p.id, f"thermal {visit.id} left {visit.reason} ({visit.achieved_gain_m:.0f} of "
                                    f"{visit.planned_gain_m:.0f} m)")
            self._watch_search(p, flying, t)
            if t >= self._next_check[p.id]:
                self._next_check[p.id] = t + CHECK_EVERY_S
                self._check_arrival(p, t)
        ready = [p for p in flying if p.gliding and self.pending.get(p.id)]
        if ready:
            self._replan(flying, ready, t)

    def _check_arrival(self, p: TeamMember, t: float) -> None:
        """A predicted arrival below the reserve replans, unless the goal is in final-glide reach above the
        ground: then the glider keeps going home (a replan would stake its landing on a thermal nobody has
        confirmed), and says so once."""
        arrival = p.predicted_arrival_m()
        if arrival is None or arrival >= self.scenario.planner.reserve_m - ARRIVAL_MARGIN_M:
            return
        if not p.goal_in_reach():
            self._trigger(p.id, f"predicted arrival {arrival:.0f} m, below the reserve")
        elif p.id not in self.homeward:
            self.homeward.add(p.id)
            p.event({"t": t, "type": "final_glide", "reason": f"predicted arrival {arrival:.0f} m, below the "
                     "reserve, with the goal in final-glide reach above the ground: going home"})

    def _watch_search(self, p: TeamMember, flying: list[TeamMember], t: float) -> None:
        """A search in vain lowers the thermal's belief (``ThermalMap.belief``); once it is no longer believed,
        the teammates planned to it replan."""
        search = p.searching()
        if search is None or not self.maps[p.id].searched(*search, t) or not self.share:
            return
        thermal, seconds = search
        for other in flying:
            if other is not p and thermal in other.remaining_sequence():
                self._trigger(other.id, f"report from {p.id}: {thermal} searched for {seconds:.0f} s in vain")

    def _observe(self, pilot: TeamMember, observation: Observation, flying: list[TeamMember]) -> None:
        changed = self.maps[pilot.id].observe(observation)
        if changed and self.share:
            what = ("not found" if not observation.found else "lift met" if observation.new else "found")
            for other in flying:
                if other is not pilot:
                    self._trigger(other.id, f"report from {pilot.id}: {observation.thermal_id} {what}")

    def _trigger(self, glider: str, reason: str) -> None:
        if glider not in self.landing:
            self.pending.setdefault(glider, []).append(reason)

    def _replan(self, flying: list[TeamMember], ready: list[TeamMember], t: float) -> None:
        """Joint (sharing: every gliding glider, the shared map) or alone (each triggered glider, its own map)."""
        if self.share:
            gliding = [p for p in flying if p.gliding and p.id not in self.landing]
            self._plan_for(gliding, [p for p in flying if p not in gliding], t, self.maps[gliding[0].id])
        else:
            for p in ready:
                self._plan_for([p], [q for q in flying if q is not p], t, self.maps[p.id])

    def _plan_for(self, pilots: list[TeamMember], others: list[TeamMember], t: float, thermal_map: ThermalMap) -> None:
        """Plan ``pilots`` jointly; when no joint plan exists, each glider that cannot reach its goal even alone,
        with no interest point, is given its best landing (:meth:`_land`) and the rest are planned again."""
        climbed = set().union(*(q.climbed_thermals() for q in pilots + others))
        thermals = tuple(th for th in thermal_map.thermals(t, self.default_gain_m) if th.id not in climbed)
        trigger = "; ".join(dict.fromkeys(r for p in pilots for r in self.pending.pop(p.id, [])))
        confirmed = tuple(th for th in thermals if thermal_map.confirmed(th.id, t))
        attempt = self._solve_confirmed_first(_states(pilots), self._open_points(pilots, others), thermals, confirmed)
        if attempt.plan is None:
            hopeless = pilots if len(pilots) == 1 else [p for p in pilots
                                                         if not self._solve([p.now()], set(), thermals).plan]
            for p in hopeless:
                self._land(p, thermals, confirmed, t, trigger, attempt.why)
            pilots = [p for p in pilots if p not in hopeless]
            if hopeless and pilots:
                attempt = self._solve(_states(pilots), self._open_points(pilots, others + hopeless), thermals)
        if attempt.plan is None:
            for p in pilots:
                p.event({"t": t, "type": "replan_failed", "trigger": trigger, "detail": attempt.why[:300]})
            return
        self._adopt(attempt, pilots, t, trigger)

    def _solve_confirmed_first(self, states: list[GliderNow], points: set[str], thermals: tuple[Thermal, ...],
                               confirmed: tuple[Thermal, ...]) -> Attempt:
        """The plan on the confirmed thermals alone if it brings every glider home, else on all believed in (the
        latency reported is both calls')."""
        if len(confirmed) == len(thermals):
            return self._solve(states, points, thermals)
        safe = self._solve(states, points, tuple(confirmed))
        if safe.plan is not None:
            return safe
        attempt = self._solve(states, points, thermals)
        return replace(attempt, latency_s=attempt.latency_s + safe.latency_s)

    def _open_points(self, pilots: list[TeamMember], others: list[TeamMember]) -> set[str]:
        """The interest points nobody has passed and no other glider still holds on its route."""
        passed = set().union(*(p.passed_points() for p in pilots + others))
        held = set().union(*(q.remaining_points() for q in others))
        return {ip.id for ip in self.scenario.interest_points} - passed - held

    def _solve(self, states: list[GliderNow], points: set[str], thermals: tuple[Thermal, ...],
               scenario: Scenario | None = None) -> Attempt:
        import time

        import planner
        from planner import InfeasibleScenario, require_flyable

        problem = replan_scenario(scenario or self.scenario, states, points, thermals)
        started = time.perf_counter()
        try:
            plan = planner.plan(problem, self.solver)
            require_flyable(plan)              # only a route certified within its limits is flown
            why = ""
        except InfeasibleScenario as exc:
            plan, why = None, str(exc)
        return Attempt(plan, problem, why, time.perf_counter() - started)

    def _land(self, pilot: TeamMember, thermals: tuple[Thermal, ...], confirmed: tuple[Thermal, ...], t: float,
              trigger: str, why: str) -> None:
        """Tell a glider no plan brings it home above the reserve, and send it to its best landing, safest first:
        the goal below the reserve on the thermals found (a route that reaches it above the ground); a landing
        field in reach; the goal below the reserve through thermals nobody has confirmed; else the point of its plan
        nearest the goal that it can reach (it flies on along the plan, its interest points with it). It is not
        replanned again."""
        pilot.event({"t": t, "type": "replan_failed", "trigger": trigger, "detail": why[:300]})
        self.landing.add(pilot.id)
        no_reserve = replace(self.scenario, planner=replace(self.scenario.planner, reserve_m=0.0))
        attempt = self._solve([pilot.now()], set(), confirmed, no_reserve)
        field = None if attempt.plan is not None else pilot.land_at_field("no plan brings it home")
        if attempt.plan is None and field is None and len(confirmed) < len(thermals):
            attempt = self._solve([pilot.now()], set(), thermals, no_reserve)
        landing = ("the goal, below the reserve" if attempt.plan is not None else f"field {field}" if field
                   else "along its plan, short of the goal")
        pilot.event({"t": t, "type": "landing", "landing": landing, "detail": why[:300]})
        if attempt.plan is not None:
            self._adopt(attempt, [pilot], t, trigger, landing)

    def _adopt(self, attempt: Attempt, pilots: list[TeamMember], t: float, trigger: str, landing: str | None = None) -> None:
        """Fly the new plan: a plan version, and a log entry and an event per glider."""
        self.versions.append(attempt.plan)
        version = len(self.versions) - 1
        for p in pilots:
            route = attempt.plan.route(p.id)
            before = p.remaining_sequence()
            p.follow(route, attempt.problem, version, t)
            arrival = route.prediction.arrival_height_m if route.prediction is not None else None
            entry = Replan(t, trigger, p.id, before, attempt.plan.visits.glider(p.id).sequence, arrival,
                           attempt.latency_s, version, landing)
            self.log.append(entry)
            p.event({"t": t, "type": "replanned", "trigger": trigger, "before": " ".join(before),
                     "after": " ".join(entry.after), "latency_s": attempt.latency_s, "landing": landing})


@dataclass(frozen=True)
class Attempt:
    """One call of the planner in a replan: the plan (None: infeasible, ``why``), its problem and its time."""

    plan: Plan | None
    problem: Scenario
    why: str
    latency_s: float


def _states(pilots: list[TeamMember]) -> list[GliderNow]:
    return [p.now() for p in pilots]


def observation_of(glider: str, visit, forecast, wind: complex) -> Observation:
    """What a thermal visit taught: not there, or its foot (the estimated centre less the column's lean at the
    exit height) and its strength (the forecast's, scaled by estimated over forecast peak)."""
    if not visit.found or visit.estimate is None:
        return Observation(visit.id, visit.exit_t, glider, False)
    foot = column_foot(visit.estimate.centre, wind, visit.exit_height_m, forecast.rise_rate_mps)
    scale = visit.estimate.strength_mps / max(forecast.strength_mps, 0.1)
    return Observation(visit.id, visit.exit_t, glider, True, (foot.real, foot.imag),
                       forecast.rise_rate_mps * scale)


def lift_report(glider: str, count: int, t: float, at: complex, height_m: float, peak_netto_mps: float,
                wind: complex, known: Scenario) -> Observation:
    """Lift met in cruise, as a new thermal of Allen's model: its foot below where the netto peaked (less the
    lean), w* such that Allen's peak at that height is the netto felt (an underestimate off the core), its top
    the forecast thermals' (or Allen's mid-range 1200 m)."""
    from planner import allen_profile

    top = known.thermals[0].size_m if known.thermals else 1200.0
    per_w_star = float(allen_profile(0.0, height_m, 1.0, top)[0])
    w_star = peak_netto_mps / per_w_star if per_w_star > 0 else peak_netto_mps
    foot = column_foot(at, wind, height_m, w_star)
    return Observation(f"lift-{glider}-{count}", t, glider, True, (foot.real, foot.imag), w_star, new=True)
