"""Planner-versus-physics energy report (``soar report DIR``): ``DIR/report.md`` and a self-contained
``DIR/report.html`` (pictures embedded), built from the run's files only — plan.json, summary.json and the
flight.mcap (the flown states are read back from the MCAP), so it works on any recorded run.

Energy bookkeeping, per glider and per leg (cruise = everything but circling in thermals):
* thesis model: planned arc length / planned glide ratio (straight glide, gains at thermals);
* turn-aware model (``sim.energy.TurnAwareModel``): the measured polar's sink at the bank each PH curve's
  curvature needs, integrated along the curve;
* flown: the height lost in cruise, the lift the air gave on the way (integral of the updraft felt), and their sum,
  the air-relative loss that both models predict.
"""
from __future__ import annotations

import base64
import html
import io
import json
import math
from pathlib import Path

import numpy as np

from planner.scenario import Scenario, load_scenario
from planner.aircraft_data import load_polar
from sim.energy import PlanEnergyModel, TurnAwareModel, cruise_steps, height_budget
from sim.flight import RECORD_FIELDS
from sim.record.check import json_decoder_factory
from sim.record.mcap_log import planned_route_3d
from sim.thermals import ThermalField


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


def leg_rows(scenario: Scenario, epp: dict, track: dict, turn_aware: TurnAwareModel) -> list[dict]:
    """The per-leg table: estimates of both models against what was flown on that leg."""
    glide = scenario.planner.glide_ratio
    mode, leg, t = track["mode"], track["leg"], track["t"]
    xy = track["x"] + 1j * track["y"]
    cruise = cruise_steps(track)
    out = []
    for j, planned in enumerate(epp["legs"]):
        step = (leg[1:] == j) & (leg[:-1] == j) & cruise
        flown, lift = height_budget(track, step)
        air = flown + lift
        thesis, turning = planned["arc_length_m"] / glide, turn_aware.leg_loss(planned["control_points"])
        on_leg = (leg == j) & (mode != 1)
        out.append({
            "leg": f"{planned['from']} → {planned['to']}", "straight_m": planned["straight_line_m"],
            "planned_m": planned["arc_length_m"], "flown_m": float(np.sum(np.abs(np.diff(xy))[step])),
            "thesis_m": thesis, "turn_aware_m": turning, "flown_loss_m": flown, "lift_m": lift, "air_loss_m": air,
            "thesis_err_m": thesis - air, "thesis_err_pct": _pct(thesis, air),
            "turn_err_m": turning - air, "turn_err_pct": _pct(turning, air),
            "xtrack_max_m": float(np.nanmax(np.abs(track["cross_track_m"][on_leg]))) if on_leg.any() else 0.0,
            "time_s": float(np.sum(np.diff(t)[step]))})
    return out


def _pct(predicted: float, flown: float) -> float:
    return 100.0 * (predicted - flown) / flown if flown else math.nan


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


# --- pictures ------------------------------------------------------------------------------------------
def _png(fig) -> bytes:
    from sim.pictures import plt

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100, bbox_inches="tight")
    plt.close(fig)
    return buffer.getvalue()


def map_picture(scenario: Scenario, document: dict, tracks: dict, air: ThermalField, reached: set) -> bytes:
    from sim.pictures import plt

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
    for k, g in enumerate(document["epp"]["gliders"]):
        route = planned_route_3d(g, PlanEnergyModel(scenario, g), 0.0)
        ax.plot(route[:, 0], route[:, 1], "--", color=f"C{k}", lw=1.2, label=f"{g['id']} planned")
        if g["id"] in tracks:
            ax.plot(tracks[g["id"]]["x"], tracks[g["id"]]["y"], "-", color=f"C{k}", lw=1.6, label=f"{g['id']} flown")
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
    return _png(fig)


def turn_aware_profile(epp: dict, turn_aware: TurnAwareModel) -> tuple[np.ndarray, np.ndarray]:
    """(s, cumulative cruise loss) of the turn-aware model along the whole planned route."""
    s_parts, loss_parts, s0, loss0 = [], [], 0.0, 0.0
    for leg in epp["legs"]:
        s, loss = turn_aware.leg_profile(leg["control_points"])
        s_parts.append(s0 + s)
        loss_parts.append(loss0 + loss)
        s0, loss0 = s0 + leg["arc_length_m"], loss0 + loss[-1]
    return np.concatenate(s_parts), np.concatenate(loss_parts)


def height_picture(scenario: Scenario, epp: dict, track: dict, turn_aware: TurnAwareModel, start: float) -> bytes:
    """Height against planned arc length: thesis prediction, turn-aware prediction and flight."""
    from sim.pictures import plt

    plan = PlanEnergyModel(scenario, epp)
    s, turning_loss = turn_aware_profile(epp, turn_aware)
    gains = np.array([plan.gained_by(x - 1e-6) for x in s])
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.plot(s, start - s / plan.glide_ratio + gains, "--", label="thesis model (straight glide at the planned L/D)")
    ax.plot(s, start - turning_loss + gains, "-.", label="turn-aware model (measured polar, bank from curvature)")
    ax.plot(track["s_m"], track["height_m"], "-", lw=1.5, label="flown (JSBSim)")
    ax.set_xlabel("planned arc length s [m]")
    ax.set_ylabel("height above ground [m]")
    ax.set_title(f"{epp['id']}: height against planned arc length")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _png(fig)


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
                   ("exit_height_m", "exit m", "{:.1f}"), ("left_because", "left because", "{}")]


def _cells(row: dict, columns) -> list[str]:
    return [fmt.format(row[key]) if row[key] is not None else "-" for key, _, fmt in columns]


def _md_table(rows: list[dict], columns) -> str:
    head = "| " + " | ".join(name for _, name, _ in columns) + " |"
    rule = "|" + "---|" * len(columns)
    return "\n".join([head, rule] + ["| " + " | ".join(_cells(r, columns)) + " |" for r in rows])


def _html_table(rows: list[dict], columns) -> str:
    head = "".join(f"<th>{html.escape(name)}</th>" for _, name, _ in columns)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in _cells(r, columns)) + "</tr>"
                   for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def glider_section(scenario, epp, glider, track, turn_aware, wind) -> dict:
    legs = leg_rows(scenario, epp, track, turn_aware)
    text, causes = verdict(scenario, glider, turn_aware, wind)
    air = glider["air_relative_cruise_loss_m"]
    return {
        "id": glider["id"], "legs": legs, "verdict": text, "causes": causes,
        "thesis_cruise_err_pct": _pct(glider["predicted_cruise_loss_thesis_m"], air),
        "turn_aware_cruise_err_pct": _pct(glider["predicted_cruise_loss_turn_aware_m"], air),
        "height_png": height_picture(scenario, epp, track, turn_aware, glider["start_height_m"]),
    }


def build_report(folder: str | Path, scenario_path: str | Path | None = None) -> tuple[Path, Path]:
    """Write report.md (with its PNGs beside it) and a self-contained report.html for a run folder."""
    folder = Path(folder)
    document = json.loads((folder / "plan.json").read_text())
    summary = json.loads((folder / "summary.json").read_text())
    scenario_file = Path(scenario_path) if scenario_path else _attached_scenario(folder)
    scenario, air = load_scenario(scenario_file), ThermalField.from_scenario(scenario_file)
    tracks = read_states(folder / "flight.mcap")
    turn_aware = TurnAwareModel(load_polar(scenario.aircraft), scenario.planner.cruise_speed_mps)
    wind = bool(np.any(air.wind))
    reached = {i for g in summary["gliders"] for i in g["interest_points_reached"]}
    epp = {g["id"]: g for g in document["epp"]["gliders"]}
    sections = [glider_section(scenario, epp[g["id"]], g, tracks[g["id"]], turn_aware, wind)
                for g in summary["gliders"]]
    pictures = {"report_map.png": map_picture(scenario, document, tracks, air, reached)}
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


def _markdown(scenario: Scenario, summary: dict, sections: list[dict]) -> str:
    """Summary (table and each glider's verdict) first, then the pictures, then each glider's tables."""
    out = [f"# Energy report: {scenario.name}", "", _intro(scenario, summary), "", "## Summary", "",
           _md_table(_summary_rows(summary, sections), SUMMARY_COLUMNS), ""]
    for g, s in zip(summary["gliders"], sections):
        out += [f"- {g['id']}: **Verdict:** {s['verdict']}. Turn-aware model: {s['turn_aware_cruise_err_pct']:+.1f} % "
                f"of the flown air-relative cruise loss; thesis model: {s['thesis_cruise_err_pct']:+.1f} %."]
    out += ["", "## Map and height profiles", "", "![map](report_map.png)", ""]
    out += [f"![height {g['id']}](report_height_{g['id']}.png)" for g in summary["gliders"]]
    for g, s in zip(summary["gliders"], sections):
        out += ["", f"## Glider {g['id']}", "", "### Legs", "", _md_table(s["legs"], LEG_COLUMNS), "",
                "### Thermals", "", _md_table(g["thermals"], THERMAL_COLUMNS) if g["thermals"] else "none", "",
                "### Causes of the difference from the thesis prediction (m of height)", "",
                "\n".join(f"- {k}: {v:+.1f}" for k, v in s["causes"].items())]
    return "\n".join(out) + "\n"


#: laptop-first (1366x768): one readable column, pictures side by side when they fit, wide tables scroll
STYLE = ("*{box-sizing:border-box}body{font:15px/1.45 system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;"
         "color:#1d232b;background:#f6f7f9;margin:0}main{max-width:1320px;margin:0 auto;padding:18px 24px 40px}"
         "h1{font-size:26px;margin:0 0 4px}h2{font-size:20px;margin:28px 0 10px;border-bottom:2px solid #dde1e7;"
         "padding-bottom:4px}h3{font-size:16px;margin:18px 0 6px}.intro{color:#4a5563;margin:0 0 12px;max-width:90ch}"
         ".cards{display:grid;grid-template-columns:repeat(auto-fit,minmax(280px,1fr));gap:12px;margin:10px 0}"
         ".card{background:#fff;border:1px solid #dde1e7;border-left:6px solid #2e9d57;border-radius:6px;"
         "padding:10px 14px}.card.bad{border-left-color:#c8382c}.card h3{margin:0 0 4px}.card .big{font-size:22px;"
         "font-weight:600;margin:2px 0}.card p{margin:4px 0}.figs{display:grid;grid-template-columns:"
         "repeat(auto-fit,minmax(540px,1fr));gap:14px}figure{margin:0;background:#fff;border:1px solid #dde1e7;"
         "border-radius:6px;padding:8px}figcaption{font-size:13px;color:#4a5563;margin-top:4px}"
         "img{display:block;max-width:100%;height:auto;margin:0 auto}.scroll{overflow-x:auto;width:fit-content;max-width:100%;"
         "background:#fff;border:1px solid #dde1e7;border-radius:6px;margin:6px 0 10px}"
         "table{border-collapse:collapse;font-size:13px;font-variant-numeric:tabular-nums}td{white-space:nowrap}"
         "td,th{border-bottom:1px solid #e6e9ee;padding:4px 7px;text-align:right}th{background:#eef1f5;"
         "vertical-align:bottom;font-weight:600}td:first-child,th:first-child{text-align:left}tbody tr:nth-child(even){"
         "background:#fafbfc}ul{margin:6px 0}")


def _html(scenario: Scenario, summary: dict, sections: list[dict], pictures: dict) -> str:
    """Summary (verdict cards, summary table) first, then the map and height profiles, then each glider's
    tables; self-contained (pictures embedded), no script."""
    def scroll(table: str) -> str:
        return f'<div class="scroll">{table}</div>'

    def card(g: dict, s: dict) -> str:
        ok = g["outcome"] == "goal"
        return (f'<div class="card{"" if ok else " bad"}"><h3>Glider {html.escape(g["id"])}: '
                f'{html.escape(g["outcome"])}</h3><p class="big">arrival {g["final_height_m"]:.1f} m</p>'
                f"<p><b>Verdict:</b> {html.escape(s['verdict'])}.</p>"
                f"<p>Turn-aware model: {s['turn_aware_cruise_err_pct']:+.1f} % of the flown air-relative cruise "
                f"loss; thesis model: {s['thesis_cruise_err_pct']:+.1f} %.</p></div>")

    def figure(name, caption):
        data = base64.b64encode(pictures[name]).decode()
        return (f'<figure><img alt="{name}" src="data:image/png;base64,{data}">'
                f"<figcaption>{html.escape(caption)}</figcaption></figure>")

    parts = [f"<h1>Energy report: {html.escape(scenario.name)}</h1>",
             f'<p class="intro">{html.escape(_intro(scenario, summary))}</p>', "<h2>Summary</h2>",
             '<div class="cards">' + "".join(card(g, s) for g, s in zip(summary["gliders"], sections)) + "</div>",
             scroll(_html_table(_summary_rows(summary, sections), SUMMARY_COLUMNS)),
             "<h2>Map and height profiles</h2>", '<div class="figs">',
             figure("report_map.png", "Planned routes and flown tracks over the updraft field")]
    parts += [figure(f"report_height_{g['id']}.png", f"Glider {g['id']}: height against planned arc length")
              for g in summary["gliders"]]
    parts.append("</div>")
    for g, s in zip(summary["gliders"], sections):
        causes = "".join(f"<li>{html.escape(k)}: {v:+.1f}</li>" for k, v in s["causes"].items())
        parts += [f"<h2>Glider {html.escape(g['id'])}</h2>", "<h3>Legs</h3>",
                  scroll(_html_table(s["legs"], LEG_COLUMNS)), "<h3>Thermals</h3>",
                  scroll(_html_table(g["thermals"], THERMAL_COLUMNS)) if g["thermals"] else "<p>none</p>",
                  "<h3>Causes of the difference from the thesis prediction (m of height)</h3>", f"<ul>{causes}</ul>"]
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>Energy report: "
            f"{html.escape(scenario.name)}</title><style>{STYLE}</style></head><body><main>\n" + "\n".join(parts)
            + "\n</main></body></html>\n")
