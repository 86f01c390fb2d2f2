"""The one look of coopsoar's self-contained HTML pages (report, batch report), laid out for a laptop screen
(1366 x 768): one readable column, pictures side by side when they fit, wide tables that scroll rather than
overflow; pictures embedded as data URIs so that a page is a single file, and no script."""
from __future__ import annotations

import base64
import html

STYLE = ("*{box-sizing:border-box}body{font:15px/1.45 system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;"
         "color:#1d232b;background:#f6f7f9;margin:0}main{max-width:1320px;margin:0 auto;padding:18px 24px 40px}"
         "h1{font-size:26px;margin:0 0 4px}h2{font-size:20px;margin:28px 0 10px;border-bottom:2px solid #dde1e7;"
         "padding-bottom:4px}h3{font-size:16px;margin:18px 0 6px}.intro{color:#4a5563;margin:0 0 12px;max-width:90ch}"
         ".lead{font-size:18px;margin:6px 0 12px}"
         ".cards{display:grid;grid-template-columns:repeat(auto-fit,minmax(280px,1fr));gap:12px;margin:10px 0}"
         ".card{background:#fff;border:1px solid #dde1e7;border-left:6px solid #2e9d57;border-radius:6px;"
         "padding:10px 14px}.card.bad{border-left-color:#c8382c}.card h3{margin:0 0 4px}.card .big{font-size:22px;"
         "font-weight:600;margin:2px 0}.card p{margin:4px 0}.figs{display:grid;grid-template-columns:"
         "repeat(auto-fit,minmax(540px,1fr));gap:14px}figure{margin:0;background:#fff;border:1px solid #dde1e7;"
         "border-radius:6px;padding:8px}figcaption{font-size:13px;color:#4a5563;margin-top:4px}"
         "img{display:block;max-width:100%;height:auto;margin:0 auto}.scroll{overflow-x:auto;width:fit-content;"
         "max-width:100%;background:#fff;border:1px solid #dde1e7;border-radius:6px;margin:6px 0 10px}"
         "table{border-collapse:collapse;font-size:13px;font-variant-numeric:tabular-nums}td{white-space:nowrap}"
         "td,th{border-bottom:1px solid #e6e9ee;padding:4px 7px;text-align:right}th{background:#eef1f5;"
         "vertical-align:bottom;font-weight:600}td:first-child,th:first-child,td.text{text-align:left}"
         "td.text{white-space:normal;min-width:24ch}tbody tr:nth-child(even){background:#fafbfc}ul{margin:6px 0}"
         "a{color:#1f5fa8}")


def page(title: str, body: list[str]) -> str:
    """A complete HTML document: the title as <title> and <h1>, then the body's parts."""
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{html.escape(title)}"
            f"</title><style>{STYLE}</style></head><body><main>\n<h1>{html.escape(title)}</h1>\n" + "\n".join(body)
            + "\n</main></body></html>\n")


def image(name: str, png: bytes) -> str:
    return f'<img alt="{html.escape(name)}" src="data:image/png;base64,{base64.b64encode(png).decode()}">'


def figure(name: str, png: bytes, caption: str) -> str:
    return f"<figure>{image(name, png)}<figcaption>{html.escape(caption)}</figcaption></figure>"


def table(header: list[str], rows: list[list[str]]) -> str:
    """A table of already formatted (and escaped) cells, in a box that scrolls when it is too wide."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(c if c.startswith("<td") else f"<td>{c}</td>" for c in row) + "</tr>"
                   for row in rows)
    return f'<div class="scroll"><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>'


def card(title: str, headline: str, lines: list[str], good: bool) -> str:
    """A summary card: a title, one big line, and short paragraphs (already escaped); red-edged when not good."""
    paragraphs = "".join(f"<p>{line}</p>" for line in lines)
    return (f'<div class="card{"" if good else " bad"}"><h3>{html.escape(title)}</h3>'
            f'<p class="big">{html.escape(headline)}</p>{paragraphs}</div>')
