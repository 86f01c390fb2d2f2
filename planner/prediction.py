"""The physical energy model (``energy_model = "physical"``, the default): the height of each glider along its
plan, predicted from what the scenario says about the air — its wind and thermal field (``planner.air``, the
same model the flight flies through) — and from the aircraft's measured polar (``planner.glide``).

* Cruise: each leg is flown at one airspeed V (its speed to fly in its wind, or the scenario's fixed cruise
  speed). Along the path, the ground speed comes from the wind triangle, the bank from the ground curvature at
  the ground speed (tan phi = Vg^2 kappa / g), the sink from the polar at (V, phi), and the air's updraft at the
  glider's position and height is integrated in: dh/dt = updraft - sink, dt = ds / Vg.
* Thermals: the glider circles at the autopilot's circling bank and the planned cruise speed around the
  thermal's centre, on the radius ``flight_mechanics.thermalling_radius`` gives (the circling bank's, widened
  in wind so that airspeed + wind turns within the centring bank limit); the achievable climb at a height is
  the field's updraft on that radius minus the circling sink. The climb goes on
  from the entry height until the planned gain, the ceiling (the thermal's top or ``[planner] ceiling_m``) or a
  height where it falls below ``min_climb_mps``; no gain at all where it is already below that at entry.
  Circling time is gain / climb, integrated over height; the climb drifts with the wind, so it ends over the
  thermal's drifted centre at the exit height, where the next leg starts. The glider leaves on the next leg's
  course, which it passes once a circle, so a planned gain is one of the heights at those passes: the one
  nearest the gain wanted, under the cap (``_at_pass``; the circle turns at a steady rate after a capture turn
  of CAPTURE_TURN_DEG). Without it a prediction is off by up to a third of a circle's climb.
* The glider has arrived when within ``ARRIVAL_RADIUS_M`` of its goal (where the flight stops), and its
  predicted arrival height is the height there.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.air import ThermalField
from planner.aircraft import centring_bank_deg, circling_bank_deg, load_polar
from planner.energy import PlanEnergyModel, planned_gain, start_height_m
from planner.flight_mechanics import G, kappa_max, thermalling_radius
from planner.glide import GlidePolar
from planner.ph.quintic import PHQuintic
from planner.routes import GliderRoute, LegPrediction, RoutePrediction, ThermalPrediction
from planner.scenario import Glider, Scenario, Thermal

ARRIVAL_RADIUS_M = 30.0          # a glider has reached its goal within this distance of it
SAMPLE_SPACING_M = 10.0          # along a leg, the model is integrated over pieces about this long
CLIMB_STEP_M = 2.0               # and a climb over height steps of this size
#: the circle's capture at a thermal turns the glider this much beyond its steady turn rate (measured on the
#: section 3.5 and demo flights: 57-64 deg); it places the passes of the next leg's course in time
CAPTURE_TURN_DEG = 60.0
#: a route's thermal waypoint farther than this from the column at the height the route meets it gets no climb
MISPLACED_M = 50.0


@dataclass(frozen=True)
class Track:
    """Pieces of a path: midpoints (complex), unit tangents, curvatures and lengths (arrays)."""

    points: np.ndarray
    tangents: np.ndarray
    curvatures: np.ndarray
    lengths: np.ndarray

    @classmethod
    def straight(cls, a: complex, b: complex) -> "Track":
        length = abs(b - a)
        n = max(1, int(math.ceil(length / SAMPLE_SPACING_M)))
        u = (np.arange(n) + 0.5) / n
        tangent = (b - a) / length if length > 0 else 1.0 + 0j
        return cls(a + (b - a) * u, np.full(n, tangent), np.zeros(n), np.full(n, length / n))

    @classmethod
    def of_curve(cls, curve: PHQuintic) -> "Track":
        n = max(1, int(math.ceil(curve.arc_length() / SAMPLE_SPACING_M)))
        t = np.linspace(0.0, 1.0, n + 1)
        middle = 0.5 * (t[1:] + t[:-1])
        return cls(curve.point(middle), curve.tangent(middle), curve.curvature(middle),
                   np.diff(curve.arc_length_at(t)))


class Forecast:
    """The physical model of one scenario: its forecast air and its aircraft."""

    def __init__(self, scenario: Scenario, air: ThermalField | None = None):
        self.scenario, self.settings = scenario, scenario.planner
        self.air = air if air is not None else ThermalField.of(scenario)
        self.wind = self.air.wind_xy
        self.polar = GlidePolar(load_polar(scenario.aircraft))
        self.circling_speed = self.settings.cruise_speed_mps
        bank = circling_bank_deg(scenario.aircraft)
        max_bank = centring_bank_deg(scenario.aircraft)
        self.circling_radius = thermalling_radius(self.circling_speed, abs(self.wind), bank, max_bank)  # as flown
        self.circling_sink = float(self.polar.sink(self.circling_speed, math.radians(bank)))
        self.thermals = {t.id: t for t in scenario.thermals}

    # --- cruise ----------------------------------------------------------------------------------------
    def airspeed(self, a: complex, b: complex) -> float:
        """The airspeed of a leg from a to b: its speed to fly in the wind along the chord, or the fixed one."""
        if not self.settings.speed_to_fly or a == b:
            return self.settings.cruise_speed_mps
        chord = (b - a) / abs(b - a)
        relative = self.wind * chord.conjugate()
        return self.polar.speed_to_fly(relative.real, relative.imag)

    def kappa_max(self, airspeed_mps: float) -> float:
        """The curvature bound of a leg: the bank limit at the largest ground speed it can have, V + |wind|."""
        return kappa_max(self.settings.bank_limit_deg, airspeed_mps + abs(self.wind))

    def straight_loss(self, a: complex, b: complex, height: float) -> float:
        """Height lost on the straight glide a -> b from this height at its airspeed, the lift and sink met
        included (inf when the wind allows no progress along it)."""
        if a == b:
            return 0.0
        _, leg = self.fly(Track.straight(a, b), height, self.airspeed(a, b))
        return leg.height_loss_m if math.isfinite(leg.end_height_m) else math.inf

    def loss_per_metre(self, a: complex, b: complex, airspeed: float) -> float:
        """Straight-glide height loss per metre of ground along a -> b in the wind (no updraft): sink / Vg."""
        ground = _ground_speed(airspeed, self.wind, (b - a) / abs(b - a)) if a != b else airspeed
        return float(self.polar.sink(airspeed, 0.0)) / ground if ground > 0 else math.inf

    def fly(self, track: Track, start_height: float, airspeed: float) -> tuple[np.ndarray, LegPrediction]:
        """Heights at the ends of the track's pieces, and the leg's prediction (height -inf when the wind
        stops all progress along the track)."""
        along = (self.wind * np.conj(track.tangents)).real
        across = (self.wind * np.conj(track.tangents)).imag
        ground = along + np.sqrt(np.maximum(airspeed ** 2 - across ** 2, 0.0))
        if np.any(ground <= 0.1) or np.any(np.abs(across) >= airspeed):
            return np.full(len(track.lengths), -np.inf), LegPrediction(airspeed, math.inf, start_height, -math.inf,
                                                                       -math.inf, 0.0)
        bank = np.arctan(ground ** 2 * np.abs(track.curvatures) / G)
        sink = self.polar.sink(airspeed, bank)
        dt = track.lengths / ground
        heights = start_height - np.cumsum(sink * dt)
        for _ in range(2):                    # the updraft depends on the height it is met at
            before = np.concatenate([[start_height], heights[:-1]])
            updraft = self.air.updraft(track.points.real, track.points.imag, np.maximum(before, 0.0))
            heights = start_height - np.cumsum((sink - updraft) * dt)
        lift = float(np.sum(updraft * dt))
        return heights, LegPrediction(float(airspeed), float(dt.sum()), float(start_height), float(heights[-1]),
                                      float(min(heights.min(), start_height)), lift)

    # --- thermals --------------------------------------------------------------------------------------
    def climb_rate(self, thermal: Thermal, heights) -> np.ndarray:
        """Achievable climb at these heights: the updraft on the circling radius around the drifted centre,
        less the circling sink."""
        heights = np.atleast_1d(np.asarray(heights, dtype=float))
        centre = self.air.centre(thermal.id, heights)
        return self.air.updraft(centre[:, 0] + self.circling_radius, centre[:, 1], heights) - self.circling_sink

    def climb(self, thermal_id: str, entry_height: float) -> ThermalPrediction:
        t = self.thermals[thermal_id]
        target = min(entry_height + planned_gain(self.scenario, thermal_id), self._top(t))
        steps = max(0, int(math.ceil((target - entry_height) / CLIMB_STEP_M)))
        edges = np.linspace(entry_height, target, steps + 1) if steps else np.array([entry_height])
        rates = self.climb_rate(t, 0.5 * (edges[1:] + edges[:-1])) if steps else np.zeros(0)
        weak = np.flatnonzero(rates < self.settings.min_climb_mps)
        usable = int(weak[0]) if len(weak) else steps
        gain = float(edges[usable] - entry_height)
        time = float(np.sum(np.diff(edges)[:usable] / rates[:usable])) if usable else 0.0
        return self._ended(thermal_id, entry_height, gain / time if time > 0 else 0.0, gain, time)

    def _top(self, thermal: Thermal) -> float:
        """No climb above this: the thermal's own top, or the planner's ceiling if lower."""
        return min(thermal.top_m, self.settings.ceiling_m)

    def _ended(self, thermal_id: str, entry_height: float, climb_mps: float, gain: float,
               time: float) -> ThermalPrediction:
        """A climb of ``gain`` from ``entry_height``, ending over the drifted centre at its exit height."""
        centre = self.air.centre(thermal_id, entry_height + gain)
        return ThermalPrediction(thermal_id, entry_height, climb_mps, gain, time, (float(centre[0]), float(centre[1])))

    def _climb_at(self, thermal_id: str, height: float, waypoint: complex) -> ThermalPrediction:
        """The climb of a route that reaches the thermal at ``waypoint``: none when its column is farther than
        MISPLACED_M from there at the height it is met (a route planned for another height, in wind: the glider
        would look for the lift where it is not)."""
        if abs(self.centre(thermal_id, height) - waypoint) > MISPLACED_M:
            return self._ended(thermal_id, height, 0.0, 0.0, 0.0)
        return self.climb(thermal_id, height)

    def _at_pass(self, climb: ThermalPrediction, entry: complex, exit: complex) -> ThermalPrediction:
        """The climb ended where the flight leaves it: at the pass of the exit course (``exit``, a tangent)
        nearest the planned gain, one pass earlier where that would climb past the thermal's top or the ceiling.
        A climb cut short by weak lift is left as it is (the flight leaves it as weak, wherever it is)."""
        room = self._top(self.thermals[climb.id]) - climb.entry_height_m
        if climb.time_s <= 0.0 or climb.gain_m < min(planned_gain(self.scenario, climb.id), room) - CLIMB_STEP_M:
            return climb
        lap = 2.0 * math.pi * self.circling_radius / self.circling_speed
        turn = (math.atan2((exit / entry).imag, (exit / entry).real) - math.radians(CAPTURE_TURN_DEG)) % (2.0 * math.pi)
        first = turn / (2.0 * math.pi) * lap                       # counter-clockwise circles: the turn is a left one
        time = first + lap * max(round((climb.time_s - first) / lap), 0)
        if climb.climb_mps * time > room:
            if time <= lap:
                return climb                     # even the first pass is past the top: the flight leaves there
            time -= lap
        return self._ended(climb.id, climb.entry_height_m, climb.climb_mps, climb.climb_mps * time, time)

    def centre(self, thermal_id: str, height: float) -> complex:
        return self.air.centre_at(thermal_id, height)

    # --- a whole route ---------------------------------------------------------------------------------
    def predict(self, route: GliderRoute, glider: Glider) -> RoutePrediction:
        """The heights along a glider's PH route, leg by leg and thermal by thermal."""
        height = start_height_m(self.scenario, glider)
        legs, thermals, time = [], [], 0.0
        goal = complex(*glider.goal)
        arrival, lowest = math.nan, height
        s_parts, h_parts, s0 = [np.zeros(1)], [np.array([height])], 0.0
        for k, leg in enumerate(route.legs):
            track = Track.of_curve(leg.curve)
            airspeed = leg.airspeed_mps or self.airspeed(leg.curve.p0, complex(leg.curve.control_points()[-1]))
            heights, prediction = self.fly(track, height, airspeed)
            legs.append(prediction)
            lowest, time, height = min(lowest, prediction.lowest_height_m), time + prediction.time_s, float(heights[-1])
            s_parts.append(s0 + np.cumsum(track.lengths))
            h_parts.append(heights)
            s0 += float(track.lengths.sum())
            if k == len(route.legs) - 1:
                arrival = _height_on_arrival(track, heights, prediction.start_height_m, goal)
            if leg.end_id in self.thermals:
                climb = self._climb_at(leg.end_id, height, complex(leg.curve.control_points()[-1]))
                if k + 1 < len(route.legs):
                    leaving = complex(route.legs[k + 1].curve.tangent(np.zeros(1))[0])
                    climb = self._at_pass(climb, complex(track.tangents[-1]), leaving)
                thermals.append(climb)
                height, time = climb.exit_height_m, time + climb.time_s
                s_parts.append(np.array([s0]))
                h_parts.append(np.array([height]))
        return RoutePrediction(start_height_m(self.scenario, glider), tuple(legs), tuple(thermals), arrival,
                               min(lowest, arrival), time, (np.concatenate(s_parts), np.concatenate(h_parts)))


def _ground_speed(airspeed: float, wind: complex, tangent: complex) -> float:
    relative = wind * tangent.conjugate()
    if abs(relative.imag) >= airspeed:
        return -math.inf
    return relative.real + math.sqrt(airspeed ** 2 - relative.imag ** 2)


def _height_on_arrival(track: Track, heights: np.ndarray, start_height: float, goal: complex) -> float:
    """The height at the first piece end within ARRIVAL_RADIUS_M of the goal (the leg's end if none is)."""
    ends = track.points + 0.5 * track.lengths * track.tangents
    inside = np.flatnonzero(np.abs(ends - goal) <= ARRIVAL_RADIUS_M)
    return float(heights[inside[0]] if len(inside) else heights[-1]) if len(heights) else start_height


def height_profile(scenario: Scenario, route: GliderRoute) -> tuple[np.ndarray, np.ndarray]:
    """(s, predicted height) along a route under the plan's own energy model: the physical model's profile, or
    the thesis's straight glide at the planned glide ratio with each planned gain credited at its thermal."""
    glider = scenario.glider(route.id)
    if scenario.planner.energy_model == "physical":
        prediction = route.prediction if route.prediction is not None and route.prediction.profile is not None \
            else Forecast(scenario).predict(route, glider)
        return prediction.profile
    model = PlanEnergyModel(scenario, route)
    s = np.concatenate([[0.0], np.cumsum([leg.arc_length_m for leg in route.legs])])
    s = np.unique(np.concatenate([np.linspace(0.0, s[-1], 400), s, np.array(model.gain_at) + 1e-6]))
    return s, start_height_m(scenario, glider) - np.array([model.predicted_loss_at(x) for x in s])


def predicted_arrival_height(scenario: Scenario, route: GliderRoute) -> float:
    """The plan's predicted height on arrival: the physical model's, or start less the thesis's predicted loss."""
    if route.prediction is not None:
        return route.prediction.arrival_height_m
    return start_height_m(scenario, scenario.glider(route.id)) - PlanEnergyModel(scenario, route).predicted_loss
