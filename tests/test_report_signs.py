"""One sign for every difference between plan and flight (``soar.summary.DIFFERENCE_SIGN``): flown - predicted, in
metres of height. The report's causes of the difference, read back from report.md, add up to the arrival
difference that summary.json gives, with that sign, for both energy models."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from soar.cli import main

RUNS = Path(__file__).resolve().parent.parent / "runs"
CAUSE = re.compile(r"^- (?P<name>.+): (?P<value>[+-]\d+\.\d)$")


def causes_by_glider(md: str) -> dict[str, dict[str, float]]:
    """Each glider's "Causes of the difference" list, as the report prints it."""
    out = {}
    for section in md.split("\n## Glider ")[1:]:
        glider = section.split("\n", 1)[0].strip()
        listed = section.split("### Causes of the difference", 1)[1].split("\n\n", 2)[1]
        out[glider] = {m["name"]: float(m["value"]) for m in map(CAUSE.match, listed.splitlines()) if m}
    return out


def arrival_differences(md: str) -> dict[str, float]:
    """The arrival table's "flown - predicted m" column, per glider."""
    table = md.split("## Arrival heights", 1)[1].split("\n\n")[1].splitlines()
    column = [c.strip() for c in table[0].strip("|").split("|")].index("flown - predicted m")
    return {cells[0]: float(cells[column]) for cells in
            ([c.strip() for c in row.strip("|").split("|")] for row in table[2:])}


def check_signs(folder: Path) -> None:
    summary = json.loads((folder / "summary.json").read_text())
    md = (folder / "report.md").read_text()
    causes, table = causes_by_glider(md), arrival_differences(md)
    for g in summary["gliders"]:
        total = g["final_height_m"] - g["predicted_arrival_height_m"]
        listed = causes[g["id"]]
        assert sum(listed.values()) == pytest.approx(total, abs=0.06 * len(listed)), (g["id"], listed, total)
        assert table[g["id"]] == pytest.approx(total, abs=0.051)
        assert f"flown - predicted {total:+.1f} m" in md
        for t in g["thermals"]:                  # a thermal that gave less than planned counts against the arrival
            thermal = [v for k, v in listed.items() if t["id"] in k or k.startswith("thermal gains")]
            if t["achieved_gain_m"] < t["planned_gain_m"] - 1.0 and len(g["thermals"]) == 1:
                assert thermal and thermal[0] < 0, (t, listed)


@pytest.mark.flight
def test_the_thesis_models_causes_add_up_to_flown_minus_predicted(s1_run):
    assert json.loads((s1_run / "summary.json").read_text())["gliders"][0]["energy_model"] == "thesis"
    check_signs(s1_run)


@pytest.mark.flight
def test_the_physical_models_causes_add_up_to_flown_minus_predicted(tmp_path):
    out = tmp_path / "run"
    assert main(["fly", str(RUNS / "checks" / "one_thermal.toml"), "-o", str(out), "--rerun", "off"]) == 0
    assert json.loads((out / "summary.json").read_text())["gliders"][0]["energy_model"] == "physical"
    check_signs(out)


@pytest.mark.flight
def test_a_weak_thermal_counts_against_the_thesis_arrival(tmp_path):
    """Thesis model, a thermal far weaker than planned: its cause is negative, and the causes still add up."""
    import tomllib

    import tomli_w

    document = tomllib.loads((RUNS / "checks" / "one_thermal.toml").read_text())
    document.setdefault("planner", {})["energy_model"] = "thesis"
    for thermal in document["thermal"]:
        thermal["actual"] = {"w_star_mps": 0.6}
    path = tmp_path / "weak.toml"
    path.write_text(tomli_w.dumps(document))
    out = tmp_path / "run"
    assert main(["fly", str(path), "-o", str(out), "--rerun", "off"]) in (0, 4)
    check_signs(out)
