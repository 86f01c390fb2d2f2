"""The Foxglove layout written beside ``flight.mcap``: a 3D panel following the first glider over the ``/plan``
scene, a map of every glider's ``fix``, plots of height and of the energy error, and each glider's event log.

The layout kept in the repository (``foxglove_layout.json``) is a complete layout for a run whose one glider is
``g1``, so that it opens as it is; ``write_layout`` clones every part that names ``g1`` once per glider of the
run (topics, plot series, log tabs, colours), which keeps the file independent of the aircraft and of how many
gliders fly. Topics are those of ``soar/record/mcap_log.py`` (docs/telemetry.md).
"""
from __future__ import annotations

import json
from pathlib import Path

TEMPLATE = Path(__file__).with_name("foxglove_layout.json")
TEMPLATE_GLIDER = "g1"
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf")


def _tokens(glider: str) -> tuple[str, ...]:
    """The spellings of a glider id inside the layout: in topics, in panel ids, and alone (labels, frames)."""
    return (f"/glider/{glider}/", f"!{glider}", f'"{glider}"')


def _mentions(value) -> bool:
    text = json.dumps(value)
    return any(token in text for token in _tokens(TEMPLATE_GLIDER))


def _for(value, glider: str, colour: str):
    """A copy of ``value`` for ``glider``: its id substituted, its colours the glider's own."""
    text = json.dumps(value)
    for old, new in zip(_tokens(TEMPLATE_GLIDER), _tokens(glider)):
        text = text.replace(old, new)
    copy = json.loads(text)
    if isinstance(copy, dict) and "color" in copy:
        copy["color"] = colour
    return colour if isinstance(copy, str) and copy.startswith("#") else copy


def _expand(node, gliders: list[str]):
    """Clone list items and dict entries that name the template glider, once per glider; scalars that name it
    (the 3D panel's followed frame, the map's followed topic) name the first glider."""
    if isinstance(node, list):
        out = []
        for item in node:
            if _mentions(item):
                out += [_for(item, g, PALETTE[k % len(PALETTE)]) for k, g in enumerate(gliders)]
            else:
                out.append(_expand(item, gliders))
        return out
    if isinstance(node, dict):
        out = {}
        for key, value in node.items():
            if _mentions(key):
                for k, g in enumerate(gliders):
                    out[_for(key, g, "")] = _for(value, g, PALETTE[k % len(PALETTE)])
            else:
                out[key] = _expand(value, gliders)
        return out
    return _for(node, gliders[0], "") if isinstance(node, str) and _mentions(node) else node


def layout_for(glider_ids: list[str]) -> dict:
    """The layout document for a run with these gliders."""
    if not glider_ids:
        raise ValueError("a layout needs at least one glider")
    return _expand(json.loads(TEMPLATE.read_text(encoding="utf-8")), list(glider_ids))


def write_layout(path, glider_ids: list[str]) -> Path:
    """Write the layout (Foxglove: Layouts, Import from file) for a run with these gliders."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(layout_for(glider_ids), indent=2) + "\n", encoding="utf-8")
    return path
