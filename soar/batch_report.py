"""The batch report (``DIR/batch-report.md`` / ``.html``): success rate, distributions of the energy models'
errors (thesis against turn-aware), arrival-height margins, and the worst runs with links to their folders."""
from __future__ import annotations

import html
import math
from pathlib import Path

import numpy as np

from soar import html as page_html
from soar.pictures import plt, png_bytes
from soar.summary import DIFFERENCE_SIGN

WORST = 5


def _numbers(rows: list[dict], key: str) -> np.ndarray:
    values = [r.get(key) for r in rows if r.get("outcome") != "error"]
    return np.array([float(v) for v in values if v is not None and v != "" and math.isfinite(float(v))])


def _picture(rows: list[dict]) -> bytes:
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for key, label in (("cruise_error_thesis_pct", "thesis"), ("cruise_error_turn_aware_pct", "turn-aware")):
        values = _numbers(rows, key)
        if len(values):
            a.hist(values, bins=15, alpha=0.6, label=f"{label} (mean {values.mean():+.1f} %)")
            a.legend(fontsize=8)
    a.set_xlabel("model error: predicted - flown air-relative cruise loss [% of flown]")
    a.set_ylabel("gliders")
    margins = _numbers(rows, "arrival_height_m")
    if len(margins):
        b.hist(margins, bins=15, color="C2")
    b.set_xlabel("arrival height above ground [m]")
    b.set_ylabel("gliders")
    return png_bytes(fig)


def _stats(rows: list[dict]) -> list[tuple[str, str]]:
    runs = {r["run_id"] for r in rows}
    failed_runs = {r["run_id"] for r in rows if r.get("outcome") != "goal"}
    gliders = [r for r in rows if r.get("outcome") not in ("error", "infeasible")]
    out = [("runs", str(len(runs))), ("runs with every glider at its goal", f"{len(runs) - len(failed_runs)}"
                                      f" ({100 * (len(runs) - len(failed_runs)) / max(len(runs), 1):.0f} %)"),
           ("gliders flown", str(len(gliders))), ("runs that failed with an error",
                                                  str(len({r['run_id'] for r in rows if r.get('outcome') == 'error'}))),
           ("runs with no feasible plan (not flown)",
            str(len({r['run_id'] for r in rows if r.get('outcome') == 'infeasible'})))]
    for key, label in (("cruise_error_thesis_pct", "thesis model error, mean / max |.|"),
                       ("cruise_error_turn_aware_pct", "turn-aware model error, mean / max |.|")):
        v = _numbers(rows, key)
        if len(v):
            out.append((label, f"{v.mean():+.2f} % / {np.abs(v).max():.2f} %"))
    m = _numbers(rows, "arrival_height_m")
    if len(m):
        out.append(("arrival height, min / median", f"{m.min():.1f} m / {np.median(m):.1f} m"))
    return out


def _way(row: dict) -> str:
    """How a run was flown: its energy model and replanning."""
    replan = ("replanning, shared map" if row.get("share_thermals") else "replanning alone") if row.get("replan") \
        else "replanning off"
    return f"{row.get('energy_model') or '-'}, {replan}"


def _risk_picture(rows: list[dict]) -> list[list[str]]:
    """Per way of flying: gliders, the shares at the goal, at a landing field and landed out, the interest points
    passed and the goal probability the plans gave (the trade the ``[planner] risk`` setting makes)."""
    table = []
    for way in sorted({_way(r) for r in rows if r.get("outcome") not in ("error", "infeasible")}):
        group = [r for r in rows if _way(r) == way and r.get("outcome") not in ("error", "infeasible")]
        share = {o: sum(r["outcome"] == o for r in group) / len(group) for o in ("goal", "landed_at_field", "landed_out")}
        planned = _numbers(group, "goal_probability")
        table.append([way, str(len(group)), f"{100 * share['goal']:.0f} %", f"{100 * share['landed_at_field']:.0f} %",
                      f"{100 * share['landed_out']:.0f} %", f"{_numbers(group, 'interest_points_passed').mean():.2f}",
                      f"{planned.mean():.2f}" if len(planned) else "-"])
    return table


RISK_COLUMNS = ["flown", "gliders", "at goal", "at a field", "landed out", "interest points passed (mean)",
                "planned goal probability (mean)"]


def _worst(rows: list[dict]) -> list[dict]:
    def badness(r):
        if r.get("outcome") != "goal":
            return (0, 0.0)
        return (1, -abs(float(r.get("cruise_error_turn_aware_pct") or 0.0)))
    return sorted(rows, key=badness)[:WORST]


def write_batch_report(rows: list[dict], out: Path, name: str) -> tuple[Path, Path]:
    out = Path(out)
    png = _picture(rows)
    (out / "batch-report.png").write_bytes(png)
    stats, worst = _stats(rows), _worst(rows)
    md = [f"# Batch report: {name}", "", DIFFERENCE_SIGN, "", "| quantity | value |", "|---|---|"]
    md += [f"| {k} | {v} |" for k, v in stats]
    risk = _risk_picture(rows)
    md += ["", "## Risk picture", "", "| " + " | ".join(RISK_COLUMNS) + " |", "|" + "---|" * len(RISK_COLUMNS)]
    md += ["| " + " | ".join(cells) + " |" for cells in risk]
    md += ["", "![distributions](batch-report.png)", "", "## Worst runs", "",
           "| run | glider | outcome | turn-aware err % | thesis err % | arrival m | detail |", "|---|---|---|---|---|---|---|"]
    md += [f"| [{r['run_id']}]({r['run_id']}/) | {r.get('glider', '')} | {r['outcome']} | "
           f"{_fmt(r.get('cruise_error_turn_aware_pct'))} | {_fmt(r.get('cruise_error_thesis_pct'))} | "
           f"{_fmt(r.get('arrival_height_m'))} | {(r.get('error') or r.get('detail') or '')[:120]} |" for r in worst]
    (out / "batch-report.md").write_text("\n".join(md) + "\n", encoding="utf-8")
    cells = [[html.escape(k), html.escape(v)] for k, v in stats]
    worst_rows = [[f"<a href=\"{html.escape(r['run_id'])}/\">{html.escape(r['run_id'])}</a>",
                   html.escape(str(r.get('glider', ''))), html.escape(r['outcome']),
                   _fmt(r.get('cruise_error_turn_aware_pct')), _fmt(r.get('cruise_error_thesis_pct')),
                   _fmt(r.get('arrival_height_m')),
                   f"<td class=\"text\">{html.escape((r.get('error') or r.get('detail') or '')[:120])}</td>"]
                  for r in worst]
    headline = dict(stats)
    page = page_html.page(f"Batch report: {name}", [
        f"<p class=\"lead\">{html.escape(headline.get('runs', '0'))} runs; every glider at its goal in "
        f"{html.escape(headline.get('runs with every glider at its goal', '0'))}.</p>",
        f"<p>{html.escape(DIFFERENCE_SIGN)}</p>",
        "<h2>Summary</h2>", page_html.table(["quantity", "value"], cells),
        "<h2>Risk picture</h2>", page_html.table(RISK_COLUMNS, [[html.escape(c) for c in r] for r in risk]),
        "<h2>Distributions</h2>", page_html.figure("distributions", png, "energy-model errors and arrival heights"),
        "<h2>Worst runs</h2>",
        page_html.table(["run", "glider", "outcome", "turn-aware err %", "thesis err %", "arrival m", "detail"],
                        worst_rows)])
    (out / "batch-report.html").write_text(page, encoding="utf-8")
    return out / "batch-report.md", out / "batch-report.html"


def _fmt(value) -> str:
    try:
        return f"{float(value):.1f}"
    except (TypeError, ValueError):
        return "-"
