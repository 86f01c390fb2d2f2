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


# --- what import-top refuses: nothing it writes is refused by the scenario reader ----------------------------
def top_file(tmp_path: Path, tmax: str = "12.5", points: str = "0 0 0\n1 2 10\n3 1 5\n5 0 0\n") -> Path:
    path = tmp_path / "bad.txt"
    path.write_text(f"n {len(points.splitlines())}\nm 2\ntmax {tmax}\n{points}")
    return path


@pytest.mark.parametrize("tmax, points, line, words", [
    ("nan", None, 3, "tmax"),
    ("-100", None, 3, "tmax"),
    ("inf", None, 3, "tmax"),
    (None, "0 0 0\n1 2 -10\n3 1 5\n5 0 0\n", 5, "negative score"),
    (None, "0 0 0\n1 2 nan\n3 1 5\n5 0 0\n", 5, "finite"),
    (None, "0 0 0\n1 2 10\n1 2 5\n5 0 0\n", 6, "same point as line 5"),
    (None, "0 0 0\n1 2 10\n3 1 5\n0 0 0\n", 7, "same point as line 4"),
    (None, "0 0 0\n1 2 10\n30000 1 5\n5 0 0\n", 6, "--scale"),
    ("1e6", None, 3, "--scale"),
])
def test_import_top_refuses_what_the_reader_would(tmp_path, capsys, tmax, points, line, words):
    path = top_file(tmp_path, tmax or "12.5", points or "0 0 0\n1 2 10\n3 1 5\n5 0 0\n")
    out = tmp_path / "s.toml"
    assert main(["import-top", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{path}:{line}:" in err and words in err, err
    assert not out.exists()


@pytest.mark.parametrize("scale", ["nan", "-1", "0", "inf"])
def test_import_top_scale_must_be_a_positive_number(tmp_path, capsys, scale):
    out = tmp_path / "s.toml"
    try:
        code = main(["import-top", str(top_file(tmp_path)), "-o", str(out), "--scale", scale])
    except SystemExit as refused:                   # argparse's own check
        code = refused.code
    assert code == 2 and not out.exists()
    assert scale in capsys.readouterr().err


def test_import_top_output_is_read_back(tmp_path):
    out = tmp_path / "s.toml"
    assert main(["import-top", str(top_file(tmp_path)), "-o", str(out)]) == 0
    scenario = load_scenario(out)
    assert [p.score for p in scenario.interest_points] == [10.0, 5.0]
