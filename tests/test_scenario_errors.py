"""Every bad input is one line on stderr naming file, field and value, with exit status 2 — no traceback."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from soar.cli import main

GOOD = """
[scenario]
name = "t"
[planner]
glide_ratio = 20.0
reserve_m = 30.0
[[glider]]
id = "g1"
start = [0.0, 0.0]
heading_deg = 90.0
goal = [3000.0, 0.0]
altitude_m = 300.0
[[interest_point]]
id = "ip1"
at = [1500.0, 500.0]
[[thermal]]
id = "t1"
at = [2000.0, -300.0]
gain_m = 100.0
"""

BAD = [
    # (edit applied to GOOD, field named in the message, value shown)
    (("altitude_m = 300.0", "altitude_m = nan"), "glider[0].altitude_m", "nan"),
    (("altitude_m = 300.0", "altitude_m = 10.0"), "glider[0].altitude_m", "10.0"),
    (("altitude_m = 300.0", 'altitude_m = "high"'), "glider[0].altitude_m", "'high'"),
    (("altitude_m = 300.0", "altitude_m = 300.0\nenergy_m = 100.0"), "glider[0].altitude_m|energy_m", "altitude_m"),
    (("altitude_m = 300.0", ""), "glider[0].altitude_m|energy_m", "None"),
    (("gain_m = 100.0", "gain_m = -5.0"), "thermal[0].gain_m", "-5.0"),
    (("gain_m = 100.0", "energy_m = -1.0"), "thermal[0].energy_m", "-1.0"),
    (('id = "t1"', 'id = "ip1"'), "thermal[0].id", "'ip1'"),
    (('id = "ip1"', ""), "interest_point[0].id", "None"),
    (("at = [1500.0, 500.0]", "at = [1500.0]"), "interest_point[0].at", "[1500.0]"),
    (("at = [1500.0, 500.0]", "at = [1500.0, inf]"), "interest_point[0].at", "inf"),
    (("heading_deg = 90.0", "heading = 90.0"), "glider[0].heading", "90.0"),
    (("heading_deg = 90.0", ""), "glider[0].heading_deg", "None"),
    (("glide_ratio = 20.0", "glide_ratio = 0.0"), "planner.glide_ratio", "0.0"),
    (("glide_ratio = 20.0", "glide_ration = 20.0"), "planner.glide_ration", "20.0"),
    (('name = "t"', ""), "scenario.name", "None"),
    (('[[glider]]', '[[glider]]\nid = "g0"\n[[glider]]'), "glider[0].altitude_m|energy_m", "None"),
]


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("edit, field, value", BAD)
def test_bad_input_names_file_field_and_value(tmp_path, capsys, edit, field, value):
    old, new = edit
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new, 1))
    assert main(["plan", str(path), "-o", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(path) in err and field in err and value in err
    assert not (tmp_path / "p.json").exists()


def test_duplicate_glider_id_is_reported(tmp_path, capsys):
    text = GOOD.replace('[[interest_point]]', '[[glider]]\nid = "g1"\nstart = [0.0, 0.0]\nheading_deg = 0.0\n'
                        'goal = [1.0, 0.0]\nenergy_m = 100.0\n[[interest_point]]', 1)
    assert main(["plan", str(write(tmp_path, text))]) == 2
    assert "glider[1].id = 'g1': duplicate id" in capsys.readouterr().err


def test_not_toml_and_missing_file(tmp_path, capsys):
    assert main(["plan", str(write(tmp_path, "[scenario\nname=1"))]) == 2
    assert "not valid TOML" in capsys.readouterr().err
    assert main(["plan", str(tmp_path / "nope.toml")]) == 2
    assert "nope.toml" in capsys.readouterr().err


def test_infeasible_scenario_exits_3_naming_gliders(tmp_path):
    text = GOOD.replace("altitude_m = 300.0", "altitude_m = 100.0").replace("gain_m = 100.0", "gain_m = 1.0")
    result = subprocess.run([sys.executable, "-m", "soar", "plan", str(write(tmp_path, text)),
                             "-o", str(tmp_path / "p.json")], capture_output=True, text=True)
    assert result.returncode == 3
    assert "g1" in result.stderr and "cannot reach the goal" in result.stderr
    assert "Traceback" not in result.stderr


def test_shared_thermal_infeasibility_names_both_gliders(tmp_path, capsys):
    second = ('[[glider]]\nid = "g2"\nstart = [0.0, 100.0]\nheading_deg = 90.0\ngoal = [3000.0, 100.0]\n'
              'altitude_m = 140.0\n[[interest_point]]')
    text = GOOD.replace("altitude_m = 300.0", "altitude_m = 140.0").replace("[[interest_point]]", second, 1)
    text = text.replace("at = [2000.0, -300.0]", "at = [300.0, 50.0]")
    assert main(["plan", str(write(tmp_path, text))]) == 3
    err = capsys.readouterr().err
    assert "g1" in err and "g2" in err and "thermal" in err
