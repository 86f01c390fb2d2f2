"""The typed plan — what the planner hands to the simulator and the application — and ``plan.json``, its
serialisation (``FORMAT_VERSION``), read back into the same types.

A :class:`Plan` holds the visits (VSP: which glider visits which waypoints, in what order, at what cost) and,
unless planned with ``--vsp-only``, the routes (EPP: one PH chain per glider). Each leg stores its control points
(for people and plots) and its preimage coefficients (p0, w0, w1, w2), from which the curve is read back exactly.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from planner.ph.quintic import PHQuintic
from planner.prediction import LegPrediction, RoutePrediction, ThermalPrediction
from planner.routes import GliderRoute, Leg, RoutePlan, Violation
from planner.scenario import Scenario, ScenarioError

FORMAT_VERSION = 1


@dataclass(frozen=True)
class GliderVisits:
    """One glider's visitation sequence: waypoint ids after the start, ending with ``goal``; cost and energies
    in metres of range (``margin_m``: range left at the goal)."""

    id: str
    sequence: tuple[str, ...]
    cost_m: float
    energy_m: float
    thermal_energy_m: float

    @property
    def margin_m(self) -> float:
        return self.energy_m + self.thermal_energy_m - self.cost_m

    @property
    def waypoints(self) -> tuple[str, ...]:
        return self.sequence[:-1]


@dataclass(frozen=True)
class Visits:
    """The VSP answer; costs and energies are metres of ``unit``: "range" under the thesis's bookkeeping
    (distance against height x glide ratio), "height" under the physical model."""

    gliders: tuple[GliderVisits, ...]
    unvisited: tuple[str, ...]
    total_cost_m: float
    stats: dict = field(default_factory=dict)
    unit: str = "range"
    total_score: float = 0.0            # score of the interest points visited (each 1 unless the scenario says)
    unvisited_score: float = 0.0

    def glider(self, glider_id: str) -> GliderVisits:
        return next(g for g in self.gliders if g.id == glider_id)


@dataclass(frozen=True)
class Fallback:
    """The best safe landing from one waypoint: ``id`` is "goal" or a landing field's, ``margin_m`` the height
    above the reserve a final glide arrives there with (negative: no safe landing in reach with the reserve)."""

    id: str
    margin_m: float

    @property
    def in_reach(self) -> bool:
        return self.margin_m >= 0.0


@dataclass(frozen=True)
class GliderRisk:
    """One glider's risk: its goal probability, and its fallback at the start and on arriving at each leg's end
    (None where no landing can be reached at any height: the wind beats the glider towards every one)."""

    id: str
    goal_probability: float
    fallbacks: tuple[Fallback | None, ...]


@dataclass(frozen=True)
class PlanRisk:
    """The plan's risk: how it was planned (``mode``, ``min_goal_probability``), each glider's assessment, and
    the gliders for which no plan reached ``min_goal_probability`` (their plan is the one of highest goal
    probability found)."""

    mode: str
    min_goal_probability: float | None
    gliders: tuple[GliderRisk, ...]
    unmet: tuple[str, ...] = ()

    def glider(self, glider_id: str) -> GliderRisk:
        return next(g for g in self.gliders if g.id == glider_id)


@dataclass(frozen=True)
class Plan:
    scenario: str
    solver: str
    visits: Visits
    routes: RoutePlan | None = None
    risk: PlanRisk | None = None        # with routes: goal probabilities and fallbacks (planner.risk)

    def route(self, glider_id: str) -> GliderRoute:
        return self.routes.glider(glider_id)


# --- writing -------------------------------------------------------------------------------------------
def finite_or_null(value):
    """Strict JSON has no infinity: an unbounded value (a cusp's curvature, say) is written as null."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_null(v) for v in value]
    return value


def _xy(z: complex) -> list[float]:
    return [z.real, z.imag]


def _fallback_entry(fallback: Fallback | None) -> dict | None:
    return None if fallback is None else {"id": fallback.id, "margin_m": fallback.margin_m}


def _leg_entry(leg: Leg, predicted: LegPrediction | None) -> dict:
    curve = leg.curve
    entry = {
        "from": leg.start_id, "to": leg.end_id,
        "control_points": [_xy(p) for p in curve.control_points()],
        "preimage": {"p0": _xy(curve.p0), "w": [_xy(curve.w0), _xy(curve.w1), _xy(curve.w2)]},
        "arc_length_m": leg.arc_length_m,
        "max_curvature": leg.max_curvature,
        "straight_line_m": leg.straight_line_m,
        "feasible": leg.feasible,
        "violations": [{"constraint": v.constraint, "value": v.value, "limit": v.limit} for v in leg.violations],
        "airspeed_mps": leg.airspeed_mps,
    }
    if predicted is not None:
        entry |= {"predicted_height_loss_m": predicted.height_loss_m, "time_s": predicted.time_s,
                  "predicted_start_height_m": predicted.start_height_m, "predicted_end_height_m": predicted.end_height_m,
                  "predicted_lowest_height_m": predicted.lowest_height_m, "predicted_lift_m": predicted.lift_m}
    return entry


def _route_entry(route: GliderRoute, risk: GliderRisk | None) -> dict:
    prediction = route.prediction
    legs = prediction.legs if prediction is not None else (None,) * len(route.legs)
    entry = {"id": route.id, "arc_length_m": route.arc_length_m, "straight_line_m": route.straight_line_m,
             "feasible": route.feasible, "energy_feasible": route.energy_feasible, "margin_m": route.margin_m,
             "iterations": route.iterations, "message": route.message,
             "legs": [_leg_entry(leg, p) for leg, p in zip(route.legs, legs)]}
    if risk is not None:          # the fallback at the start, and at each leg's end on arriving there
        entry |= {"goal_probability": risk.goal_probability, "start_fallback": _fallback_entry(risk.fallbacks[0])}
        for leg, fallback in zip(entry["legs"], risk.fallbacks[1:]):
            leg["fallback"] = _fallback_entry(fallback)
    if prediction is not None:
        entry |= {"predicted_start_height_m": prediction.start_height_m,
                  "predicted_arrival_height_m": prediction.arrival_height_m,
                  "predicted_lowest_height_m": prediction.lowest_height_m, "predicted_time_s": prediction.time_s,
                  "thermals": [{"id": t.id, "entry_height_m": t.entry_height_m, "predicted_climb_mps": t.climb_mps,
                                "predicted_gain_m": t.gain_m, "predicted_time_s": t.time_s, "exit_at": list(t.exit_at)}
                               for t in prediction.thermals]}
    return entry


def plan_to_dict(plan: Plan) -> dict:
    """The plan.json document of a plan."""
    visits = plan.visits
    document = {"format_version": FORMAT_VERSION, "scenario": plan.scenario, "solver": plan.solver, "vsp": {
        "gliders": [{"id": g.id, "sequence": list(g.sequence), "cost_m": g.cost_m, "energy_m": g.energy_m,
                     "thermal_energy_m": g.thermal_energy_m, "margin_m": g.margin_m} for g in visits.gliders],
        "unvisited": list(visits.unvisited), "total_score": visits.total_score,
        "unvisited_score": visits.unvisited_score, "total_cost_m": visits.total_cost_m, "cost_unit": visits.unit,
        "stats": dict(visits.stats)}}
    if plan.routes is not None:
        routes = plan.routes
        risk = plan.risk
        document["epp"] = {"gliders": [_route_entry(g, risk.glider(g.id) if risk else None) for g in routes.gliders],
                           "kappa_max": routes.kappa_max, "feasible": routes.feasible,
                           "energy_model": routes.energy_model,
                           "stats": {"time_s": routes.time_s, "iterations": routes.iterations}}
    if plan.risk is not None:
        document["risk"] = {"mode": plan.risk.mode, "min_goal_probability": plan.risk.min_goal_probability,
                            "met": not plan.risk.unmet, "unmet": list(plan.risk.unmet)}
    return document


def plan_json(plan: Plan, scenario_digest: str | None = None) -> str:
    document = plan_to_dict(plan) | ({"scenario_digest": scenario_digest} if scenario_digest else {})
    return json.dumps(finite_or_null(document), indent=2, allow_nan=False) + "\n"


def write_plan(plan: Plan, path: str | Path, scenario_digest: str | None = None) -> Path:
    """Write plan.json through a temporary file and a rename (a kill or a full disk never leaves half a plan);
    an OSError names the path. ``scenario_digest``, when given, records which scenario (as read) the plan is
    for, so that ``soar fly`` can tell a plan it may reuse."""
    import os

    path = Path(path)
    text = plan_json(plan, scenario_digest)
    tmp = path.with_name(f".partial-{path.name}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.is_char_device():               # -o /dev/null, /dev/full: write there directly
            path.write_text(text, encoding="utf-8")
            return path
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        if tmp.parent.is_dir():
            tmp.unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None
    return path


# --- reading -------------------------------------------------------------------------------------------
class _Reader:
    """Typed reads from the plan document, each failure a ScenarioError naming the file and the field."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, where: str, value, reason: str):
        raise ScenarioError(self.path, where, value, reason)

    def get(self, data, key: str, where: str, kind):
        if not isinstance(data, dict) or key not in data:
            self.fail(f"{where}.{key}" if where else key, None, "missing")
        value = data[key]
        if kind is float:
            if value is None:
                return math.inf
            if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
                self.fail(f"{where}.{key}", value, "must be a number")
            if math.isinf(value):     # the writer writes every non-finite number as null: 1e400 is damage
                self.fail(f"{where}.{key}", value, "must be finite (too large for a float)")
            return float(value)
        if not isinstance(value, kind):
            self.fail(f"{where}.{key}", value, f"must be a {kind.__name__}")
        return value

    def point(self, value, where: str) -> complex:
        if (not isinstance(value, list) or len(value) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                           for v in value)):
            self.fail(where, value, "must be [x, y], finite")
        return complex(value[0], value[1])


def _read_leg(r: _Reader, data: dict, where: str) -> Leg:
    preimage = data.get("preimage")
    if preimage is not None:
        w = r.get(preimage, "w", f"{where}.preimage", list)
        if len(w) != 3:
            r.fail(f"{where}.preimage.w", w, "must hold three complex coefficients")
        curve = PHQuintic(r.point(r.get(preimage, "p0", f"{where}.preimage", list), f"{where}.preimage.p0"),
                          *(r.point(c, f"{where}.preimage.w[{k}]") for k, c in enumerate(w)))
        if "control_points" in data:
            _check_control_points(r, data["control_points"], curve, where)
    else:
        points = r.get(data, "control_points", where, list)
        if len(points) != 6:
            r.fail(f"{where}.control_points", len(points), "must hold six points")
        curve = PHQuintic.from_control_points([r.point(p, f"{where}.control_points[{k}]")
                                               for k, p in enumerate(points)])
    violations = tuple(Violation(r.get(v, "constraint", f"{where}.violations", str),
                                 r.get(v, "value", f"{where}.violations", float),
                                 r.get(v, "limit", f"{where}.violations", float))
                       for v in r.get(data, "violations", where, list))
    airspeed = data.get("airspeed_mps")
    return Leg(r.get(data, "from", where, str), r.get(data, "to", where, str), curve,
               r.get(data, "straight_line_m", where, float), r.get(data, "max_curvature", where, float), violations,
               None if airspeed is None else r.get(data, "airspeed_mps", where, float))


#: How far a written control point may be from the one its preimage gives (both are written from one curve, to
#: the last digit; more is an edit of one copy and not the other).
CONTROL_POINT_TOLERANCE_M = 1e-6


def _check_control_points(r: _Reader, points, curve: PHQuintic, where: str) -> None:
    """The control points a plan carries for people and plots are the preimage's: a plan whose two copies of a
    curve disagree was edited in one place, and flying the preimage would silently ignore the edit."""
    if not isinstance(points, list) or len(points) != 6:
        r.fail(f"{where}.control_points", points, "must hold six points")
    for k, (written, exact) in enumerate(zip(points, curve.control_points())):
        point = r.point(written, f"{where}.control_points[{k}]")
        if abs(point - exact) > CONTROL_POINT_TOLERANCE_M * max(1.0, abs(exact)):
            r.fail(f"{where}.control_points[{k}]", written, f"disagrees with the preimage, which gives "
                                                          f"[{exact.real:.6g}, {exact.imag:.6g}] (edit both or drop "
                                                          "the preimage)")


def _read_prediction(r: _Reader, data: dict, where: str) -> RoutePrediction | None:
    if "predicted_arrival_height_m" not in data:
        return None
    legs = []
    for k, leg in enumerate(data["legs"]):
        at = f"{where}.legs[{k}]"
        legs.append(LegPrediction(r.get(leg, "airspeed_mps", at, float), r.get(leg, "time_s", at, float),
                                  r.get(leg, "predicted_start_height_m", at, float),
                                  r.get(leg, "predicted_end_height_m", at, float),
                                  r.get(leg, "predicted_lowest_height_m", at, float),
                                  r.get(leg, "predicted_lift_m", at, float)))
    thermals = []
    for k, t in enumerate(r.get(data, "thermals", where, list)):
        at = f"{where}.thermals[{k}]"
        exit_at = r.point(r.get(t, "exit_at", at, list), f"{at}.exit_at")
        thermals.append(ThermalPrediction(r.get(t, "id", at, str), r.get(t, "entry_height_m", at, float),
                                          r.get(t, "predicted_climb_mps", at, float),
                                          r.get(t, "predicted_gain_m", at, float),
                                          r.get(t, "predicted_time_s", at, float), (exit_at.real, exit_at.imag)))
    return RoutePrediction(r.get(data, "predicted_start_height_m", where, float), tuple(legs), tuple(thermals),
                           r.get(data, "predicted_arrival_height_m", where, float),
                           r.get(data, "predicted_lowest_height_m", where, float),
                           r.get(data, "predicted_time_s", where, float))


def _read_route(r: _Reader, data: dict, where: str) -> GliderRoute:
    legs = tuple(_read_leg(r, leg, f"{where}.legs[{k}]") for k, leg in enumerate(r.get(data, "legs", where, list)))
    if not legs:
        r.fail(f"{where}.legs", [], "a route needs at least one leg")
    margin = data.get("margin_m")
    return GliderRoute(r.get(data, "id", where, str), legs, int(data.get("iterations", 0)),
                       str(data.get("message", "")), bool(data.get("energy_feasible", True)),
                       math.nan if margin is None else float(margin), _read_prediction(r, data, where))


def _read_visits(r: _Reader, data: dict) -> Visits:
    gliders = []
    for k, g in enumerate(r.get(data, "gliders", "vsp", list)):
        where = f"vsp.gliders[{k}]"
        sequence = r.get(g, "sequence", where, list)
        if not sequence or sequence[-1] != "goal" or not all(isinstance(s, str) for s in sequence):
            r.fail(f"{where}.sequence", sequence, "must be waypoint ids ending with 'goal'")
        gliders.append(GliderVisits(r.get(g, "id", where, str), tuple(sequence), r.get(g, "cost_m", where, float),
                                    r.get(g, "energy_m", where, float), r.get(g, "thermal_energy_m", where, float)))
    return Visits(tuple(gliders), tuple(r.get(data, "unvisited", "vsp", list)),
                  r.get(data, "total_cost_m", "vsp", float), dict(data.get("stats", {})),
                  str(data.get("cost_unit", "range")), float(data.get("total_score", 0.0)),
                  float(data.get("unvisited_score", 0.0)))


def plan_from_dict(document: dict, path: str | Path = "<memory>") -> Plan:
    """A plan.json document back into a :class:`Plan` (raises ScenarioError naming file, field and value)."""
    r = _Reader(Path(path))
    if not isinstance(document, dict):
        r.fail("document", type(document).__name__, "must be a JSON object")
    version = document.get("format_version")
    if version != FORMAT_VERSION:
        r.fail("format_version", version, f"this coopsoar reads plan format {FORMAT_VERSION}")
    routes = None
    if "epp" in document:
        epp = document["epp"]
        gliders = tuple(_read_route(r, g, f"epp.gliders[{k}]")
                        for k, g in enumerate(r.get(epp, "gliders", "epp", list)))
        stats = epp.get("stats", {})
        routes = RoutePlan(gliders, r.get(epp, "kappa_max", "epp", float), float(stats.get("time_s", 0.0)),
                           str(epp.get("energy_model", "thesis")))
    return Plan(r.get(document, "scenario", "", str), r.get(document, "solver", "", str),
                _read_visits(r, r.get(document, "vsp", "", dict)), routes, _read_risk(r, document))


def _read_fallback(r: _Reader, data: dict, key: str, where: str) -> Fallback | None:
    if not isinstance(data, dict) or key not in data:
        r.fail(f"{where}.{key}", None, "missing")
    value = data[key]
    if value is None:
        return None
    return Fallback(r.get(value, "id", f"{where}.{key}", str), r.get(value, "margin_m", f"{where}.{key}", float))


def _read_risk(r: _Reader, document: dict) -> PlanRisk | None:
    """The plan's risk section and each route's goal probability and fallbacks (None: a plan without them)."""
    if "risk" not in document or "epp" not in document:
        return None
    risk = r.get(document, "risk", "", dict)
    floor = risk.get("min_goal_probability")
    gliders = []
    for k, route in enumerate(document["epp"]["gliders"]):
        where = f"epp.gliders[{k}]"
        start = _read_fallback(r, route, "start_fallback", where)
        legs = tuple(_read_fallback(r, leg, "fallback", f"{where}.legs[{j}]") for j, leg in enumerate(route["legs"]))
        gliders.append(GliderRisk(r.get(route, "id", where, str), r.get(route, "goal_probability", where, float),
                                  (start, *legs)))
    return PlanRisk(r.get(risk, "mode", "risk", str), None if floor is None else r.get(risk, "min_goal_probability",
                                                                                     "risk", float),
                    tuple(gliders), tuple(r.get(risk, "unmet", "risk", list)))


def read_plan(path: str | Path, scenario: Scenario | None = None) -> Plan:
    """Read a plan.json; given the scenario, also check that it names only the scenario's gliders and
    waypoints (raises ScenarioError)."""
    path = Path(path)
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ScenarioError(path, "file", str(path), f"not a readable plan ({exc})") from None
    try:
        plan = plan_from_dict(document, path)
    except (TypeError, ValueError, AttributeError, KeyError, OverflowError) as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise ScenarioError(path, "document", None, f"not a plan ({type(exc).__name__}: {exc})") from None
    if scenario is not None:
        check_plan_ids(plan, scenario, path)
        check_plan_routes(plan, scenario, path)
    return plan


#: How far a route's ends may be from the scenario's points (the planner puts them there exactly).
CHAIN_TOLERANCE_M = 1.0


def check_plan_routes(plan: Plan, scenario: Scenario, path: str | Path) -> None:
    """A plan to fly must match the scenario: every glider exactly one visit entry and (with routes) exactly one
    route, its legs chaining start -> the visit sequence's waypoints -> goal, each end within CHAIN_TOLERANCE_M
    of the scenario's point, every number finite (raises ScenarioError naming file, field and value)."""
    gliders = [g.id for g in scenario.gliders]
    for section, ids in (("vsp.gliders", [g.id for g in plan.visits.gliders]),
                         ("epp.gliders", [r.id for r in plan.routes.gliders] if plan.routes else None)):
        if ids is None:
            continue
        for k, ident in enumerate(ids):
            if ident not in gliders:
                raise ScenarioError(path, f"{section}[{k}].id", ident, "unknown glider id")
            if ids.index(ident) != k:
                raise ScenarioError(path, f"{section}[{k}].id", ident, "duplicate glider (one entry per glider)")
        missing = [g for g in gliders if g not in ids]
        if missing:
            raise ScenarioError(path, section, missing, "the scenario's glider(s) have no entry here: every "
                                "glider needs one")
    for k, visits in enumerate(plan.visits.gliders):
        for name, value in (("cost_m", visits.cost_m), ("energy_m", visits.energy_m),
                            ("thermal_energy_m", visits.thermal_energy_m)):
            if not math.isfinite(value):
                raise ScenarioError(path, f"vsp.gliders[{k}].{name}", value, "must be finite")
    if plan.routes is None:
        return
    if not (math.isfinite(plan.routes.kappa_max) and plan.routes.kappa_max > 0):
        raise ScenarioError(path, "epp.kappa_max", plan.routes.kappa_max, "must be a finite number > 0")
    places = {w.id: complex(*w.at) for w in scenario.waypoints}
    for k, route in enumerate(plan.routes.gliders):
        _check_route(route, f"epp.gliders[{k}]", scenario.glider(route.id), plan.visits.glider(route.id), places,
                     path)


def _check_route(route: GliderRoute, where: str, glider, visits: GliderVisits, places: dict, path) -> None:
    legs = route.legs
    expected = [glider.id, *visits.sequence]
    ids = [legs[0].start_id] + [leg.end_id for leg in legs]
    if ids != expected:
        raise ScenarioError(path, f"{where}.legs", ids, f"must chain {' -> '.join(expected)} (the visit sequence "
                                                        f"of {glider.id})")
    here = complex(*glider.start)
    targets = [places[i] for i in visits.waypoints] + [complex(*glider.goal)]
    for j, (leg, target) in enumerate(zip(legs, targets)):
        ends = leg.curve.point(np.array([0.0, 1.0]))
        length = leg.arc_length_m
        if not (np.all(np.isfinite(ends)) and math.isfinite(length) and math.isfinite(leg.straight_line_m)):
            raise ScenarioError(path, f"{where}.legs[{j}]", leg.end_id, "has non-finite numbers")
        start_name = "the start of " + glider.id if j == 0 else f"the end of leg {j - 1}"
        if abs(ends[0] - here) > CHAIN_TOLERANCE_M:
            raise ScenarioError(path, f"{where}.legs[{j}].start", [round(float(ends[0].real), 3), round(float(ends[0].imag), 3)],
                                f"must be within {CHAIN_TOLERANCE_M:g} m of {start_name} "
                                f"[{here.real:g}, {here.imag:g}]")
        if abs(ends[1] - target) > CHAIN_TOLERANCE_M:
            raise ScenarioError(path, f"{where}.legs[{j}].end", [round(float(ends[1].real), 3), round(float(ends[1].imag), 3)],
                                f"must be within {CHAIN_TOLERANCE_M:g} m of {leg.end_id} "
                                f"[{target.real:g}, {target.imag:g}]")
        here = complex(ends[1])


def check_plan_ids(plan: Plan, scenario: Scenario, path: str | Path) -> None:
    known = {w.id for w in scenario.waypoints} | {"goal"}
    gliders = {g.id for g in scenario.gliders}
    for k, glider in enumerate(plan.visits.gliders):
        if glider.id not in gliders:
            raise ScenarioError(path, f"vsp.gliders[{k}].id", glider.id, "unknown glider id")
        for step in glider.sequence:
            if step not in known:
                raise ScenarioError(path, f"vsp.gliders[{k}].sequence", step, "unknown waypoint id")
