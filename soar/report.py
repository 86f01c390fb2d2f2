"""Planner-versus-physics energy report (``soar report DIR``): ``DIR/report.md`` and a self-contained
``DIR/report.html`` (pictures embedded), built from the run's files only — plan.json, summary.json and the
flight.mcap (the flown states are read back from the MCAP), so it works on any recorded run.

Energy bookkeeping, per glider and per leg (cruise = everything but circling in thermals):
* thesis model: planned arc length / planned glide ratio (straight glide, gains at thermals);
* turn-aware model (``planner.energy.TurnAwareModel``): the measured polar's sink at the bank each PH curve's
  curvature needs, integrated along the curve;
* flown: the height lost in cruise, the lift the air gave on the way (integral of the updraft felt), and their sum,
  the air-relative loss that both models predict.
"""
from __future__ import annotations

import html
import json
import math
import re
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from planner import (
    GliderRoute,
    Plan,
    PlanEnergyModel,
    Scenario,
    ThermalField,
    TurnAwareModel,
    height_profile,
    load_polar,
    read_plan,
)
from planner.ph import bernstein
from sim.modes import Mode
from sim.records import RECORD_FIELDS, cruise_steps, height_budget
from soar import html as page_html
from soar.formats.cup import load_scenario
from soar.pictures import png_bytes
from soar.record.common import planned_route_3d
from soar.summary import DIFFERENCE_SIGN, GliderSummary, RunSummary, percent_error, read_summary


def read_states(mcap_path: Path) -> dict[str, dict[str, np.ndarray]]:
    """The flown state records of every glider, from the MCAP's ``/glider/<id>/state`` channels (of a torn file,
    those before the tear)."""
    return read_states_checked(mcap_path)[0]


def read_states_checked(mcap_path: Path) -> tuple[dict[str, dict[str, np.ndarray]], bool]:
    """(the flown states per glider, whether the MCAP was complete)."""
    from soar.record.check import read_messages

    prefix, suffix = "/glider/", "/state"
    messages, _, complete = read_messages(mcap_path, lambda t: t.startswith(prefix) and t.endswith(suffix))
    rows: dict[str, list] = {}
    for topic, state in messages:
        glider = topic[len(prefix):-len(suffix)]
        try:
            rows.setdefault(glider, []).append([np.nan if state[k] is None else
                                                (state["mode_code"] if k == "mode" else state[k])
                                                for k in RECORD_FIELDS])
        except (KeyError, TypeError):
            complete = False
    tracks = {}
    for g, r in rows.items():
        a = np.array(r, dtype=float).reshape(-1, len(RECORD_FIELDS))
        tracks[g] = {k: a[:, i] for i, k in enumerate(RECORD_FIELDS)}
    return tracks, complete


def finite_tracks(tracks: dict, problems: list[str]) -> dict:
    """The tracks without their non-finite samples (a diverged glider's last states), each drop noted."""
    out = {}
    for glider, track in tracks.items():
        keep = np.isfinite(track["x"]) & np.isfinite(track["y"]) & np.isfinite(track["height_m"]) \
            & np.isfinite(track["t"])
        if not keep.all():
            problems.append(f"glider {glider}: {int((~keep).sum())} non-finite samples left out (the flight "
                            "diverged)")
        out[glider] = {k: v[keep] for k, v in track.items()}
        if not keep.any():
            problems.append(f"glider {glider}: no finite sample recovered")
            del out[glider]
    return out


def leg_rows(scenario: Scenario, route: GliderRoute, track: dict, turn_aware: TurnAwareModel) -> list[dict]:
    """The per-leg table: estimates of both models against what was flown on that leg."""
    glide = scenario.planner.glide_ratio
    mode, leg, t = track["mode"], track["leg"], track["t"]
    xy = track["x"] + 1j * track["y"]
    cruise = cruise_steps(track)
    out = []
    for j, planned in enumerate(route.legs):
        step = (leg[1:] == j) & (leg[:-1] == j) & cruise
        flown, lift = height_budget(track, step)
        air = flown + lift
        thesis, turning = planned.arc_length_m / glide, turn_aware.leg_loss(planned.curve)
        cross = np.abs(track["cross_track_m"][(leg == j) & (mode != Mode.THERMAL)])
        cross = cross[np.isfinite(cross)]         # NaN while circling, and at a rejoin's first record
        out.append({
            "leg": f"{planned.start_id} → {planned.end_id}", "straight_m": planned.straight_line_m,
            "planned_m": planned.arc_length_m, "flown_m": float(np.sum(np.abs(np.diff(xy))[step])),
            "thesis_m": thesis, "turn_aware_m": turning, "flown_loss_m": flown, "lift_m": lift, "air_loss_m": air,
            "thesis_err_m": thesis - air, "thesis_err_pct": percent_error(thesis, air),
            "turn_err_m": turning - air, "turn_err_pct": percent_error(turning, air),
            "xtrack_max_m": float(cross.max()) if len(cross) else None,
            "time_s": float(np.sum(np.diff(t)[step]))})
    return out


def verdict(scenario: Scenario, glider: GliderSummary, turn_aware: TurnAwareModel, wind: bool) -> tuple[str, dict]:
    """Did the energy hold, and what made the arrival differ from the thesis prediction (largest term wins). Each
    cause is in metres of height, flown - predicted (``DIFFERENCE_SIGN``): they add up to the arrival difference."""
    thesis_cruise = glider.predicted_cruise_loss_thesis_m
    straight = glider.planned_arc_m * turn_aware.straight_loss_per_metre()
    causes = {
        "glide ratio (planned against the measured polar)": thesis_cruise - straight,
        "turning sink": straight - glider.predicted_cruise_loss_turn_aware_m,
        "lift and sink met en route": glider.lift_en_route_m,
        "thermal gains (achieved against planned)": sum(t.achieved_gain_m - t.planned_gain_m
                                                         for t in glider.thermals),
    }
    return _verdict(scenario, glider, "the thesis model", glider.predicted_arrival_height_m, causes,
                    "wind" if wind else "tracking and the rest")


def _verdict(scenario: Scenario, glider: GliderSummary, model: str, predicted_m: float, causes: dict,
             rest: str) -> tuple[str, dict]:
    """Did the plan hold, and why not: ``causes`` completed by ``rest`` (what they leave of flown - predicted), so
    that they add up to the difference, and the largest of them named."""
    difference = glider.final_height_m - predicted_m
    causes[rest] = difference - sum(causes.values())
    dominant = max(causes, key=lambda k: abs(causes[k]))
    margin = glider.final_height_m - scenario.planner.reserve_m
    held = glider.outcome == "goal" and margin >= 0
    text = (f"{'held' if held else 'did NOT hold'}: {glider.outcome}, arrival {glider.final_height_m:.1f} m "
            f"({margin:+.1f} m against the {scenario.planner.reserve_m:.0f} m reserve) where {model} predicted "
            f"{predicted_m:.1f} m (flown - predicted {difference:+.1f} m); the largest cause is {dominant} "
            f"({causes[dominant]:+.1f} m)")
    return text, causes


def flown_legs(route: GliderRoute, track: dict, glider: GliderSummary) -> list[dict]:
    """Height at the start and end of each leg as flown (a leg into a thermal ends at its entry, the next starts
    at its exit), with the leg's time and the lift the air gave on it; legs never reached are left out."""
    mode, leg, h, t, w = track["mode"], track["leg"], track["height_m"], track["t"], track["updraft_mps"]
    visits = {v.id: v for v in glider.thermals}
    rows, height = [], glider.start_height_m
    for j, planned in enumerate(route.legs):
        on = (leg == j) & (mode != Mode.THERMAL)
        if not on.any() or height is None:
            break
        later = np.flatnonzero(leg > j)
        if planned.end_id in visits:
            end, after = visits[planned.end_id].entry_height_m, visits[planned.end_id].exit_height_m
        elif len(later):
            end = after = float(h[later[0]])
        else:
            end, after = glider.final_height_m, None
        steps = on[1:] & on[:-1]
        rows.append({"start_m": height, "end_m": end, "time_s": float(np.sum(np.diff(t)[steps])),
                     "lift_m": float(np.sum((0.5 * (w[1:] + w[:-1]) * np.diff(t))[steps]))})
        height = after
    return rows


def height_rows(route: GliderRoute, track: dict, glider: GliderSummary) -> list[dict]:
    """The per-leg heights table: the plan's prediction (physical model) against the flight."""
    rows = []
    for planned, flown, predicted in zip(route.legs, flown_legs(route, track, glider), route.prediction.legs):
        loss = flown["start_m"] - flown["end_m"]
        rows.append({"leg": f"{planned.start_id} -> {planned.end_id}", "airspeed": predicted.airspeed_mps,
                     "pred_time": predicted.time_s, "time": flown["time_s"],
                     "pred_loss": predicted.height_loss_m, "loss": loss, "diff": predicted.height_loss_m - loss,
                     "pred_lift": predicted.lift_m, "lift": flown["lift_m"]})
    return rows


def height_verdict(scenario: Scenario, route: GliderRoute, glider: GliderSummary, legs: list[dict]) -> tuple[str, dict]:
    """Did the predicted heights hold, and which leg or climb made the arrival differ most from the plan."""
    predicted = route.prediction
    causes = {f"cruise on leg {r['leg']}": r["diff"] for r in legs}
    for t in glider.thermals:
        expected = predicted.thermal(t.id).gain_m if any(p.id == t.id for p in predicted.thermals) else 0.0
        causes[f"climb in {t.id} (achieved against predicted gain)"] = t.achieved_gain_m - expected
    return _verdict(scenario, glider, "the plan", predicted.arrival_height_m, causes,
                    "where the flight stopped, and the rest")


# --- pictures ------------------------------------------------------------------------------------------
def replanned_versions(folder: Path) -> list[Plan]:
    """The plans flown after each replan (plans/001.json on), in order."""
    return [read_plan(path) for path in sorted((Path(folder) / "plans").glob("*.json"))[1:]]


def _route_xy(route: GliderRoute) -> np.ndarray:
    u = np.linspace(0.0, 1.0, 25)
    return np.concatenate([bernstein.evaluate(leg.curve.control_points(), u) for leg in route.legs])


def map_picture(scenario: Scenario, plan: Plan, tracks: dict, air: ThermalField, reached: set,
                versions: list[Plan] = (), decisions: dict | None = None) -> bytes:
    from soar.pictures import draw_landing_fields, plt

    heights = np.concatenate([t["height_m"] for t in tracks.values()])
    z = float(np.median(heights)) if len(heights) else 100.0
    pts = np.concatenate([np.c_[t["x"], t["y"]] for t in tracks.values()] +
                         [np.array([w.at for w in scenario.waypoints + scenario.landing_fields]).reshape(-1, 2)])
    lo, hi = pts.min(axis=0) - 300, pts.max(axis=0) + 300
    X, Y = np.meshgrid(np.linspace(lo[0], hi[0], 300), np.linspace(lo[1], hi[1], 300))
    W = air.updraft(X, Y, np.full_like(X, z))
    fig, ax = plt.subplots(figsize=(10, 7))
    limit = max(float(np.abs(W).max()), 0.1)
    image = ax.imshow(W, extent=(lo[0], hi[0], lo[1], hi[1]), origin="lower", cmap="RdBu_r", vmin=-limit,
                      vmax=limit, alpha=0.6, interpolation="nearest")   # a regular grid: an image, 10x pcolormesh's speed
    fig.colorbar(image, ax=ax, label=f"updraft at {z:.0f} m [m/s]")
    for k, g in enumerate(plan.routes.gliders):
        route = planned_route_3d(g, PlanEnergyModel(scenario, g), 0.0)
        ax.plot(route[:, 0], route[:, 1], "--", color=f"C{k}", lw=1.2, label=f"{g.id} planned")
        if g.id in tracks:
            ax.plot(tracks[g.id]["x"], tracks[g.id]["y"], "-", color=f"C{k}", lw=1.6, label=f"{g.id} flown")
    colours = {g.id: f"C{k}" for k, g in enumerate(plan.routes.gliders)}
    for n, version in enumerate(versions, start=1):
        for g in version.routes.gliders if version.routes else ():
            xy = _route_xy(g)
            ax.plot(xy.real, xy.imag, ":", color=colours.get(g.id, "k"), lw=1.0)
            ax.annotate(f"{g.id} plan {n}", (xy[0].real, xy[0].imag), xytext=(4, 4), textcoords="offset points",
                        fontsize=7)
    for p in scenario.interest_points:
        ax.scatter(*p.at, marker="s", s=90, facecolors="none", edgecolors="green" if p.id in reached else "red")
        ax.annotate(f"{p.id} ({'reached' if p.id in reached else 'missed'})", p.at, xytext=(6, 6),
                    textcoords="offset points", fontsize=8)
    for t in scenario.thermals:
        ax.scatter(*t.at, marker="D", s=90, facecolors="none", edgecolors="darkorange")
        ax.annotate(t.id, t.at, xytext=(6, -10), textcoords="offset points", fontsize=8)
    draw_landing_fields(ax, scenario)
    _draw_decisions(ax, tracks, decisions or {}, colours)
    ax.set_aspect("equal")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{scenario.name}: planned routes and flown tracks")
    return png_bytes(fig)


DECISION_MARKERS = {"thermal_left": "v", "final_glide": ">", "diverted": "X", "landing": "P", "replanned": "*",
                    "replan_failed": "d"}


def _draw_decisions(ax, tracks: dict, decisions: dict, colours: dict) -> None:
    """Each glider's decisions where it made them (its track at the decision's time), marked by kind."""
    for glider, made in decisions.items():
        track = tracks.get(glider)
        if track is None or not len(track["t"]):
            continue
        for d in made:
            k = min(int(np.searchsorted(track["t"], d["t_s"])), len(track["t"]) - 1)
            ax.scatter(track["x"][k], track["y"][k], marker=DECISION_MARKERS.get(d["type"], "o"), s=70,
                       color=colours.get(glider, "k"), edgecolors="k", zorder=5)
            ax.annotate(d["type"].replace("_", " "), (track["x"][k], track["y"][k]), xytext=(5, -12),
                        textcoords="offset points", fontsize=7)


def height_picture(scenario: Scenario, route: GliderRoute, track: dict, turn_aware: TurnAwareModel,
                   start: float) -> bytes:
    """Height against planned arc length: thesis prediction, turn-aware prediction and flight."""
    from soar.pictures import plt

    plan = PlanEnergyModel(scenario, route)
    s, turning_loss = turn_aware.route_profile(route)
    gains = np.array([plan.gained_by(x - 1e-6) for x in s])
    fig, ax = plt.subplots(figsize=(9, 4.5))
    if route.prediction is not None:
        ax.plot(*height_profile(scenario, route), "-", color="C3", lw=1.2,
                label="plan (physical model: wind, thermal field, measured polar)")
    ax.plot(s, start - s / plan.glide_ratio + gains, "--", label="thesis model (straight glide at the planned L/D)")
    ax.plot(s, start - turning_loss + gains, "-.", label="turn-aware model (measured polar, bank from curvature)")
    ax.plot(track["s_m"], track["height_m"], "-", lw=1.5, label="flown (JSBSim)")
    ax.set_xlabel("planned arc length s [m]")
    ax.set_ylabel("height above ground [m]")
    ax.set_title(f"{route.id}: height against planned arc length")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return png_bytes(fig)


# --- documents -----------------------------------------------------------------------------------------
LEG_COLUMNS = [("leg", "leg", "{}"), ("straight_m", "VSP straight m", "{:.1f}"), ("planned_m", "PH arc m", "{:.1f}"),
               ("flown_m", "flown m", "{:.1f}"), ("thesis_m", "thesis loss m", "{:.2f}"),
               ("turn_aware_m", "turn-aware loss m", "{:.2f}"), ("flown_loss_m", "flown loss m", "{:.2f}"),
               ("lift_m", "lift met m", "{:.2f}"), ("air_loss_m", "air-relative loss m", "{:.2f}"),
               ("thesis_err_m", "thesis err m", "{:+.2f}"), ("thesis_err_pct", "thesis err %", "{:+.1f}"),
               ("turn_err_m", "turn-aware err m", "{:+.2f}"), ("turn_err_pct", "turn-aware err %", "{:+.1f}"),
               ("xtrack_max_m", "max x-track m", "{:.1f}"), ("time_s", "time s", "{:.1f}")]
THERMAL_COLUMNS = [("id", "thermal", "{}"), ("planned_gain_m", "planned gain m", "{:.1f}"),
                   ("achieved_gain_m", "achieved gain m", "{:.1f}"), ("climb_mps", "climb m/s", "{:.2f}"),
                   ("time_s", "circling s", "{:.1f}"), ("entry_height_m", "entry m", "{:.1f}"),
                   ("exit_height_m", "exit m", "{:.1f}"), ("left_because", "left because", "{}"),
                   ("predicted_entry_m", "predicted entry m", "{:.1f}"),
                   ("predicted_climb_mps", "predicted climb m/s", "{:.2f}"),
                   ("predicted_time_s", "predicted circling s", "{:.1f}")]
HEIGHT_COLUMNS = [("leg", "leg", "{}"), ("airspeed", "airspeed m/s", "{:.1f}"), ("pred_time", "predicted s", "{:.0f}"),
                  ("time", "flown s", "{:.0f}"), ("pred_loss", "predicted loss m", "{:.1f}"),
                  ("loss", "flown loss m", "{:.1f}"), ("diff", "flown - predicted m", "{:+.1f}"),
                  ("pred_lift", "predicted lift m", "{:.1f}"), ("lift", "lift met m", "{:.1f}")]
DECISION_COLUMNS = [("t_s", "time s", "{:.1f}"), ("type", "decision", "{}"), ("decision", "what", "{}"),
                    ("reason", "why", "{}")]
ARRIVAL_COLUMNS = [("id", "glider", "{}"), ("start", "start m", "{:.1f}"), ("predicted", "predicted arrival m", "{:.1f}"),
                   ("flown", "flown arrival m", "{:.1f}"), ("difference", "flown - predicted m", "{:+.1f}"),
                   ("margin", "above the reserve m", "{:+.1f}"), ("outcome", "outcome", "{}"),
                   ("model", "plan's energy model", "{}")]


AIR_COLUMNS = [("glider", "glider", "{}"), ("id", "thermal", "{}"), ("forecast", "forecast strength", "{}"),
               ("actual", "actual strength", "{}"), ("offset_m", "actual centre from forecast m", "{:.0f}"),
               ("found", "found", "{}"), ("search_time_s", "search s", "{:.0f}"), ("climb_mps", "climb m/s", "{:.2f}"),
               ("estimated_centre_error_m", "estimate's centre error m", "{:.1f}"),
               ("estimated_strength_mps", "estimated W m/s", "{:.2f}"), ("estimated_radius_m", "estimated R m", "{:.0f}"),
               ("planned_gain_m", "planned gain m", "{:.0f}"), ("achieved_gain_m", "achieved gain m", "{:.0f}"),
               ("left_because", "left because", "{}")]
AIR_NOTE = ("Each thermal visit: the forecast the planner and the autopilot had, the air the flight met (the actual "
            "centre at the exit height), what the glider found (its EKF's final estimate of the Gaussian peak W and "
            "radius R, and how far its centre was from the actual one), the search, the climb and why it left.")


def _strength(thermal) -> str:
    unit = "w*" if thermal.model == "allen" else "peak"
    return f"{unit} {thermal.strength_mps:.2f} m/s"


def _air_rows(scenario: Scenario, summary: RunSummary) -> list[dict]:
    """One row per thermal visit: forecast against actual against estimated (see AIR_NOTE)."""
    forecast, actual = {t.id: t for t in scenario.thermals}, scenario.actual_air
    rows = []
    for g in summary.gliders:
        for t in g.thermals:
            real = actual.thermal(t.id)
            offset = (math.dist(t.forecast_centre, t.actual_centre)
                      if t.forecast_centre and t.actual_centre else None)
            rows.append({**asdict(t), "glider": g.id,
                         "forecast": _strength(forecast[t.id]) if t.id in forecast else "none (met in flight)",
                         "actual": _strength(real) if real else "none", "offset_m": offset,
                         "found": "yes" if t.found else "no"})
    return rows


FIELD_COLUMNS = [("id", "landing field", "{}"), ("x", "x m", "{:.0f}"), ("y", "y m", "{:.0f}"),
                 ("radius_m", "radius m", "{:.0f}")]
FIELD_NOTE = "Where a glider may land safely besides its goal: a landing within the radius is a landing there."
SEPARATION_COLUMNS = [("id", "glider", "{}"), ("with", "closest teammate", "{}"), ("t", "at s", "{:.1f}"),
                      ("distance", "3-D m", "{:.1f}"), ("horizontal", "horizontal m", "{:.1f}"),
                      ("vertical", "vertical m", "{:.1f}"), ("losses", "losses of separation", "{}")]
SEPARATION_NOTE = ("Each glider's closest approach to a teammate as flown (true positions, every logging step), and "
                   "the losses of separation it was in: times inside both distances of the safety volume.")


def _separation_rows(summary: RunSummary) -> list[dict]:
    return [{"id": g.id, "with": g.min_separation_with, "t": g.min_separation_t_s, "distance": g.min_separation_m,
             "horizontal": g.min_separation_horizontal_m, "vertical": g.min_separation_vertical_m,
             "losses": g.separation_losses} for g in summary.gliders if g.min_separation_with is not None]


def _field_rows(scenario: Scenario) -> list[dict]:
    return [{"id": f.id, "x": f.at[0], "y": f.at[1], "radius_m": f.radius_m} for f in scenario.landing_fields]


def _cells(row: dict, columns) -> list[str]:
    return [fmt.format(row[key]) if row.get(key) is not None else "-" for key, _, fmt in columns]


def _arrival_rows(scenario: Scenario, summary: RunSummary) -> list[dict]:
    return [{"id": g.id, "start": g.start_height_m, "predicted": g.predicted_arrival_height_m,
             "flown": g.final_height_m, "difference": g.final_height_m - g.predicted_arrival_height_m,
             "margin": g.final_height_m - scenario.planner.reserve_m, "outcome": g.outcome,
             "model": g.energy_model} for g in summary.gliders]


def _thermal_rows(route: GliderRoute, glider: GliderSummary) -> list[dict]:
    """The flown thermals, with the plan's prediction of each beside it (physical model)."""
    predicted = {t.id: t for t in route.prediction.thermals} if route.prediction is not None else {}
    rows = []
    for t in glider.thermals:
        p = predicted.get(t.id)
        rows.append(asdict(t) | ({"predicted_entry_m": p.entry_height_m, "predicted_climb_mps": p.climb_mps,
                          "predicted_time_s": p.time_s} if p else {}))
    return rows


def _md_table(rows: list[dict], columns) -> str:
    head = "| " + " | ".join(name for _, name, _ in columns) + " |"
    rule = "|" + "---|" * len(columns)
    return "\n".join([head, rule] + ["| " + " | ".join(_cells(r, columns)) + " |" for r in rows])


def _html_table(rows: list[dict], columns) -> str:
    return page_html.table([name for _, name, _ in columns],
                           [[html.escape(c) for c in _cells(r, columns)] for r in rows])


def initial_plan_part(track: dict) -> dict:
    """The records flown on the initial plan: the per-leg tables and the height picture compare against it (after
    a replan the glider follows plans/NNN.json, listed under Replans)."""
    if "plan" not in track:
        return track
    first = track["plan"] == 0
    return {key: values[first] for key, values in track.items()}


def glider_section(scenario, route: GliderRoute, glider, track, turn_aware, wind) -> dict:
    track = initial_plan_part(track)
    legs = leg_rows(scenario, route, track, turn_aware)
    heights = height_rows(route, track, glider) if route.prediction is not None else []
    text, causes = (height_verdict(scenario, route, glider, heights) if route.prediction is not None
                    else verdict(scenario, glider, turn_aware, wind))
    air = glider.air_relative_cruise_loss_m
    return {
        "id": glider.id, "legs": legs, "heights": heights, "verdict": text, "causes": causes,
        "thermals": _thermal_rows(route, glider),
        "thesis_cruise_err_pct": percent_error(glider.predicted_cruise_loss_thesis_m, air),
        "turn_aware_cruise_err_pct": percent_error(glider.predicted_cruise_loss_turn_aware_m, air),
        "height_png": height_picture(scenario, route, track, turn_aware, glider.start_height_m),
    }


def build_report(folder: str | Path, scenario_path: str | Path | None = None, with_problems: bool = False,
                 tracks: dict | None = None):
    """Write report.md (with its PNGs beside it) and a self-contained report.html for a run folder; returns
    their paths (and, ``with_problems``, what could not be read). Never raises on damaged or missing run files:
    a killed or diverged run is reported from what was recovered, and the report says so.

    ``tracks``: the flown records per glider (``GliderFlight.records``) when the caller has just flown the run
    (``soar fly``): the same values the MCAP holds, so reading them back from it (most of the report's time) is
    skipped. Without them the MCAP is read, as for any finished run folder."""
    folder = Path(folder)
    problems: list[str] = []
    try:
        md, page = _full_report(folder, scenario_path, problems, tracks)
    except Exception as exc:           # something the full report needs is missing or damaged
        found: list[str] = []
        md, page = _partial_report(folder, scenario_path, found)
        problems += found or [_problem("the full report", exc)]
    if problems:
        md, page = _with_notes(md, page, problems)
    _write(folder / "report.md", md.encode())
    _write(folder / "report.html", page.encode())
    paths = folder / "report.md", folder / "report.html"
    return (*paths, problems) if with_problems else paths


def _write(path: Path, data: bytes) -> None:
    """Write a report file; an OSError (a full disk) names it."""
    try:
        path.write_bytes(data)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None


def _problem(what: str, exc: Exception) -> str:
    return f"{what}: {type(exc).__name__}: {' '.join(str(exc).split())[:200]}"


def safe_name(glider_id: str) -> str:
    """A glider id as part of a file name (ids are file-name safe since the scenario checks, older runs not)."""
    return re.sub(r"[^A-Za-z0-9._-]", "_", glider_id).lstrip(".") or "_"


def _raw_summary(path: Path) -> dict:
    """summary.json as plain JSON: the partial report takes what it can of a file the types refuse."""
    document = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(document, dict) or not isinstance(document.get("gliders"), list):
        raise ValueError("no gliders list")
    return document


def _full_report(folder: Path, scenario_path, problems: list[str], tracks: dict | None = None) -> tuple[str, str]:
    plan = read_plan(folder / "plan.json")
    summary = read_summary(folder / "summary.json")
    scenario_file = Path(scenario_path) if scenario_path else _attached_scenario(folder)
    scenario = load_scenario(scenario_file)
    air = ThermalField.actual(scenario)          # the air the flight met
    tracks, complete = (tracks, True) if tracks is not None else read_states_checked(folder / "flight.mcap")
    if not complete:
        problems.append("flight.mcap: INCOMPLETE (no summary/footer): the flown states are those before the tear")
    tracks = finite_tracks(tracks, problems)
    turn_aware = TurnAwareModel(load_polar(scenario.aircraft), scenario.planner.cruise_speed_mps)
    wind = bool(np.any(air.wind))
    reached = {i for g in summary.gliders for i in g.interest_points_reached}
    gliders, sections = [], []
    for g in summary.gliders:
        try:
            sections.append(glider_section(scenario, plan.route(g.id), g, tracks[g.id], turn_aware, wind))
            gliders.append(g)
        except Exception as exc:       # no track, no route, a field missing: the others are still reported
            problems.append(_problem(f"glider {g.id}", exc))
    if not sections:
        raise ValueError("no glider could be reported in full")
    summary = replace(summary, gliders=gliders)
    pictures = {"report_map.png": map_picture(scenario, plan, tracks, air, reached, replanned_versions(folder),
                                              {g.id: g.decisions for g in summary.gliders})}
    pictures |= {f"report_height_{s['id']}.png": s["height_png"] for s in sections}
    for name, data in pictures.items():
        _write(folder / _safe_picture(name), data)
    md, page = _markdown(scenario, summary, sections), _html(scenario, summary, sections, pictures)
    for name in pictures:
        md = md.replace(f"({name})", f"({_safe_picture(name)})")
    return md, page


def _safe_picture(name: str) -> str:
    stem = name[:-len(".png")]
    return f"{safe_name(stem)}.png"


def _with_notes(md: str, page: str, problems: list[str]) -> tuple[str, str]:
    """The reports with a note at the top: what could not be read."""
    lines = ["**This run's files are incomplete or damaged; this report is built from what was recovered:**", ""]
    lines += [f"- {p}" for p in problems] + [""]
    title, _, rest = md.partition("\n")
    md = "\n".join([title, "", *lines, rest])
    items = "".join(f"<li>{html.escape(p)}</li>" for p in problems)
    note = (f"<p><b>This run's files are incomplete or damaged; this report is built from what was recovered:"
            f"</b></p><ul>{items}</ul>\n")
    return md, page.replace("</h1>\n", "</h1>\n" + note, 1)


def _attempt(problems: list[str], what: str, read):
    try:
        return read()
    except Exception as exc:
        problems.append(_problem(what, exc))
        return None


def _partial_report(folder: Path, scenario_path, problems: list[str]) -> tuple[str, str]:
    """What can be said of a run whose files are not all there: per glider, the recovered flight (samples, last
    time and height, distance flown), the outcome when the summary has it, and the pictures that can be drawn."""
    plan = _attempt(problems, "plan.json", lambda: read_plan(folder / "plan.json"))
    summary = _attempt(problems, "summary.json", lambda: _raw_summary(folder / "summary.json"))
    scenario = _attempt(problems, "scenario", lambda: load_scenario(
        Path(scenario_path) if scenario_path else _attached_scenario(folder)))
    tracks = _attempt(problems, "flight.mcap", lambda: read_states_checked(folder / "flight.mcap")[0]) or {}
    tracks = finite_tracks(tracks, [])
    outcomes = {entry.get("id"): entry for entry in (summary or {}).get("gliders", []) if isinstance(entry, dict)}
    ids = list(dict.fromkeys([r.id for r in plan.routes.gliders] if plan and plan.routes else []
                             + list(outcomes) + list(tracks)))
    name = scenario.name if scenario else (plan.scenario if plan else folder.name)
    rows = []
    for glider in ids:
        track, known = tracks.get(glider), outcomes.get(glider, {})
        route = plan.route(glider) if plan and plan.routes and glider in {r.id for r in plan.routes.gliders} else None
        rows.append({
            "id": str(glider), "outcome": str(known.get("outcome", "unknown (no summary: the run was stopped?)")),
            "samples": len(track["t"]) if track else 0,
            "end_s": float(track["t"][-1]) if track else None,
            "height_m": float(track["height_m"][-1]) if track else None,
            "flown_m": float(np.sum(np.hypot(np.diff(track["x"]), np.diff(track["y"])))) if track else None,
            "planned_m": route.arc_length_m if route else None})
    pictures = {}
    if scenario and plan and plan.routes:
        air = _attempt(problems, "thermal field", lambda: ThermalField.actual(scenario))
        if air is not None and tracks:
            data = _attempt(problems, "map picture", lambda: map_picture(scenario, plan, tracks, air, set()))
            if data:
                pictures["report_map.png"] = data
        polar = _attempt(problems, "polar", lambda: load_polar(scenario.aircraft))
        for glider in ids:
            if glider in tracks and polar and glider in {r.id for r in plan.routes.gliders}:
                data = _attempt(problems, f"glider {glider} height picture", lambda g=glider: height_picture(
                    scenario, plan.route(g), tracks[g], TurnAwareModel(polar, scenario.planner.cruise_speed_mps),
                    float(tracks[g]["height_m"][0])))
                if data:
                    pictures[f"report_height_{safe_name(glider)}.png"] = data
    for picture, data in pictures.items():
        _write(folder / picture, data)
    table = _md_table(rows, PARTIAL_COLUMNS)
    md = "\n".join([f"# Energy report: {name} (partial)", "", "Per glider, what was recovered of the flight.", "",
                     table, ""] + [f"![{p}]({p})\n" for p in pictures])
    parts = [f"<p>{html.escape('Per glider, what was recovered of the flight.')}</p>",
             _html_table(rows, PARTIAL_COLUMNS)] + [page_html.image(p, d) for p, d in pictures.items()]
    return md, page_html.page(f"Energy report: {name} (partial)", parts)


PARTIAL_COLUMNS = [("id", "glider", "{}"), ("outcome", "outcome", "{}"), ("samples", "states recovered", "{}"),
                   ("end_s", "last t s", "{:.1f}"), ("height_m", "last height m", "{:.1f}"),
                   ("flown_m", "flown m", "{:.1f}"), ("planned_m", "planned arc m", "{:.1f}")]


def _attached_scenario(folder: Path) -> Path:
    """The scenario file attached to the run's MCAP, extracted next to it (the run is then self-describing);
    a torn MCAP still has it (attachments are written first)."""
    from soar.record.check import read_messages

    _, attachments, _ = read_messages(folder / "flight.mcap", lambda topic: False)
    for attachment in attachments:
        if attachment.media_type == "application/toml":
            path = folder / f"scenario-{safe_name(Path(attachment.name).name)}"
            path.write_bytes(attachment.data)
            return path
    raise FileNotFoundError(f"{folder / 'flight.mcap'} has no scenario attachment")


def _summary_rows(summary: RunSummary, sections: list[dict]) -> list[dict]:
    rows = []
    for g, s in zip(summary.gliders, sections):
        rows.append({"id": g.id, "outcome": g.outcome, "thesis": g.predicted_cruise_loss_thesis_m,
                     "turn": g.predicted_cruise_loss_turn_aware_m, "air": g.air_relative_cruise_loss_m,
                     "thesis_pct": s["thesis_cruise_err_pct"], "turn_pct": s["turn_aware_cruise_err_pct"],
                     "flown_total": g.flown_height_loss_m, "pred_total": g.predicted_height_loss_m,
                     "pred_total_turn": g.predicted_height_loss_turn_aware_m, "final": g.final_height_m})
    return rows


SUMMARY_COLUMNS = [("id", "glider", "{}"), ("outcome", "outcome", "{}"), ("thesis", "thesis cruise loss m", "{:.1f}"),
                   ("turn", "turn-aware cruise loss m", "{:.1f}"), ("air", "flown air-relative m", "{:.1f}"),
                   ("thesis_pct", "thesis err %", "{:+.1f}"), ("turn_pct", "turn-aware err %", "{:+.1f}"),
                   ("pred_total", "thesis total loss m", "{:.1f}"),
                   ("pred_total_turn", "turn-aware total loss m", "{:.1f}"),
                   ("flown_total", "flown total loss m", "{:.1f}"), ("final", "arrival height m", "{:.1f}")]


def _intro(scenario: Scenario, summary: RunSummary) -> str:
    return (f"Scenario {scenario.name}, aircraft {summary.aircraft}, seed {summary.seed}. Cruise = all but "
            f"circling in thermals; the models predict the air-relative loss (flown loss plus the lift met on the "
            f"way). Planned glide ratio {scenario.planner.glide_ratio:.1f}, cruise {scenario.planner.cruise_speed_mps:.1f} m/s. "
            + DIFFERENCE_SIGN)


CRUISE_NOTE = ("Cruise losses against the still-air models: air-relative (the flown loss plus the lift met), which "
               "strips out the lift and sink met and the wind; the arrival heights above are what counts.")


REPLAN_COLUMNS = [("t_s", "t s", "{:.0f}"), ("glider", "glider", "{}"), ("trigger", "trigger", "{}"),
                  ("before", "before", "{}"), ("after", "after", "{}"),
                  ("predicted_arrival_height_m", "predicted arrival m", "{:.1f}"), ("latency_s", "replan s", "{:.2f}"),
                  ("plan", "plan", "{}")]


def _replan_rows(summary: RunSummary) -> list[dict]:
    return [{**r, "before": " ".join(r["before"]),
             "after": " ".join(r["after"]) + (f" (landing: {r['landing']})" if r.get("landing") else "")}
            for r in summary.replans]


def _md_replans(summary: RunSummary) -> list[str]:
    rows = _replan_rows(summary)
    return ["## Replans", "", "Each replan in flight (dotted on the map: the plan flown after it).", "",
            _md_table(rows, REPLAN_COLUMNS), ""] if rows else []


def _markdown(scenario: Scenario, summary: RunSummary, sections: list[dict]) -> str:
    out = [f"# Energy report: {scenario.name}", "", _intro(scenario, summary), "", "## Arrival heights", "",
           _md_table(_arrival_rows(scenario, summary), ARRIVAL_COLUMNS), "", *_md_air(scenario, summary),
           *_md_replans(summary), *_md_fields(scenario), *_md_separation(summary),
           "![map](report_map.png)", "",
           "## Cruise loss by model", "", CRUISE_NOTE, "", _md_table(_summary_rows(summary, sections), SUMMARY_COLUMNS), ""]
    for g, s in zip(summary.gliders, sections):
        out += [f"## Glider {g.id}", "", f"**Verdict:** {s['verdict']}.", "",
                f"Turn-aware model: {s['turn_aware_cruise_err_pct']:+.1f} % of the flown air-relative cruise loss; "
                f"thesis model: {s['thesis_cruise_err_pct']:+.1f} %.", "",
                f"![height](report_height_{g.id}.png)", ""]
        if s["heights"]:
            out += ["### Heights by leg (the plan's physical model against the flight)", "",
                    _md_table(s["heights"], HEIGHT_COLUMNS), ""]
        out += ["### Legs (cruise models, air-relative)", "", _md_table(s["legs"], LEG_COLUMNS), "",
                "### Thermals", "", _md_table(s["thermals"], THERMAL_COLUMNS) if s["thermals"] else "none", "",
                "### Decisions", "", _md_table(g.decisions, DECISION_COLUMNS) if g.decisions else "none", "",
                f"### Causes of the difference from the {_reference(s)} (flown - predicted, m of height)", "",
                "\n".join(f"- {k}: {v:+.1f}" for k, v in s["causes"].items()), ""]
    return "\n".join(out)


def _md_separation(summary: RunSummary) -> list[str]:
    rows = _separation_rows(summary)
    return ["## Separation", "", SEPARATION_NOTE, "", _md_table(rows, SEPARATION_COLUMNS), ""] if rows else []


def _md_fields(scenario: Scenario) -> list[str]:
    rows = _field_rows(scenario)
    return ["## Landing fields", "", FIELD_NOTE, "", _md_table(rows, FIELD_COLUMNS), ""] if rows else []


def _md_air(scenario: Scenario, summary: RunSummary) -> list[str]:
    rows = _air_rows(scenario, summary)
    return ["## Thermals: forecast, actual and found", "", AIR_NOTE, "", _md_table(rows, AIR_COLUMNS), ""] if rows else []


def _reference(section: dict) -> str:
    return "plan's predicted arrival" if section["heights"] else "thesis prediction"


def _html_air(scenario: Scenario, summary: RunSummary) -> list[str]:
    rows = _air_rows(scenario, summary)
    return ["<h3>Thermals: forecast, actual and found</h3>", f"<p>{html.escape(AIR_NOTE)}</p>",
            _html_table(rows, AIR_COLUMNS)] if rows else []


def _html(scenario: Scenario, summary: RunSummary, sections: list[dict], pictures: dict) -> str:
    """Summary (a card per glider, the arrival heights) first, then the map and height profiles, then each
    glider's tables."""
    def card(g: dict, s: dict) -> str:
        lines = [f"<b>Verdict:</b> {html.escape(s['verdict'])}.",
                 f"Turn-aware model: {s['turn_aware_cruise_err_pct']:+.1f} % of the flown air-relative cruise loss; "
                 f"thesis model: {s['thesis_cruise_err_pct']:+.1f} %."]
        return page_html.card(f"Glider {g.id}: {g.outcome}", f"arrival {g.final_height_m:.1f} m", lines,
                              g.outcome == "goal" and g.final_height_m >= scenario.planner.reserve_m)

    figures = [page_html.figure("report_map.png", pictures["report_map.png"],
                                "Planned routes and flown tracks over the updraft field")]
    figures += [page_html.figure(f"report_height_{g.id}.png", pictures[f"report_height_{g.id}.png"],
                                 f"Glider {g.id}: height against planned arc length") for g in summary.gliders]
    parts = [f'<p class="intro">{html.escape(_intro(scenario, summary))}</p>', "<h2>Summary</h2>",
             '<div class="cards">' + "".join(card(g, s) for g, s in zip(summary.gliders, sections)) + "</div>",
             "<h3>Arrival heights</h3>", _html_table(_arrival_rows(scenario, summary), ARRIVAL_COLUMNS),
             *_html_air(scenario, summary),
             *(["<h3>Replans</h3>", _html_table(_replan_rows(summary), REPLAN_COLUMNS)] if _replan_rows(summary) else []),
             *(["<h3>Landing fields</h3>", f"<p>{html.escape(FIELD_NOTE)}</p>",
                _html_table(_field_rows(scenario), FIELD_COLUMNS)] if scenario.landing_fields else []),
             *(["<h3>Separation</h3>", f"<p>{html.escape(SEPARATION_NOTE)}</p>",
                _html_table(_separation_rows(summary), SEPARATION_COLUMNS)] if _separation_rows(summary) else []),
             "<h2>Map and height profiles</h2>", '<div class="figs">' + "".join(figures) + "</div>",
             "<h2>Cruise loss by model</h2>", f"<p>{html.escape(CRUISE_NOTE)}</p>",
             _html_table(_summary_rows(summary, sections), SUMMARY_COLUMNS)]
    for g, s in zip(summary.gliders, sections):
        causes = "".join(f"<li>{html.escape(k)}: {v:+.1f}</li>" for k, v in s["causes"].items())
        parts.append(f"<h2>Glider {html.escape(g.id)}</h2>")
        if s["heights"]:
            parts += ["<h3>Heights by leg (the plan's physical model against the flight)</h3>",
                      _html_table(s["heights"], HEIGHT_COLUMNS)]
        parts += ["<h3>Legs (cruise models, air-relative)</h3>", _html_table(s["legs"], LEG_COLUMNS),
                  "<h3>Thermals</h3>", _html_table(s["thermals"], THERMAL_COLUMNS) if s["thermals"] else "<p>none</p>",
                  "<h3>Decisions</h3>", _html_table(g.decisions, DECISION_COLUMNS) if g.decisions else "<p>none</p>",
                  f"<h3>Causes of the difference from the {_reference(s)} (flown - predicted, m of height)</h3>",
                  f"<ul>{causes}</ul>"]
    return page_html.page(f"Energy report: {scenario.name}", parts)
