"""TOP instances: the reader, the conversion to a scenario, and ``soar import-top``."""
from __future__ import annotations

from pathlib import Path

import pytest

from planner.scenario import load_scenario, parse_scenario
from planner.top import TopFormatError, read_best_known, read_top, scenario_document
from soar.cli import main

DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "top"
SMALL = "n 4\nm 2\ntmax 12.5\n0.0\t0.0\t0\n1.0\t2.0\t10\n3.0\t1.0\t0\n5.0\t0.0\t0\n"


def test_reader_and_conversion(tmp_path):
    path = tmp_path / "tiny.txt"
    path.write_text(SMALL)
    instance = read_top(path)
    assert instance.n_vehicles == 2 and instance.tmax == 12.5 and len(instance.points) == 4
    scenario = parse_scenario(scenario_document(instance, scale=100.0))
    assert [g.energy_m for g in scenario.gliders] == [1250.0, 1250.0]
    assert scenario.gliders[0].start == (0.0, 0.0) and scenario.gliders[1].goal == (500.0, 0.0)
    assert [(p.id, p.at, p.score) for p in scenario.interest_points] == [("p2", (100.0, 200.0), 10.0)]   # score 0 left out


def test_bad_file_is_a_format_error(tmp_path):
    path = tmp_path / "bad.txt"
    path.write_text("n 3\nm 1\ntmax 5\n0 0 0\n")
    with pytest.raises(TopFormatError, match="bad.txt"):
        read_top(path)
    assert main(["import-top", str(path), "-o", str(tmp_path / "s.toml")]) == 2


@pytest.mark.skipif(not DATA.exists(), reason="the TOP data set is not checked out beside the repository")
def test_import_top_writes_a_scenario_of_the_benchmark(tmp_path):
    out = tmp_path / "p2.2.k.toml"
    assert main(["import-top", str(DATA / "Set_21_234" / "p2.2.k.txt"), "-o", str(out)]) == 0
    scenario = load_scenario(out)
    assert len(scenario.gliders) == 2 and len(scenario.interest_points) == 19
    assert read_best_known(DATA / "chao-best-known.txt")["p2.2.k"] == 275.0
