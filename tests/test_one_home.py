"""What is defined once is used from its one home: Allen's model (the flight's compiled one-point field against
the vectorised definition), a gain's declaration (its name, unit, range and note in ``sim.params``, its value in
each aircraft's params.toml, its property in the JSBSim systems), the compass and height-range conversions and
the local frame of a scenario."""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.air import ThermalField, point_updraft
from planner.aircraft import AircraftError, autopilot_parameter, params_file
from planner.conversions import compass_deg, compass_to_complex, height_of_range, range_of_height
from planner.scenario import Scenario, Thermal, wind_vector
from sim.geodesy import DEFAULT_ORIGIN, scenario_frame
from sim.params import JSBSIM_SECTIONS, SECTIONS, load_params

ROOT = Path(__file__).resolve().parent.parent
AIRCRAFT = ("coopsoar-uav", "sgs126")

metres = st.floats(-3000.0, 3000.0, allow_nan=False)


@st.composite
def thermals(draw, ident: str) -> Thermal:
    at = (draw(metres), draw(metres))
    if draw(st.booleans()):
        zi = draw(st.floats(200.0, 3500.0))
        return Thermal(ident, at, 0.0, None, "allen", draw(st.floats(0.3, 6.0)), zi, zi)
    return Thermal(ident, at, 0.0, None, "gaussian", draw(st.floats(0.3, 6.0)), draw(st.floats(10.0, 400.0)),
                   draw(st.floats(100.0, 3500.0)))


@st.composite
def thermal_fields(draw) -> ThermalField:
    n = draw(st.integers(0, 4))
    wind = wind_vector(draw(st.floats(0.0, 360.0)), draw(st.sampled_from([0.0, 2.0]) | st.floats(0.0, 10.0)))
    area = draw(st.none() | st.floats(1e6, 1e8))
    return ThermalField([draw(thermals(f"t{k}")) for k in range(n)], wind, draw(st.floats(0.0, 1.0)), area)


@settings(max_examples=300, deadline=None)
@given(thermal_fields(), st.lists(st.tuples(metres, metres, st.floats(-10.0, 4000.0)), min_size=1, max_size=40))
def test_the_compiled_point_field_is_allens_model_as_defined(field, points):
    """The flight's one-point field (``point_updraft``, also ``ThermalField.updraft_at``) gives the vectorised
    definition's updraft on random fields of every model, with wind, uniform and environmental sink, in and out
    of the cores and above the mixing layer (to rounding: the two forms add the drift in another order)."""
    x, y, z = (np.array(c) for c in zip(*points))
    one_point = point_updraft(field)
    at_points = np.array([one_point(a, b, c) for a, b, c in points])
    assert np.allclose(at_points, field.updraft(x, y, z), rtol=0.0, atol=1e-12)
    assert [field.updraft_at(a, b, c) for a, b, c in points] == at_points.tolist()
    assert point_updraft(field) is one_point                       # compiled once per field


def test_every_gain_jsbsim_reads_is_declared_once_and_every_declared_one_has_its_property():
    """The gains of the inner loops and the guidance law are declared in sim.params (unit, range, note) and are
    the ``ap/gain/<name>`` properties of the JSBSim systems, no more and no fewer; the other sections are the
    Python autopilot's and have none."""
    declared = {f.name for section in JSBSIM_SECTIONS for f in fields(SECTIONS[section])}
    in_xml = set()
    for path in (ROOT / "aircraft" / "systems").glob("*.xml"):
        text = " ".join(node.text or "" for node in ET.parse(path).iter())
        in_xml |= set(re.findall(r"ap/gain/([A-Za-z0-9_]+)", text))
    assert declared and in_xml == declared
    others = {f.name for section, kind in SECTIONS.items() if section not in JSBSIM_SECTIONS for f in fields(kind)}
    assert not others & in_xml
    for kind in SECTIONS.values():
        for f in fields(kind):
            low, high = f.metadata["range"]
            assert low < high and f.metadata["unit"] and f.metadata["note"], f.name


@pytest.mark.parametrize("aircraft", AIRCRAFT)
def test_each_aircraft_gives_values_only_and_the_planner_reads_the_same_ones(aircraft):
    text = params_file(aircraft).read_text()
    assert not re.search(r"^\s*(value|range|note)\s*=", text, re.MULTILINE)
    params = load_params(aircraft)
    assert autopilot_parameter(aircraft, "thermal", "bank_deg") == params.thermal.bank_deg
    assert autopilot_parameter(aircraft, "centring", "max_bank_deg") == params.centring.max_bank_deg


def test_the_planners_reader_does_not_fall_back_silently(tmp_path, monkeypatch):
    """An aircraft whose params.toml lacks the circling bank, or has none, is an error for the planner too: it
    must not predict the climb of a circle the autopilot would not fly."""
    folder = tmp_path / "aircraft" / "lacking"
    folder.mkdir(parents=True)
    monkeypatch.setattr("planner.aircraft.aircraft_folder", lambda name: tmp_path / "aircraft" / name)
    with pytest.raises(AircraftError, match="has no autopilot parameters"):
        autopilot_parameter("lacking", "thermal", "bank_deg")
    (folder / "params.toml").write_text("[thermal]\nsettle_s = 20.0\n")
    with pytest.raises(AircraftError, match=r"thermal.bank_deg = None must be a finite number"):
        autopilot_parameter("lacking", "thermal", "bank_deg")


@given(st.floats(-720.0, 720.0), st.floats(0.1, 30.0))
def test_compass_degrees_and_the_local_frame_convert_both_ways(heading_deg, speed_mps):
    """North is +y, east is +x, headings turn clockwise; a wind *from* a heading blows along its opposite."""
    direction = compass_to_complex(heading_deg)
    assert abs(direction) == pytest.approx(1.0)
    assert 0.0 <= compass_deg(direction) < 360.0
    assert compass_to_complex(compass_deg(direction)) == pytest.approx(direction, abs=1e-12)
    east, north = wind_vector(heading_deg, speed_mps)
    assert complex(east, north) == pytest.approx(-speed_mps * direction, abs=1e-9)
    assert compass_to_complex(0.0) == pytest.approx(1j) and compass_to_complex(90.0) == pytest.approx(1.0)


@given(st.floats(0.0, 6000.0), st.floats(0.0, 500.0), st.floats(1.0, 80.0))
def test_height_and_range_convert_both_ways(height_m, reserve_m, glide_ratio):
    range_m = range_of_height(height_m, reserve_m, glide_ratio)
    assert (range_m >= 0) == (height_m >= reserve_m)
    assert height_of_range(range_m, reserve_m, glide_ratio) == pytest.approx(height_m, abs=1e-9)


def test_a_scenarios_local_frame_is_around_its_origin_else_the_default():
    here = Scenario("s", (), (), (), origin=(47.0, 8.0))
    assert scenario_frame(here).to_geodetic(0.0, 0.0)[:2] == pytest.approx((47.0, 8.0))
    assert (scenario_frame(Scenario("s", (), (), ())).lat0, scenario_frame(Scenario("s", (), (), ())).lon0) == \
        DEFAULT_ORIGIN
