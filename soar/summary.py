"""summary.json: per glider, what the plan predicted and what the physics did.

Sign: every difference between plan and flight, here, in the reports and in the batch's results, is flown -
predicted in metres of height (``DIFFERENCE_SIGN``)."""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from importlib.metadata import version
from pathlib import Path

import numpy as np

from planner import (
    GliderRoute,
    GliderVisits,
    Plan,
    PlanEnergyModel,
    Scenario,
    ThermalField,
    TurnAwareModel,
    finite_or_null,
    height_profile,
    load_polar,
    predicted_arrival_height,
)
from sim.flight import GliderFlight
from sim.modes import Mode
from sim.records import cruise_steps, height_budget
from sim.thermalling import ThermalVisit

DIFFERENCE_SIGN = ("Every difference between plan and flight is flown - predicted, in metres of height: positive when "
                   "the glider ended higher, or lost less height, than the plan predicted (a model's error in per cent, "
                   "its predicted loss less the flown loss over the flown loss, has the same sign).")
SETTLE_S = 10.0       # the airspeed error is judged this long after each change of leg or mode (a new target speed)


# --- the types summary.json is written from and read into -----------------------------------------------------
@dataclass
class ThermalSummary:
    """One thermal visit (``thermal_summary``); heights in m, times in s, centres [x, y] in m."""
    id: str
    planned_gain_m: float
    achieved_gain_m: float
    time_s: float
    entry_height_m: float
    exit_height_m: float
    found: bool
    search_time_s: float
    climb_mps: float
    left_because: str
    forecast_centre: list | None
    actual_centre: list | None
    estimated_centre: list | None
    estimated_centre_error_m: float | None
    estimated_strength_mps: float | None
    estimated_radius_m: float | None


@dataclass
class GliderSummary:
    """One glider's flight against its plan (``glider_summary``): heights and distances in m, times in s. None
    where the value could not be had (a flight with no record, a NaN written as null)."""
    id: str
    outcome: str
    outcome_detail: str
    planned_arc_m: float
    flown_distance_m: float
    start_height_m: float
    final_height_m: float
    final_distance_to_goal_m: float | None
    predicted_arrival_height_m: float
    predicted_height_at_end_m: float | None
    energy_model: str
    predicted_height_loss_m: float
    predicted_height_loss_turn_aware_m: float
    flown_height_loss_m: float
    predicted_cruise_loss_thesis_m: float
    predicted_cruise_loss_turn_aware_m: float
    flown_cruise_loss_m: float
    lift_en_route_m: float
    air_relative_cruise_loss_m: float
    interest_points_reached: list[str]
    interest_points_missed: list[str]
    interest_points_passed: list[str]
    first_replan_feasible: bool | None
    landing: dict | None
    interest_point_closest_m: dict[str, float]
    thermals: list[ThermalSummary]
    cross_track_rms_m: float
    cross_track_max_m: float
    rejoin_max_m: float
    airspeed_error_max_mps: float
    sideslip_max_deg: float
    sim_time_s: float
    wall_time_s: float
    landing_field: str | None = None          # the field it landed at (outcome landed_at_field)
    goal_probability: float | None = None     # the plan's estimate (planner.risk)
    decisions: list[dict] = field(default_factory=list)   # the tactics' decisions, each with its time and reason
    min_separation_m: float | None = None     # 3-D distance to the nearest teammate, at its closest
    min_separation_horizontal_m: float | None = None
    min_separation_vertical_m: float | None = None
    min_separation_with: str | None = None
    min_separation_t_s: float | None = None
    separation_losses: int = 0                # losses of separation it was in (sim.separation)

    @classmethod
    def from_dict(cls, document: dict) -> GliderSummary:
        return cls(**{**document, "thermals": [ThermalSummary(**t) for t in document["thermals"]]})


@dataclass
class RunSummary:
    """summary.json: the run (scenario, seed, aircraft, the reserve in m, each replan, the versions it ran with, how
    it replanned) and its gliders. ``to_dict`` gives the JSON document, key for key; ``from_dict`` reads one."""
    scenario: str
    seed: int
    aircraft: str
    reserve_m: float
    replans: list[dict]
    versions: dict[str, str]
    gliders: list[GliderSummary]
    replanning: dict | None
    separation_losses: list[dict] = field(default_factory=list)    # every loss of separation of the run

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, document: dict) -> RunSummary:
        return cls(**{**document, "gliders": [GliderSummary.from_dict(g) for g in document["gliders"]]})


def percent_error(predicted: float, flown: float) -> float:
    """(predicted - flown) / flown in per cent, NaN when nothing was flown."""
    return 100.0 * (predicted - flown) / flown if flown else float("nan")


def cruise_energy(records: dict) -> dict:
    """Height budget of the cruise (everything but circling), see ``sim.records.height_budget``."""
    flown, lift = height_budget(records, cruise_steps(records))
    return {"flown_cruise_loss_m": flown, "lift_en_route_m": lift, "air_relative_cruise_loss_m": flown + lift}


def settled(records: dict, seconds: float = SETTLE_S) -> np.ndarray:
    """Mask of the records at least ``seconds`` after the last change of leg or mode."""
    t = records["t"]
    changed = np.flatnonzero((np.diff(records["leg"]) != 0) | (np.diff(records["mode"]) != 0)) + 1
    latest = np.zeros(len(t), dtype=int)
    latest[changed] = changed
    return t - t[np.maximum.accumulate(latest)] >= seconds


def thermal_summary(visit: ThermalVisit, actual: ThermalField) -> ThermalSummary:
    """One thermal visit: planned against achieved, what was found (and after how long a search), and the EKF's
    final estimate against the actual air at the exit height (scored after the flight: the flight never reads it)."""
    estimate = visit.estimate
    real = _actual_centre(visit, actual)
    error = abs(estimate.centre - real) if estimate is not None and real is not None else None
    point = (lambda z: [z.real, z.imag] if z is not None else None)
    return ThermalSummary(
        id=visit.id, planned_gain_m=visit.planned_gain_m, achieved_gain_m=visit.achieved_gain_m, time_s=visit.time_s,
        entry_height_m=visit.entry_height_m, exit_height_m=visit.exit_height_m, found=visit.found,
        search_time_s=visit.search_time_s, climb_mps=visit.climb_mps, left_because=visit.reason,
        forecast_centre=point(visit.forecast_centre), actual_centre=point(real),
        estimated_centre=point(estimate.centre if estimate else None), estimated_centre_error_m=error,
        estimated_strength_mps=estimate.strength_mps if estimate else None,
        estimated_radius_m=estimate.radius_m if estimate else None)


def _distance_to_goal(scenario: Scenario, flight: GliderFlight) -> float | None:
    """How far from its goal the glider's flight ended (within the capture radius at the goal; a land-out's miss)."""
    r = flight.records
    if not len(r["t"]):
        return None
    return float(math.dist((r["x"][-1], r["y"][-1]), scenario.glider(flight.id).goal))


def _first_replan_feasible(events: list[dict]) -> bool | None:
    """Whether the first replan that involved the glider found it a feasible plan (None: never replanned)."""
    first = next((e for e in events if e["type"] in ("replanned", "replan_failed")), None)
    return None if first is None else first["type"] == "replanned"


MATCH_RADIUS_M = 300.0      # lift met in flight is scored against the actual thermal nearest it, within this


def _actual_centre(visit: ThermalVisit, actual: ThermalField) -> complex | None:
    """The actual centre at the exit height of the thermal visited: the one of that id, or, for lift met in
    flight (an id the forecast does not have), the actual thermal nearest the estimate."""
    z = visit.exit_height_m
    if actual.has(visit.id):
        return actual.centre_at(visit.id, z)
    if visit.estimate is None or not actual.thermals:
        return None
    nearest = min((actual.centre_at(t.id, z) for t in actual.thermals), key=lambda c: abs(c - visit.estimate.centre))
    return nearest if abs(nearest - visit.estimate.centre) <= MATCH_RADIUS_M else None


def glider_summary(scenario: Scenario, route: GliderRoute, visits: GliderVisits, flight: GliderFlight,
                   actual: ThermalField | None = None) -> GliderSummary:
    r = flight.records
    actual = actual if actual is not None else ThermalField.actual(scenario)
    plan_model = PlanEnergyModel(scenario, route)
    turn_aware = TurnAwareModel(load_polar(scenario.aircraft), scenario.planner.cruise_speed_mps)
    turn_aware_cruise = sum(turn_aware.leg_loss(leg.curve) for leg in route.legs)
    planned_gains = plan_model.gained_by(plan_model.arc_length_m)
    cruise = r["mode"] == Mode.CRUISE
    cross = r["cross_track_m"][cruise]
    planned_ips = [i for i in visits.sequence if i in {p.id for p in scenario.interest_points}]
    airspeeds = np.array([leg.airspeed_mps or scenario.planner.cruise_speed_mps for leg in route.legs])
    initial = r["plan"] == 0                 # the per-leg comparisons are against the initial plan
    planned_airspeed = np.where(initial, airspeeds[np.where(initial, r["leg"], 0).astype(int)], np.nan)
    profile_s, profile_h = height_profile(scenario, route)
    progress = r["s_m"][np.isfinite(r["s_m"])]
    reached = [e["id"] for e in flight.events if e["type"] == "interest_point_passed"]
    return GliderSummary(
        id=flight.id,
        outcome=flight.outcome,
        outcome_detail=flight.detail,
        planned_arc_m=route.arc_length_m,
        flown_distance_m=flight.flown_distance_m,
        start_height_m=flight.start_height_m,
        final_height_m=flight.final_height_m,
        final_distance_to_goal_m=_distance_to_goal(scenario, flight),
        predicted_arrival_height_m=predicted_arrival_height(scenario, route),
        predicted_height_at_end_m=float(np.interp(progress[-1], profile_s, profile_h)) if len(progress) else None,
        energy_model=scenario.planner.energy_model,
        predicted_height_loss_m=plan_model.predicted_loss,
        predicted_height_loss_turn_aware_m=turn_aware_cruise - planned_gains,
        flown_height_loss_m=flight.start_height_m - flight.final_height_m,
        predicted_cruise_loss_thesis_m=plan_model.arc_length_m / plan_model.glide_ratio,
        predicted_cruise_loss_turn_aware_m=turn_aware_cruise,
        **cruise_energy(r),
        interest_points_reached=[i for i in planned_ips if i in reached],
        interest_points_missed=[i for i in planned_ips if i not in reached],
        interest_points_passed=sorted(set(reached)),      # any plan's, the replans' included
        first_replan_feasible=_first_replan_feasible(flight.events),
        landing=next((e["landing"] for e in flight.events if e["type"] == "landing"), None),
        interest_point_closest_m={ip: d for ip, (d, _) in sorted(flight.ip_closest.items())},
        thermals=[thermal_summary(v, actual) for v in flight.thermals],
        cross_track_rms_m=float(np.sqrt(np.mean(cross ** 2))) if len(cross) else 0.0,
        cross_track_max_m=float(np.max(np.abs(cross))) if len(cross) else 0.0,
        rejoin_max_m=flight.rejoin_max_m,
        airspeed_error_max_mps=float(np.max(np.abs(r["airspeed_mps"] - planned_airspeed)[cruise & settled(r) & initial]))
        if (cruise & settled(r) & initial).any() else 0.0,
        sideslip_max_deg=float(np.degrees(np.max(np.abs(r["sideslip_rad"])))) if len(r["t"]) else 0.0,
        sim_time_s=float(r["t"][-1]) if len(r["t"]) else 0.0,
        wall_time_s=flight.wall_time_s,
        landing_field=flight.landing_field,
        decisions=[_decision(e) for e in flight.events if e["type"] in DECISIONS],
        **_separation(flight),
    )


#: the events that are the tactics' and the replanner's decisions (summary.json's ``decisions``)
DECISIONS = ("thermal_left", "final_glide", "diverted", "landing", "replanned", "replan_failed")


def _decision(event: dict) -> dict:
    """A decision as summary.json gives it: its time, what was decided, and why."""
    what = {"thermal_left": lambda e: f"left thermal {e['id']} ({e['reason']}) after a search of "
                                      f"{e['search_time_s']:.0f} s at {e['height_m']:.0f} m",
            "final_glide": lambda e: "final glide: kept going home",
            "diverted": lambda e: f"diverted to field {e['field']} at {e['height_m']:.0f} m",
            "landing": lambda e: f"sent to land: {e['landing']}",
            "replanned": lambda e: f"replanned: {e['before']} -> {e['after']}",
            "replan_failed": lambda e: "replan failed"}[event["type"]](event)
    why = event.get("reason") or event.get("trigger") or event.get("detail", "")
    return {"t_s": event["t"], "type": event["type"], "decision": what, "reason": str(why)[:300]}


def _separation(flight: GliderFlight) -> dict:
    closest = flight.min_separation
    if closest is None:
        return {"separation_losses": len(flight.separation_losses)}
    return {"min_separation_m": closest.distance_m, "min_separation_horizontal_m": closest.horizontal_m,
            "min_separation_vertical_m": closest.vertical_m, "min_separation_with": closest.other(flight.id),
            "min_separation_t_s": closest.t, "separation_losses": len(flight.separation_losses)}


def mission_summary(scenario: Scenario, plan: Plan, flights: list[GliderFlight], seed: int,
                    replanning: dict | None = None, replans: list[dict] = ()) -> RunSummary:
    """The run's summary: ``replanning`` the flags it flew with, ``replans`` each replan's record."""
    actual = ThermalField.actual(scenario)
    gliders = [glider_summary(scenario, route, plan.visits.glider(route.id), f, actual)
               for route, f in zip(plan.routes.gliders, flights)]
    for g in gliders:
        g.goal_probability = plan.risk.glider(g.id).goal_probability if plan.risk is not None else None
    losses = {(tuple(e["gliders"]), e["t"]): e for f in flights for e in f.separation_losses}
    return RunSummary(
        scenario=scenario.name, seed=seed, aircraft=scenario.aircraft, reserve_m=scenario.planner.reserve_m,
        replans=list(replans), versions={p: version(p) for p in ("coopsoar", "jsbsim", "numpy")},
        gliders=gliders, replanning=replanning, separation_losses=sorted(losses.values(), key=lambda e: e["t"]))


def write_summary(summary: RunSummary, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    clean = json.loads(json.dumps(summary.to_dict(), default=float))          # numpy numbers -> plain floats
    path.write_text(json.dumps(finite_or_null(clean), indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return path


def read_summary(path: str | Path) -> RunSummary:
    """summary.json as its types (TypeError on a missing or unknown key, ValueError on a file that is no JSON)."""
    document = json.loads(Path(path).read_text(encoding="utf-8"))
    if not isinstance(document, dict) or not isinstance(document.get("gliders"), list):
        raise ValueError("no gliders list")
    return RunSummary.from_dict(document)


def summary_table(summary: RunSummary) -> list[str]:
    lines = [f"{'glider':>8} {'outcome':>11} {'planned m':>10} {'flown m':>9} {'pred. arr. m':>12} {'arrival m':>9} "
             f"{'IPs':>5} {'xtrack rms/max m':>17} {'sim s':>7} {'wall s':>7}"]
    for g in summary.gliders:
        reached, missed = len(g.interest_points_reached), len(g.interest_points_missed)
        lines.append(f"{g.id:>8} {g.outcome:>11} {g.planned_arc_m:10.1f} {g.flown_distance_m:9.1f} "
                     f"{g.predicted_arrival_height_m:12.1f} {g.final_height_m:9.1f} {f'{reached}/{reached + missed}':>5} "
                     f"{g.cross_track_rms_m:8.2f}/{g.cross_track_max_m:<8.2f} {g.sim_time_s:7.1f} "
                     f"{g.wall_time_s:7.2f}")
        if g.outcome != "goal":
            lines.append(f"{'':>8} {g.outcome_detail}")
    return lines
