"""summary.json through its types: a flight's summary.json read into RunSummary (GliderSummary, ThermalSummary) and
written back is the same JSON, key for key and in order; the report and the batch read the types, not keys."""
from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import pytest

from soar.summary import GliderSummary, RunSummary, ThermalSummary, write_summary

SOAR = Path(__file__).resolve().parent.parent / "soar"


@pytest.mark.flight
def test_a_flights_summary_round_trips_through_the_types_unchanged(s1_run, tmp_path):
    written = (s1_run / "summary.json").read_text()
    document = json.loads(written)
    summary = RunSummary.from_dict(document)
    assert isinstance(summary.gliders[0], GliderSummary) and summary.gliders[0].thermals
    assert isinstance(summary.gliders[0].thermals[0], ThermalSummary)
    assert summary.to_dict() == document
    assert list(summary.to_dict()) == list(document)
    assert write_summary(summary, tmp_path / "again.json").read_text() == written


@pytest.mark.flight
def test_the_types_name_exactly_the_keys_a_flight_writes(s1_run):
    document = json.loads((s1_run / "summary.json").read_text())
    assert [f.name for f in dataclasses.fields(RunSummary)] == list(document)
    for glider in document["gliders"]:
        assert [f.name for f in dataclasses.fields(GliderSummary)] == list(glider)
        for thermal in glider["thermals"]:
            assert [f.name for f in dataclasses.fields(ThermalSummary)] == list(thermal)


def test_a_summary_with_a_missing_or_unknown_key_is_refused():
    glider = {f.name: None for f in dataclasses.fields(GliderSummary)} | {"thermals": []}
    document = {f.name: None for f in dataclasses.fields(RunSummary)} | {"gliders": [glider]}
    assert RunSummary.from_dict(document).gliders[0].thermals == []
    with pytest.raises(TypeError):
        RunSummary.from_dict(document | {"gliders": [glider | {"typo_m": 1.0}]})
    with pytest.raises(TypeError):
        RunSummary.from_dict(document | {"gliders": [{k: v for k, v in glider.items() if k != "outcome"}]})


@pytest.mark.parametrize("module", ["report.py", "batch.py"])
def test_the_report_and_the_batch_read_the_summary_through_its_types(module):
    source = (SOAR / module).read_text()
    names = {f.name for kind in (RunSummary, GliderSummary, ThermalSummary) for f in dataclasses.fields(kind)}
    keyed = [key for key in re.findall(r"\b(?:g|glider|summary|t)(?:\[\"(\w+)\"\]|\.get\(\"(\w+)\")", source)
             if set(key) & names]
    assert keyed == [], keyed
