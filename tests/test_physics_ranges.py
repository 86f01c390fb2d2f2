"""Physical values outside the range that keeps the physics sane are one-line errors (file, field, value, the
range; exit 2), and a wind the glider cannot beat makes the plan infeasible with the reason (exit 3), under
both energy models."""
from __future__ import annotations

from pathlib import Path

import pytest

from planner.scenario import LIMITS, load_scenario
from soar.batch import load_sweep
from soar.cli import main

GOOD = (Path(__file__).parent / "test_scenario_errors.py").read_text().split('GOOD = """')[1].split('"""')[0]
ALLEN = "gain_m = 100.0\nw_star_mps = {w}\nzi_m = {zi}"


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


OUT_OF_RANGE = [
    # (edit of GOOD, field named, range shown)
    (("gain_m = 100.0", ALLEN.format(w=1e-6, zi=1200.0)), "thermal[0].w_star_mps", LIMITS["thermal.w_star_mps"]),
    (("gain_m = 100.0", ALLEN.format(w=1e-300, zi=1200.0)), "thermal[0].w_star_mps", LIMITS["thermal.w_star_mps"]),
    (("gain_m = 100.0", ALLEN.format(w=8.0, zi=1200.0)), "thermal[0].w_star_mps", LIMITS["thermal.w_star_mps"]),
    (("gain_m = 100.0", ALLEN.format(w=2.0, zi=1200.0) + "\nactual = { w_star_mps = 1e-300 }"),
     "thermal[0].actual.w_star_mps", LIMITS["thermal.w_star_mps"]),
    (("gain_m = 100.0", 'gain_m = 100.0\nmodel = "gaussian"\npeak_mps = 1e-9'), "thermal[0].peak_mps",
     LIMITS["thermal.peak_mps"]),
    (("gain_m = 100.0", 'gain_m = 100.0\nmodel = "gaussian"\nradius_m = 1e-6'), "thermal[0].radius_m",
     LIMITS["thermal.radius_m"]),
    (("gain_m = 100.0", "gain_m = 10.0\nzi_m = 20.0"), "thermal[0].zi_m", LIMITS["thermal.zi_m"]),
]


@pytest.mark.parametrize("edit, field, limit", OUT_OF_RANGE)
def test_thermal_strength_and_size_out_of_range(tmp_path, capsys, edit, field, limit):
    old, new = edit
    path = write(tmp_path, GOOD.replace(old, new, 1))
    assert main(["plan", str(path), "-o", str(tmp_path / "p.json")]) == 2
    err = one_line_error(capsys)
    assert str(path) in err and field in err and limit.text() in err
    assert not (tmp_path / "p.json").exists()


def test_allen_ranges_come_from_real_convective_days():
    w_star = LIMITS["thermal.w_star_mps"]
    assert w_star.holds(0.5) and w_star.holds(6.0) and not w_star.holds(0.49) and not w_star.holds(6.01)


def test_balancing_area_smaller_than_the_thermals_is_refused(tmp_path, capsys):
    """area_m2 = 1 made Allen's mass balance sink the air at 8,539 m/s."""
    path = write(tmp_path, GOOD + "\n[environment]\narea_m2 = 1.0\n")
    assert main(["plan", str(path)]) == 2
    err = one_line_error(capsys)
    assert "environment.area_m2 = 1.0" in err and "m/s" in err


def test_a_realistic_balancing_area_is_kept(tmp_path):
    scenario = load_scenario(write(tmp_path, GOOD + "\n[environment]\narea_m2 = 1.0e7\n"))
    assert scenario.environment.area_m2 == 1.0e7


@pytest.mark.parametrize("planner_line, start", [("ceiling_m = 200.0", "altitude_m = 300.0"),
                                                 ("ceiling_m = 200.0", "energy_m = 5000.0")])
def test_ceiling_below_a_start_height_is_refused(tmp_path, capsys, planner_line, start):
    text = GOOD.replace("reserve_m = 30.0", "reserve_m = 30.0\n" + planner_line).replace("altitude_m = 300.0", start)
    path = write(tmp_path, text)
    assert main(["plan", str(path)]) == 2
    err = one_line_error(capsys)
    assert "planner.ceiling_m = 200.0" in err and "glider[0]" in err


def test_ceiling_above_the_start_is_kept(tmp_path):
    text = GOOD.replace("reserve_m = 30.0", "reserve_m = 30.0\nceiling_m = 450.0")
    assert load_scenario(write(tmp_path, text)).planner.ceiling_m == 450.0


@pytest.mark.parametrize("spec", ["{ uniform = [0.0, 5.0] }", "{ uniform = [-0.5, 0.5] }", "{ normal = [0.5, 0.1] }"])
def test_a_missing_probability_outside_0_1_is_refused(tmp_path, spec):
    base = write(tmp_path, GOOD)
    sweep = write(tmp_path, f'[sweep]\nname = "p"\nbase = "{base.name}"\nsamples = 2\n[vary]\n'
                            f"thermal_missing_probability = {spec}\n", "sweep.toml")
    with pytest.raises(ValueError) as caught:
        load_sweep(sweep)
    assert "vary.thermal_missing_probability" in str(caught.value) and "[0, 1]" in str(caught.value)


WIND = "\n[environment]\nwind = {{ from_deg = 90.0, speed_mps = {speed} }}\n"     # from the east: a headwind


@pytest.mark.parametrize("model", ["thesis", "physical"])
def test_a_wind_at_or_above_the_airspeed_makes_the_plan_infeasible(tmp_path, capsys, model):
    """The thesis model called a 25 m/s headwind "ok, margin 741 m" while the glider was blown 4 km back."""
    text = GOOD.replace("reserve_m = 30.0", f'reserve_m = 30.0\nenergy_model = "{model}"\ncruise_speed_mps = 12.0')
    path = write(tmp_path, text + WIND.format(speed=25.0))
    assert main(["plan", str(path), "-o", str(tmp_path / "p.json")]) == 3
    err = capsys.readouterr().err
    assert "wind of 25 m/s" in err and "12 m/s" in err


def test_a_wind_below_the_airspeed_still_plans(tmp_path):
    text = GOOD.replace("reserve_m = 30.0", 'reserve_m = 30.0\nenergy_model = "thesis"\ncruise_speed_mps = 12.0')
    path = write(tmp_path, text + WIND.format(speed=3.0))
    assert main(["plan", str(path), "-o", str(tmp_path / "p.json")]) == 0
