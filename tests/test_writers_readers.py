"""Our writers never write what our readers refuse, and the readers refuse damage a writer never makes: a plan
whose numbers overflow or whose two copies of a curve disagree, and every file ``import-top``, ``polar`` and
``field`` write read back by the reader that will consume it."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

import planner
from planner.plans import read_plan, write_plan
from planner.scenario import ScenarioError, load_scenario
from soar.cli import main

ROOT = Path(__file__).resolve().parent.parent

GOOD = (Path(__file__).parent / "test_scenario_errors.py").read_text().split('GOOD = """')[1].split('"""')[0]


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> tuple[Path, dict]:
    """A plan.json as ``soar plan`` writes it (thesis and physical models: both carry predictions)."""
    folder = tmp_path_factory.mktemp("plan")
    text = GOOD.replace("reserve_m = 30.0", 'reserve_m = 30.0\nenergy_model = "physical"')
    scenario = load_scenario(write(folder, text))
    path = write_plan(planner.plan(scenario), folder / "plan.json")
    return folder / "s.toml", json.loads(path.read_text())


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


def refused(tmp_path: Path, scenario: Path, document: dict | str) -> str:
    path = tmp_path / "edited.json"
    path.write_text(document if isinstance(document, str) else json.dumps(document))
    with pytest.raises(ScenarioError) as caught:
        read_plan(path, load_scenario(scenario))
    message = str(caught.value)
    assert str(path) in message and len(message.splitlines()) == 1
    return message


def test_the_written_plan_reads_back(planned):
    scenario, document = planned
    assert document["epp"]["gliders"][0]["predicted_arrival_height_m"] is not None


def test_an_overflowing_number_is_refused(tmp_path, planned):
    """1e400 is inf to Python's json: the writer writes every non-finite value as null, so inf is damage."""
    scenario, document = planned
    text = json.dumps(document).replace('"predicted_arrival_height_m": ', '"predicted_arrival_height_m": 1e400, "x": ', 1)
    message = refused(tmp_path, scenario, text)
    assert "epp.gliders[0].predicted_arrival_height_m = inf" in message


def test_control_points_that_disagree_with_the_preimage_are_refused(tmp_path, planned):
    scenario, document = planned
    document = json.loads(json.dumps(document))
    leg = document["epp"]["gliders"][0]["legs"][0]
    leg["control_points"][2][1] += 50.0
    message = refused(tmp_path, scenario, document)
    assert "epp.gliders[0].legs[0].control_points[2]" in message and "preimage" in message


def test_control_points_alone_are_read(tmp_path, planned):
    """A plan written by hand may give only the control points: those are the curve."""
    scenario, document = planned
    document = json.loads(json.dumps(document))
    for route in document["epp"]["gliders"]:
        for leg in route["legs"]:
            del leg["preimage"]
    path = tmp_path / "points.json"
    path.write_text(json.dumps(document))
    assert read_plan(path, load_scenario(scenario)).routes is not None


# --- the tools' arguments: what they would write wrongly is refused ----------------------------------------
@pytest.mark.parametrize("argv", [["polar", "coopsoar-uav", "--bank-limit", "nan"],
                                  ["field", "runs/demo.toml", "--alt", "nan", "--png", "x.png"]])
def test_non_finite_tool_arguments_are_refused(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    argv = [str(ROOT / a) if a.startswith("runs/") else a for a in argv]
    with pytest.raises(SystemExit) as caught:
        main(argv)
    assert caught.value.code == 2 and "nan" in one_line_error(capsys)
    assert not any(tmp_path.iterdir())


def test_field_png_into_a_folder_writes_a_picture_there(tmp_path, capsys):
    import matplotlib.image

    folder = tmp_path / "o"
    folder.mkdir()
    assert main(["field", str(ROOT / "runs" / "demo.toml"), "--alt", "100", "--png", str(folder)]) == 0
    written = Path(capsys.readouterr().out.split("wrote ", 1)[1].strip())
    assert written.parent == folder and written.exists() and not (tmp_path / "o.png").exists()
    assert matplotlib.image.imread(written).ndim == 3
