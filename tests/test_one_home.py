"""What is defined once is used from its one home: Allen's model (the flight's compiled one-point field against
the vectorised definition), a gain's declaration (its name, unit, range and note in ``sim.params``, its value in
each aircraft's params.toml, its property in the JSBSim systems), the compass and height-range conversions and
the local frame of a scenario."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.air import ThermalField, point_updraft
from planner.scenario import Thermal, wind_vector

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
def fields(draw) -> ThermalField:
    n = draw(st.integers(0, 4))
    wind = wind_vector(draw(st.floats(0.0, 360.0)), draw(st.sampled_from([0.0, 2.0]) | st.floats(0.0, 10.0)))
    area = draw(st.none() | st.floats(1e6, 1e8))
    return ThermalField([draw(thermals(f"t{k}")) for k in range(n)], wind, draw(st.floats(0.0, 1.0)), area)


@settings(max_examples=300, deadline=None)
@given(fields(), st.lists(st.tuples(metres, metres, st.floats(-10.0, 4000.0)), min_size=1, max_size=40))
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
