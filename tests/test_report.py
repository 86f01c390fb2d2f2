"""The energy report of a recorded run: tables against summary.json and the MCAP, a valid self-contained HTML."""
from __future__ import annotations

import json
import shutil
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from planner.aircraft import load_polar
from planner.energy import TurnAwareModel
from soar.cli import main
from soar.report import read_states
from soar.tracks import read_tracks

ROOT = Path(__file__).resolve().parent.parent
VOID = {"meta", "img", "br", "hr", "link", "input"}


@pytest.fixture(scope="module")
def report(s1_run, tmp_path_factory):
    out = shutil.copytree(s1_run, tmp_path_factory.mktemp("report") / "s1")
    (out / "report.md").unlink()
    assert main(["report", str(out)]) == 0              # from the run's files alone (scenario from the MCAP)
    return out, json.loads((out / "summary.json").read_text())


class Structure(HTMLParser):
    def __init__(self):
        super().__init__()
        self.stack, self.errors, self.sources, self.tags = [], [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        attrs = dict(attrs)
        self.sources += [v for k, v in attrs.items() if k in ("src", "href")]
        if tag not in VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if not self.stack or self.stack.pop() != tag:
            self.errors.append(tag)


@pytest.mark.flight
def test_html_is_valid_and_self_contained(report):
    out, summary = report
    page = (out / "report.html").read_text()
    parser = Structure()
    parser.feed(page)
    assert page.startswith("<!DOCTYPE html>") and not parser.errors and not parser.stack
    assert parser.sources and all(s.startswith("data:image/png;base64,") for s in parser.sources)
    assert parser.tags.count("img") == 1 + len(summary["gliders"])
    assert "script" not in parser.tags and "link" not in parser.tags


@pytest.mark.flight
def test_tables_agree_with_summary(report):
    out, summary = report
    md = (out / "report.md").read_text()
    for g in summary["gliders"]:
        row = next(line for line in md.splitlines() if line.startswith(f"| {g['id']} | goal |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert float(cells[2]) == pytest.approx(g["predicted_cruise_loss_thesis_m"], abs=0.05)
        assert float(cells[3]) == pytest.approx(g["predicted_cruise_loss_turn_aware_m"], abs=0.05)
        assert float(cells[4]) == pytest.approx(g["air_relative_cruise_loss_m"], abs=0.05)
        assert float(cells[9]) == pytest.approx(g["flown_height_loss_m"], abs=0.05)
        assert f"## Glider {g['id']}" in md and "**Verdict:** held" in md
        for t in g["thermals"]:
            assert f"| {t['id']} | {t['planned_gain_m']:.1f} | {t['achieved_gain_m']:.1f} |" in md


@pytest.mark.flight
def test_leg_tables_add_up_to_the_glider_totals(report):
    out, summary = report
    md = (out / "report.md").read_text()
    plan = json.loads((out / "plan.json").read_text())
    for g, epp in zip(summary["gliders"], plan["epp"]["gliders"]):
        section = md.split(f"## Glider {g['id']}")[1].split("### Thermals")[0]
        rows = [[c.strip() for c in line.strip("|").split("|")] for line in section.splitlines()
                if line.startswith("| ") and "→" in line]
        assert len(rows) == len(epp["legs"])
        assert sum(float(r[2]) for r in rows) == pytest.approx(epp["arc_length_m"], abs=0.5)
        assert sum(float(r[5]) for r in rows) == pytest.approx(g["predicted_cruise_loss_turn_aware_m"], abs=0.05)
        assert sum(float(r[8]) for r in rows) == pytest.approx(g["air_relative_cruise_loss_m"], rel=0.02)


@pytest.mark.flight
def test_report_reads_the_mcap_not_memory(report):
    out, _ = report
    from_mcap = read_states(out / "flight.mcap")
    from_npz = read_tracks(out / "tracks.npz")
    for glider, track in from_npz.items():
        assert np.array_equal(from_mcap[glider]["height_m"], track["height_m"])
        assert np.array_equal(from_mcap[glider]["mode"], track["mode"])


def test_turn_aware_model_reproduces_the_measured_turn_table():
    for aircraft in ("coopsoar-uav", "sgs126"):
        polar = load_polar(aircraft)
        for turn in polar["turn"]:
            model = TurnAwareModel(polar, turn["speed_mps"])
            assert float(model.sink(np.radians(turn["bank_deg"]))) == pytest.approx(turn["sink_mps"], rel=1e-9)
        for point in polar["straight"]:
            model = TurnAwareModel(polar, point["speed_mps"])
            assert float(model.sink(0.0)) == pytest.approx(point["sink_mps"], rel=1e-9)


@pytest.mark.flight
def test_a_flight_with_thermals_and_its_report_give_no_runtime_warning(tmp_path):
    import subprocess
    import sys

    flown = subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-m", "soar", "fly",
                            str(ROOT / "runs" / "demo.toml"), "-o", str(tmp_path / "run"), "--rerun", "off"],
                           capture_output=True, text=True, timeout=300)
    assert flown.returncode == 0 and flown.stderr == "", flown.stderr
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["gliders"][0]["thermals"]


@pytest.mark.flight
def test_a_leg_flown_all_in_rejoin_has_no_cross_track_and_no_warning(s1_run):
    """A replan at a thermal's exit leaves the initial plan's next leg one rejoining record, whose cross-track error
    is NaN (no projection yet): that leg gets no maximum, and no warning."""
    import warnings

    from planner.plans import read_plan
    from planner.scenario import load_scenario
    from sim.modes import Mode
    from soar.report import leg_rows

    scenario = load_scenario(ROOT / "runs" / "thesis" / "s1.toml")
    plan = read_plan(s1_run / "plan.json")
    track = read_tracks(s1_run / "tracks.npz")["g1"]
    assert (track["mode"] == Mode.REJOIN).any()
    up_to_replan = (track["mode"] != Mode.CRUISE) & ~np.isfinite(track["cross_track_m"])
    rejoining = {key: values[up_to_replan] for key, values in track.items()}
    turn_aware = TurnAwareModel(load_polar(scenario.aircraft), scenario.planner.cruise_speed_mps)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        rows = leg_rows(scenario, plan.route("g1"), rejoining, turn_aware)
    rejoined = {int(j) for j in np.unique(rejoining["leg"][rejoining["mode"] == Mode.REJOIN])}
    assert rejoined and all(rows[j]["xtrack_max_m"] is None for j in rejoined)
