"""The batch report (``DIR/batch-report.md`` / ``.html``): success rate, distributions of the energy models'
errors (thesis against turn-aware), arrival-height margins, and the worst runs with links to their folders."""
from __future__ import annotations

import base64
import html
import math
from pathlib import Path

import numpy as np

WORST = 5


def _numbers(rows: list[dict], key: str) -> np.ndarray:
    values = [r.get(key) for r in rows if r.get("outcome") != "error"]
    return np.array([float(v) for v in values if v is not None and v != "" and math.isfinite(float(v))])


def _picture(rows: list[dict]) -> bytes:
    import io

    from sim.pictures import plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for key, label in (("cruise_error_thesis_pct", "thesis"), ("cruise_error_turn_aware_pct", "turn-aware")):
        values = _numbers(rows, key)
        if len(values):
            a.hist(values, bins=15, alpha=0.6, label=f"{label} (mean {values.mean():+.1f} %)")
            a.legend(fontsize=8)
    a.set_xlabel("predicted - flown air-relative cruise loss [%]")
    a.set_ylabel("gliders")
    margins = _numbers(rows, "arrival_height_m")
    if len(margins):
        b.hist(margins, bins=15, color="C2")
    b.set_xlabel("arrival height above ground [m]")
    b.set_ylabel("gliders")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100, bbox_inches="tight")
    plt.close(fig)
    return buffer.getvalue()


def _stats(rows: list[dict]) -> list[tuple[str, str]]:
    runs = {r["run_id"] for r in rows}
    failed_runs = {r["run_id"] for r in rows if r.get("outcome") != "goal"}
    gliders = [r for r in rows if r.get("outcome") != "error"]
    out = [("runs", str(len(runs))), ("runs with every glider at its goal", f"{len(runs) - len(failed_runs)}"
                                      f" ({100 * (len(runs) - len(failed_runs)) / max(len(runs), 1):.0f} %)"),
           ("gliders flown", str(len(gliders))), ("runs that failed with an error",
                                                  str(len({r['run_id'] for r in rows if r.get('outcome') == 'error'})))]
    for key, label in (("cruise_error_thesis_pct", "thesis model error, mean / max |.|"),
                       ("cruise_error_turn_aware_pct", "turn-aware model error, mean / max |.|")):
        v = _numbers(rows, key)
        if len(v):
            out.append((label, f"{v.mean():+.2f} % / {np.abs(v).max():.2f} %"))
    m = _numbers(rows, "arrival_height_m")
    if len(m):
        out.append(("arrival height, min / median", f"{m.min():.1f} m / {np.median(m):.1f} m"))
    return out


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
    md = [f"# Batch report: {name}", "", "| quantity | value |", "|---|---|"]
    md += [f"| {k} | {v} |" for k, v in stats]
    md += ["", "![distributions](batch-report.png)", "", "## Worst runs", "",
           "| run | glider | outcome | turn-aware err % | thesis err % | arrival m | detail |", "|---|---|---|---|---|---|---|"]
    md += [f"| [{r['run_id']}]({r['run_id']}/) | {r.get('glider', '')} | {r['outcome']} | "
           f"{_fmt(r.get('cruise_error_turn_aware_pct'))} | {_fmt(r.get('cruise_error_thesis_pct'))} | "
           f"{_fmt(r.get('arrival_height_m'))} | {(r.get('error') or r.get('detail') or '')[:120]} |" for r in worst]
    (out / "batch-report.md").write_text("\n".join(md) + "\n", encoding="utf-8")
    cells = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>" for k, v in stats)
    worst_rows = "".join(
        f"<tr><td><a href=\"{html.escape(r['run_id'])}/\">{html.escape(r['run_id'])}</a></td>"
        f"<td>{html.escape(str(r.get('glider', '')))}</td><td>{html.escape(r['outcome'])}</td>"
        f"<td>{_fmt(r.get('cruise_error_turn_aware_pct'))}</td><td>{_fmt(r.get('cruise_error_thesis_pct'))}</td>"
        f"<td>{_fmt(r.get('arrival_height_m'))}</td>"
        f"<td class=\"text\">{html.escape((r.get('error') or r.get('detail') or '')[:120])}</td></tr>" for r in worst)
    headline = dict(stats)
    style = ("*{box-sizing:border-box}body{font:15px/1.45 system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;"
             "color:#1d232b;background:#f6f7f9;margin:0}main{max-width:1320px;margin:0 auto;padding:18px 24px 40px}"
             "h1{font-size:26px;margin:0 0 4px}h2{font-size:20px;margin:28px 0 10px;border-bottom:2px solid #dde1e7;"
             "padding-bottom:4px}.lead{font-size:18px;margin:6px 0 12px}.scroll{overflow-x:auto;width:fit-content;max-width:100%;"
             "background:#fff;border:1px solid #dde1e7;border-radius:6px;margin:6px 0 10px}figure{margin:0;"
             "background:#fff;border:1px solid #dde1e7;border-radius:6px;padding:8px}img{display:block;"
             "max-width:100%;height:auto;margin:0 auto}table{border-collapse:collapse;font-size:13px;"
             "font-variant-numeric:tabular-nums}td,th{border-bottom:1px solid #e6e9ee;padding:4px 8px;"
             "text-align:right;white-space:nowrap}td:first-child,th:first-child,td.text{text-align:left}"
             "td.text,th:last-child{text-align:left}td.text{white-space:normal;min-width:24ch}th{background:#eef1f5;vertical-align:bottom}a{color:#1f5fa8}")
    page = (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>Batch report: {html.escape(name)}</title><style>{style}</style></head><body><main>"
            f"<h1>Batch report: {html.escape(name)}</h1>"
            f"<p class=\"lead\">{html.escape(headline.get('runs', '0'))} runs; every glider at its goal in "
            f"{html.escape(headline.get('runs with every glider at its goal', '0'))}.</p>"
            "<h2>Summary</h2><div class=\"scroll\"><table><thead><tr><th>quantity</th><th>value</th></tr></thead>"
            f"<tbody>{cells}</tbody></table></div>"
            "<h2>Distributions</h2><figure>"
            f"<img alt=\"distributions\" src=\"data:image/png;base64,{base64.b64encode(png).decode()}\"></figure>"
            "<h2>Worst runs</h2><div class=\"scroll\"><table><thead><tr><th>run</th><th>glider</th><th>outcome</th>"
            "<th>turn-aware err %</th><th>thesis err %</th><th>arrival m</th><th>detail</th></tr></thead>"
            f"<tbody>{worst_rows}</tbody></table></div></main></body></html>\n")
    (out / "batch-report.html").write_text(page, encoding="utf-8")
    return out / "batch-report.md", out / "batch-report.html"


def _fmt(value) -> str:
    try:
        return f"{float(value):.1f}"
    except (TypeError, ValueError):
        return "-"
