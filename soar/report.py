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
from pathlib import Path

import numpy as np

from planner.air import ThermalField
from planner.aircraft import load_polar
from planner.energy import PlanEnergyModel, TurnAwareModel
from planner.plans import Plan, read_plan
from planner.prediction import height_profile
from planner.routes import GliderRoute
from planner.scenario import Scenario, load_scenario
from sim.modes import Mode
from sim.records import RECORD_FIELDS, cruise_steps, height_budget
from soar import html as page_html
from soar.pictures import png_bytes
from soar.record.check import json_decoder_factory
from soar.record.common import planned_route_3d
from soar.summary import percent_error


def read_states(mcap_path: Path) -> dict[str, dict[str, np.ndarray]]:
    """The flown state records of every glider, from the MCAP's ``/glider/<id>/state`` channels."""
    from mcap.reader import make_reader

    rows: dict[str, list] = {}
    with open(mcap_path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[json_decoder_factory()])
        for _, channel, _, state in reader.iter_decoded_messages(log_time_order=False):
            if channel.topic.endswith("/state"):
                glider = channel.topic.split("/")[2]
                rows.setdefault(glider, []).append([np.nan if state[k] is None else
                                                    (state["mode_code"] if k == "mode" else state[k])
                                                    for k in RECORD_FIELDS])
    return {g: {k: np.array(r, dtype=float)[:, i] for i, k in enumerate(RECORD_FIELDS)} for g, r in rows.items()}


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
        on_leg = (leg == j) & (mode != Mode.THERMAL)
        out.append({
            "leg": f"{planned.start_id} → {planned.end_id}", "straight_m": planned.straight_line_m,
            "planned_m": planned.arc_length_m, "flown_m": float(np.sum(np.abs(np.diff(xy))[step])),
            "thesis_m": thesis, "turn_aware_m": turning, "flown_loss_m": flown, "lift_m": lift, "air_loss_m": air,
            "thesis_err_m": thesis - air, "thesis_err_pct": percent_error(thesis, air),
            "turn_err_m": turning - air, "turn_err_pct": percent_error(turning, air),
            "xtrack_max_m": float(np.nanmax(np.abs(track["cross_track_m"][on_leg]))) if on_leg.any() else 0.0,
            "time_s": float(np.sum(np.diff(t)[step]))})
    return out


def verdict(scenario: Scenario, glider: dict, turn_aware: TurnAwareModel, wind: bool) -> tuple[str, dict]:
    """Did the energy hold, and what made the thesis prediction differ from the flight (largest term wins)."""
    thesis_cruise = glider["predicted_cruise_loss_thesis_m"]
    straight = glider["planned_arc_m"] * turn_aware.straight_loss_per_metre()
    causes = {
        "glide ratio (planned against the measured polar)": straight - thesis_cruise,
        "turning sink": glider["predicted_cruise_loss_turn_aware_m"] - straight,
        "lift and sink met en route": -glider["lift_en_route_m"],
        "thermal gains (achieved against planned)": -sum(t["achieved_gain_m"] - t["planned_gain_m"]
                                                          for t in glider["thermals"]),
    }
    explained = glider["predicted_height_loss_m"] + sum(causes.values())
    causes["wind" if wind else "tracking and the rest"] = glider["flown_height_loss_m"] - explained
    dominant = max(causes, key=lambda k: abs(causes[k]))
    margin = glider["final_height_m"] - scenario.planner.reserve_m
    held = glider["outcome"] == "goal" and margin >= 0
    text = (f"{'held' if held else 'did NOT hold'}: {glider['outcome']}, arrival {glider['final_height_m']:.1f} m "
            f"({margin:+.1f} m against the {scenario.planner.reserve_m:.0f} m reserve); the largest cause of the "
            f"difference from the thesis prediction is {dominant} ({causes[dominant]:+.1f} m)")
    return text, causes


def flown_legs(route: GliderRoute, track: dict, glider: dict) -> list[dict]:
    """Height at the start and end of each leg as flown (a leg into a thermal ends at its entry, the next starts
    at its exit), with the leg's time and the lift the air gave on it; legs never reached are left out."""
    mode, leg, h, t, w = track["mode"], track["leg"], track["height_m"], track["t"], track["updraft_mps"]
    visits = {v["id"]: v for v in glider["thermals"]}
    rows, height = [], glider["start_height_m"]
    for j, planned in enumerate(route.legs):
        on = (leg == j) & (mode != Mode.THERMAL)
        if not on.any() or height is None:
            break
        later = np.flatnonzero(leg > j)
        if planned.end_id in visits:
            end, after = visits[planned.end_id]["entry_height_m"], visits[planned.end_id]["exit_height_m"]
        elif len(later):
            end = after = float(h[later[0]])
        else:
            end, after = glider["final_height_m"], None
        steps = on[1:] & on[:-1]
        rows.append({"start_m": height, "end_m": end, "time_s": float(np.sum(np.diff(t)[steps])),
                     "lift_m": float(np.sum((0.5 * (w[1:] + w[:-1]) * np.diff(t))[steps]))})
        height = after
    return rows


def height_rows(route: GliderRoute, track: dict, glider: dict) -> list[dict]:
    """The per-leg heights table: the plan's prediction (physical model) against the flight."""
    rows = []
    for planned, flown, predicted in zip(route.legs, flown_legs(route, track, glider), route.prediction.legs):
        loss = flown["start_m"] - flown["end_m"]
        rows.append({"leg": f"{planned.start_id} -> {planned.end_id}", "airspeed": predicted.airspeed_mps,
                     "pred_time": predicted.time_s, "time": flown["time_s"],
                     "pred_loss": predicted.height_loss_m, "loss": loss, "diff": predicted.height_loss_m - loss,
                     "pred_lift": predicted.lift_m, "lift": flown["lift_m"]})
    return rows


def height_verdict(scenario: Scenario, route: GliderRoute, glider: dict, legs: list[dict]) -> tuple[str, dict]:
    """Did the predicted heights hold, and which leg or climb made the arrival differ most from the plan."""
    predicted = route.prediction
    causes = {f"cruise on leg {r['leg']}": r["diff"] for r in legs}
    for t in glider["thermals"]:
        expected = predicted.thermal(t["id"]).gain_m if any(p.id == t["id"] for p in predicted.thermals) else 0.0
        causes[f"climb in {t['id']} (achieved against predicted gain)"] = t["achieved_gain_m"] - expected
    difference = glider["final_height_m"] - predicted.arrival_height_m
    causes["where the flight stopped, and the rest"] = difference - sum(causes.values())
    dominant = max(causes, key=lambda k: abs(causes[k]))
    margin = glider["final_height_m"] - scenario.planner.reserve_m
    held = glider["outcome"] == "goal" and margin >= 0
    text = (f"{'held' if held else 'did NOT hold'}: {glider['outcome']}, arrival {glider['final_height_m']:.1f} m "
            f"({margin:+.1f} m against the {scenario.planner.reserve_m:.0f} m reserve) where the plan predicted "
            f"{predicted.arrival_height_m:.1f} m (flown - predicted {difference:+.1f} m); the largest cause is "
            f"{dominant} ({causes[dominant]:+.1f} m)")
    return text, causes


# --- pictures ------------------------------------------------------------------------------------------
def map_picture(scenario: Scenario, plan: Plan, tracks: dict, air: ThermalField, reached: set) -> bytes:
    from soar.pictures import plt

    heights = np.concatenate([t["height_m"] for t in tracks.values()])
    z = float(np.median(heights)) if len(heights) else 100.0
    pts = np.concatenate([np.c_[t["x"], t["y"]] for t in tracks.values()] +
                         [np.array([w.at for w in scenario.waypoints]).reshape(-1, 2)])
    lo, hi = pts.min(axis=0) - 300, pts.max(axis=0) + 300
    X, Y = np.meshgrid(np.linspace(lo[0], hi[0], 300), np.linspace(lo[1], hi[1], 300))
    W = air.updraft(X, Y, np.full_like(X, z))
    fig, ax = plt.subplots(figsize=(10, 7))
    limit = max(float(np.abs(W).max()), 0.1)
    image = ax.pcolormesh(X, Y, W, cmap="RdBu_r", vmin=-limit, vmax=limit, shading="auto", alpha=0.6)
    fig.colorbar(image, ax=ax, label=f"updraft at {z:.0f} m [m/s]")
    for k, g in enumerate(plan.routes.gliders):
        route = planned_route_3d(g, PlanEnergyModel(scenario, g), 0.0)
        ax.plot(route[:, 0], route[:, 1], "--", color=f"C{k}", lw=1.2, label=f"{g.id} planned")
        if g.id in tracks:
            ax.plot(tracks[g.id]["x"], tracks[g.id]["y"], "-", color=f"C{k}", lw=1.6, label=f"{g.id} flown")
    for p in scenario.interest_points:
        ax.scatter(*p.at, marker="s", s=90, facecolors="none", edgecolors="green" if p.id in reached else "red")
        ax.annotate(f"{p.id} ({'reached' if p.id in reached else 'missed'})", p.at, xytext=(6, 6),
                    textcoords="offset points", fontsize=8)
    for t in scenario.thermals:
        ax.scatter(*t.at, marker="D", s=90, facecolors="none", edgecolors="darkorange")
        ax.annotate(t.id, t.at, xytext=(6, -10), textcoords="offset points", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{scenario.name}: planned routes and flown tracks")
    return png_bytes(fig)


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
                  ("loss", "flown loss m", "{:.1f}"), ("diff", "predicted - flown m", "{:+.1f}"),
                  ("pred_lift", "predicted lift m", "{:.1f}"), ("lift", "lift met m", "{:.1f}")]
ARRIVAL_COLUMNS = [("id", "glider", "{}"), ("start", "start m", "{:.1f}"), ("predicted", "predicted arrival m", "{:.1f}"),
                   ("flown", "flown arrival m", "{:.1f}"), ("difference", "flown - predicted m", "{:+.1f}"),
                   ("margin", "above the reserve m", "{:+.1f}"), ("outcome", "outcome", "{}"),
                   ("model", "plan's energy model", "{}")]


def _cells(row: dict, columns) -> list[str]:
    return [fmt.format(row[key]) if row.get(key) is not None else "-" for key, _, fmt in columns]


def _arrival_rows(scenario: Scenario, summary: dict) -> list[dict]:
    return [{"id": g["id"], "start": g["start_height_m"], "predicted": g["predicted_arrival_height_m"],
             "flown": g["final_height_m"], "difference": g["final_height_m"] - g["predicted_arrival_height_m"],
             "margin": g["final_height_m"] - scenario.planner.reserve_m, "outcome": g["outcome"],
             "model": g.get("energy_model", "thesis")} for g in summary["gliders"]]


def _thermal_rows(route: GliderRoute, glider: dict) -> list[dict]:
    """The flown thermals, with the plan's prediction of each beside it (physical model)."""
    predicted = {t.id: t for t in route.prediction.thermals} if route.prediction is not None else {}
    rows = []
    for t in glider["thermals"]:
        p = predicted.get(t["id"])
        rows.append(t | ({"predicted_entry_m": p.entry_height_m, "predicted_climb_mps": p.climb_mps,
                          "predicted_time_s": p.time_s} if p else {}))
    return rows


def _md_table(rows: list[dict], columns) -> str:
    head = "| " + " | ".join(name for _, name, _ in columns) + " |"
    rule = "|" + "---|" * len(columns)
    return "\n".join([head, rule] + ["| " + " | ".join(_cells(r, columns)) + " |" for r in rows])


def _html_table(rows: list[dict], columns) -> str:
    return page_html.table([name for _, name, _ in columns],
                           [[html.escape(c) for c in _cells(r, columns)] for r in rows])


def glider_section(scenario, route: GliderRoute, glider, track, turn_aware, wind) -> dict:
    legs = leg_rows(scenario, route, track, turn_aware)
    heights = height_rows(route, track, glider) if route.prediction is not None else []
    text, causes = (height_verdict(scenario, route, glider, heights) if route.prediction is not None
                    else verdict(scenario, glider, turn_aware, wind))
    air = glider["air_relative_cruise_loss_m"]
    return {
        "id": glider["id"], "legs": legs, "heights": heights, "verdict": text, "causes": causes,
        "thermals": _thermal_rows(route, glider),
        "thesis_cruise_err_pct": percent_error(glider["predicted_cruise_loss_thesis_m"], air),
        "turn_aware_cruise_err_pct": percent_error(glider["predicted_cruise_loss_turn_aware_m"], air),
        "height_png": height_picture(scenario, route, track, turn_aware, glider["start_height_m"]),
    }


def build_report(folder: str | Path, scenario_path: str | Path | None = None) -> tuple[Path, Path]:
    """Write report.md (with its PNGs beside it) and a self-contained report.html for a run folder."""
    folder = Path(folder)
    plan = read_plan(folder / "plan.json")
    summary = json.loads((folder / "summary.json").read_text())
    scenario_file = Path(scenario_path) if scenario_path else _attached_scenario(folder)
    scenario = load_scenario(scenario_file)
    air = ThermalField.of(scenario)
    tracks = read_states(folder / "flight.mcap")
    turn_aware = TurnAwareModel(load_polar(scenario.aircraft), scenario.planner.cruise_speed_mps)
    wind = bool(np.any(air.wind))
    reached = {i for g in summary["gliders"] for i in g["interest_points_reached"]}
    sections = [glider_section(scenario, plan.route(g["id"]), g, tracks[g["id"]], turn_aware, wind)
                for g in summary["gliders"]]
    pictures = {"report_map.png": map_picture(scenario, plan, tracks, air, reached)}
    pictures |= {f"report_height_{s['id']}.png": s["height_png"] for s in sections}
    for name, data in pictures.items():
        (folder / name).write_bytes(data)
    md, page = _markdown(scenario, summary, sections), _html(scenario, summary, sections, pictures)
    (folder / "report.md").write_text(md, encoding="utf-8")
    (folder / "report.html").write_text(page, encoding="utf-8")
    return folder / "report.md", folder / "report.html"


def _attached_scenario(folder: Path) -> Path:
    """The scenario file attached to the run's MCAP, extracted next to it (the run is then self-describing)."""
    from mcap.reader import make_reader

    with open(folder / "flight.mcap", "rb") as f:
        for attachment in make_reader(f).iter_attachments():
            if attachment.media_type == "application/toml":
                path = folder / f"scenario-{attachment.name}"
                path.write_bytes(attachment.data)
                return path
    raise FileNotFoundError(f"{folder / 'flight.mcap'} has no scenario attachment")


def _summary_rows(summary: dict, sections: list[dict]) -> list[dict]:
    rows = []
    for g, s in zip(summary["gliders"], sections):
        rows.append({"id": g["id"], "outcome": g["outcome"], "thesis": g["predicted_cruise_loss_thesis_m"],
                     "turn": g["predicted_cruise_loss_turn_aware_m"], "air": g["air_relative_cruise_loss_m"],
                     "thesis_pct": s["thesis_cruise_err_pct"], "turn_pct": s["turn_aware_cruise_err_pct"],
                     "flown_total": g["flown_height_loss_m"], "pred_total": g["predicted_height_loss_m"],
                     "pred_total_turn": g["predicted_height_loss_turn_aware_m"], "final": g["final_height_m"]})
    return rows


SUMMARY_COLUMNS = [("id", "glider", "{}"), ("outcome", "outcome", "{}"), ("thesis", "thesis cruise loss m", "{:.1f}"),
                   ("turn", "turn-aware cruise loss m", "{:.1f}"), ("air", "flown air-relative m", "{:.1f}"),
                   ("thesis_pct", "thesis err %", "{:+.1f}"), ("turn_pct", "turn-aware err %", "{:+.1f}"),
                   ("pred_total", "thesis total loss m", "{:.1f}"),
                   ("pred_total_turn", "turn-aware total loss m", "{:.1f}"),
                   ("flown_total", "flown total loss m", "{:.1f}"), ("final", "arrival height m", "{:.1f}")]


def _intro(scenario: Scenario, summary: dict) -> str:
    return (f"Scenario {scenario.name}, aircraft {summary['aircraft']}, seed {summary['seed']}. Cruise = all but "
            f"circling in thermals; the models predict the air-relative loss (flown loss plus the lift met on the "
            f"way). Planned glide ratio {scenario.planner.glide_ratio:.1f}, cruise {scenario.planner.cruise_speed_mps:.1f} m/s.")


CRUISE_NOTE = ("Cruise losses against the still-air models: air-relative (the flown loss plus the lift met), which "
               "strips out the lift and sink met and the wind; the arrival heights above are what counts.")


def _markdown(scenario: Scenario, summary: dict, sections: list[dict]) -> str:
    out = [f"# Energy report: {scenario.name}", "", _intro(scenario, summary), "", "## Arrival heights", "",
           _md_table(_arrival_rows(scenario, summary), ARRIVAL_COLUMNS), "", "![map](report_map.png)", "",
           "## Cruise loss by model", "", CRUISE_NOTE, "", _md_table(_summary_rows(summary, sections), SUMMARY_COLUMNS), ""]
    for g, s in zip(summary["gliders"], sections):
        out += [f"## Glider {g['id']}", "", f"**Verdict:** {s['verdict']}.", "",
                f"Turn-aware model: {s['turn_aware_cruise_err_pct']:+.1f} % of the flown air-relative cruise loss; "
                f"thesis model: {s['thesis_cruise_err_pct']:+.1f} %.", "",
                f"![height](report_height_{g['id']}.png)", ""]
        if s["heights"]:
            out += ["### Heights by leg (the plan's physical model against the flight)", "",
                    _md_table(s["heights"], HEIGHT_COLUMNS), ""]
        out += ["### Legs (cruise models, air-relative)", "", _md_table(s["legs"], LEG_COLUMNS), "",
                "### Thermals", "", _md_table(s["thermals"], THERMAL_COLUMNS) if s["thermals"] else "none", "",
                f"### Causes of the difference from the {_reference(s)} (m of height)", "",
                "\n".join(f"- {k}: {v:+.1f}" for k, v in s["causes"].items()), ""]
    return "\n".join(out)


def _reference(section: dict) -> str:
    return "plan's predicted arrival" if section["heights"] else "thesis prediction"


def _html(scenario: Scenario, summary: dict, sections: list[dict], pictures: dict) -> str:
    def img(name):
        return page_html.image(name, pictures[name])

    parts = [f"<p>{html.escape(_intro(scenario, summary))}</p>", "<h2>Arrival heights</h2>",
             _html_table(_arrival_rows(scenario, summary), ARRIVAL_COLUMNS), img("report_map.png"),
             "<h2>Cruise loss by model</h2>", f"<p>{html.escape(CRUISE_NOTE)}</p>",
             _html_table(_summary_rows(summary, sections), SUMMARY_COLUMNS)]
    for g, s in zip(summary["gliders"], sections):
        causes = "".join(f"<li>{html.escape(k)}: {v:+.1f}</li>" for k, v in s["causes"].items())
        parts += [f"<h2>Glider {html.escape(g['id'])}</h2>",
                  f"<p><b>Verdict:</b> {html.escape(s['verdict'])}.</p>",
                  f"<p>Turn-aware model: {s['turn_aware_cruise_err_pct']:+.1f} % of the flown air-relative cruise "
                  f"loss; thesis model: {s['thesis_cruise_err_pct']:+.1f} %.</p>", img(f"report_height_{g['id']}.png")]
        if s["heights"]:
            parts += ["<h3>Heights by leg (the plan's physical model against the flight)</h3>",
                      _html_table(s["heights"], HEIGHT_COLUMNS)]
        parts += ["<h3>Legs (cruise models, air-relative)</h3>", _html_table(s["legs"], LEG_COLUMNS),
                  "<h3>Thermals</h3>", _html_table(s["thermals"], THERMAL_COLUMNS) if s["thermals"] else "<p>none</p>",
                  f"<h3>Causes of the difference from the {_reference(s)} (m of height)</h3>", f"<ul>{causes}</ul>"]
    return page_html.page(f"Energy report: {scenario.name}", parts)
