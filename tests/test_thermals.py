"""The updraft field: Allen 2006 profile properties, the Gaussian model, mass balance, wind drift, and the
scenario's physical thermal keys."""
from __future__ import annotations

import math

import numpy as np
import pytest

from planner.air import ThermalField, allen_profile
from planner.scenario import ScenarioError, Thermal, load_scenario, wind_vector
from soar.cli import main

ZI = 1200.0


def spec(ident, at, model, strength, size, top) -> Thermal:
    """A thermal of the scenario model with only its physics given (no gain planned)."""
    return Thermal(ident, at, 0.0, None, model, strength, size, top)


def allen(w_star=2.5, zi=ZI, at=(0.0, 0.0), **field):
    return ThermalField([spec("t1", at, "allen", w_star, zi, zi)], **field)


@pytest.mark.parametrize("z", [100.0, 300.0, 600.0, 800.0, 1000.0])
def test_allen_peak_is_at_the_centre_and_matches_w_c(z):
    field = allen()
    r = np.linspace(0.0, 600.0, 601)
    w = field.updraft(r, np.zeros_like(r), np.full_like(r, z))
    assert np.argmax(w) == 0
    _, w_c, w_t, _, _ = allen_profile(np.array([0.0]), np.array([z]), 2.5, ZI)
    assert w[0] == pytest.approx(float(w_c[0]), rel=0.02)
    assert float(w_c[0]) > float(w_t[0]) > 0


def test_allen_downdraft_ring_only_in_allens_band():
    field = allen()
    r = np.linspace(0.0, 800.0, 1601)
    for z in np.linspace(50.0, ZI - 10.0, 40):
        w = field.updraft(r, np.zeros_like(r), np.full_like(r, z))
        _, _, _, r2, _ = allen_profile(np.array([0.0]), np.array([z]), 2.5, ZI)
        zbar = z / ZI
        negative = r[w < -1e-9]
        if 0.5 < zbar < 0.9:
            assert len(negative) > 0 and negative.max() < 2.0 * r2[0] + 1e-6
        else:
            assert len(negative) == 0


def test_no_updraft_above_the_mixing_layer():
    field = allen()
    r = np.linspace(0.0, 500.0, 51)
    for z in (ZI, ZI + 1.0, 2 * ZI):
        assert np.all(field.updraft(r, 0 * r, np.full_like(r, z)) == 0.0)


@pytest.mark.parametrize("z", [300.0, 700.0, 900.0])
def test_environmental_sink_keeps_the_mass_balance(z):
    side = 4000.0
    field = allen(area_m2=side ** 2)
    xs = np.linspace(-side / 2, side / 2, 801)
    X, Y = np.meshgrid(xs, xs)
    W = field.updraft(X, Y, np.full_like(X, z))
    assert W.min() < 0 < W.max()
    assert abs(W.sum()) < 0.1 * W[W > 0].sum()            # net flux within 10 % of the rising flux
    assert abs(ThermalField([spec("t1", (0.0, 0.0), "allen", 2.5, ZI, ZI)]).updraft(X, Y, z + 0 * X).sum()) \
        > abs(W.sum())                                     # and far closer to balance than without the sink


def test_gaussian_model_is_arducopter_style():
    field = ThermalField([spec("g", (100.0, -50.0), "gaussian", 3.0, 60.0, math.inf)])
    r = np.array([0.0, 60.0, 120.0])
    w = field.updraft(100.0 + r, np.full(3, -50.0), np.full(3, 400.0))
    assert w == pytest.approx(3.0 * np.exp(-(r / 60.0) ** 2))


def test_uniform_environmental_sink_is_added_everywhere():
    field = ThermalField([spec("g", (0.0, 0.0), "gaussian", 3.0, 60.0, math.inf)], sink_mps=0.4)
    assert field.updraft(5000.0, 0.0, 100.0) == pytest.approx(-0.4)
    assert field.updraft(0.0, 0.0, 100.0) == pytest.approx(2.6)


@pytest.mark.parametrize("from_deg, expected", [(45.0, (-1, -1)), (135.0, (-1, 1)), (225.0, (1, 1)),
                                                (315.0, (1, -1))])
def test_thermal_drifts_downwind_for_wind_from_each_quadrant(from_deg, expected):
    field = allen(wind_mps=wind_vector(from_deg, 4.0))
    drift = field.centre("t1", 800.0) - field.centre("t1", 0.0)
    assert np.sign(drift).tolist() == list(expected)
    assert np.hypot(*drift) == pytest.approx(4.0 * 800.0 / 2.5)
    # the updraft follows its drifted centre
    c = field.centre("t1", 800.0)
    assert field.updraft(c[0], c[1], 800.0) > field.updraft(0.0, 0.0, 800.0)


SCENARIO = """
[scenario]
name = "field"
[environment]
wind = {{ from_deg = 270.0, speed_mps = 3.0 }}
sink_mps = 0.1
[[glider]]
id = "g1"
start = [0.0, 0.0]
heading_deg = 90.0
goal = [3000.0, 0.0]
altitude_m = 300.0
[[thermal]]
id = "t1"
at = [1500.0, 200.0]
gain_m = 150.0
{extra}
"""


def write(tmp_path, extra):
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(extra=extra))
    return path


def test_field_from_scenario(tmp_path):
    field = ThermalField.of(load_scenario(write(tmp_path, 'model = "allen"\nw_star_mps = 2.5\nzi_m = 1500.0')))
    assert field.wind == pytest.approx([3.0, 0.0])        # from the west: blows east
    assert field.sink_mps == 0.1
    assert field.thermals[0].strength_mps == 2.5 and field.thermals[0].size_m == 1500.0
    c = field.centre("t1", 300.0)
    assert field.updraft(c[0], c[1], 300.0) > 2.0


@pytest.mark.parametrize("extra, field_name", [
    ('zi_m = 100.0', "thermal[0].gain_m"),
    ('model = "bubble"', "thermal[0].model"),
    ('peak_mps = 3.0', "thermal[0].peak_mps"),
    ('w_star_mps = -1.0', "thermal[0].w_star_mps"),
    ('model = "gaussian"\nw_star_mps = 2.0', "thermal[0].w_star_mps"),
    ('updraft = 2.0', "thermal[0].updraft"),
])
def test_bad_physical_values_are_named(tmp_path, capsys, extra, field_name):
    path = write(tmp_path, extra)
    with pytest.raises(ScenarioError, match=field_name.replace("[", r"\[").replace("]", r"\]")):
        ThermalField.of(load_scenario(path))
    assert main(["field", str(path), "--alt", "300", "--png", str(tmp_path / "f.png")]) == 2
    assert field_name in capsys.readouterr().err


def test_soar_field_draws_map_and_profile(tmp_path):
    png = tmp_path / "field.png"
    assert main(["field", str(write(tmp_path, "")), "--alt", "400", "--png", str(png)]) == 0
    assert png.stat().st_size > 20_000
