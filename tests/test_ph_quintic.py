"""PH quintic library against independent numerics: quadrature, finite differences of the Bezier curve, and the
Hermite conditions; CALGO 952's PHquintic example."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from planner.ph import bernstein
from planner.ph.quintic import PHQuintic, curvature_bound, hermite, hermite_interpolants

component = st.floats(-3.0, 3.0, allow_nan=False)
complex_number = st.builds(complex, component, component)
curves = st.builds(PHQuintic, complex_number, complex_number, complex_number, complex_number).filter(
    lambda c: np.abs(c.preimage(np.linspace(0, 1, 201))).min() > 0.3)

CALGO_952 = dict(p0=0.8 + 1.4j, p1=2.4 + 0.8j, p4=2.6 + 4.2j, p5=4.2 + 3.6j)


def bezier_derivatives(curve: PHQuintic, t: float, h: float = 1e-4):
    """First and second derivatives of the Bezier form from its control points, by central differences."""
    p = curve.control_points()
    at = lambda u: complex(bernstein.evaluate(p, u)[0])  # noqa: E731
    first = (at(t + h) - at(t - h)) / (2 * h)
    second = (at(t + h) - 2 * at(t) + at(t - h)) / h ** 2
    return first, second


@settings(max_examples=200, deadline=None)
@given(curves)
def test_arc_length_matches_quadrature(curve):
    numeric = quad(lambda t: abs(curve.hodograph(t)[0]), 0.0, 1.0, epsabs=1e-12, epsrel=1e-12, limit=200)[0]
    assert curve.arc_length() == pytest.approx(numeric, rel=1e-9, abs=1e-12)
    half = quad(lambda t: abs(curve.hodograph(t)[0]), 0.0, 0.37, epsabs=1e-12, limit=200)[0]
    assert float(curve.arc_length_at(0.37)[0]) == pytest.approx(half, rel=1e-9, abs=1e-12)


@settings(max_examples=200, deadline=None)
@given(curves, st.floats(0.05, 0.95))
def test_hodograph_and_curvature_match_finite_differences(curve, t):
    first, second = bezier_derivatives(curve, t)
    assert abs(first - complex(curve.hodograph(t)[0])) <= 1e-6 * max(1.0, abs(first))
    kappa = (first.real * second.imag - first.imag * second.real) / abs(first) ** 3
    assert float(curve.curvature(t)[0]) == pytest.approx(kappa, rel=1e-4, abs=1e-3)


@settings(max_examples=100, deadline=None)
@given(curves, st.floats(0.0, 1.0))
def test_point_at_arc_length_inverts_arc_length(curve, fraction):
    s = fraction * curve.arc_length()
    t = curve.parameter_at_arc_length(s)
    assert float(curve.arc_length_at(t)[0]) == pytest.approx(s, abs=1e-9 * max(1.0, curve.arc_length()))
    assert curve.point_at_arc_length(s) == pytest.approx(complex(curve.point(t)[0]))


@settings(max_examples=100, deadline=None)
@given(curves, st.floats(0.1, 0.9))
def test_split_gives_the_same_curve(curve, t):
    left, right = curve.split(t)
    assert left.arc_length() + right.arc_length() == pytest.approx(curve.arc_length(), rel=1e-12)
    u = np.linspace(0.0, 1.0, 11)
    assert np.allclose(left.point(u), curve.point(t * u))
    assert np.allclose(right.point(u), curve.point(t + (1 - t) * u))


@settings(max_examples=100, deadline=None)
@given(complex_number, complex_number, complex_number, complex_number)
def test_hermite_interpolants_meet_their_end_conditions(p0, d0, p5, d1):
    for curve in hermite_interpolants(p0, d0, p5, d1):
        p = curve.control_points()
        assert p[0] == pytest.approx(p0, abs=1e-9)
        assert p[5] == pytest.approx(p5, abs=1e-9)
        assert complex(curve.hodograph(0.0)[0]) == pytest.approx(d0, abs=1e-9)
        assert complex(curve.hodograph(1.0)[0]) == pytest.approx(d1, abs=1e-9)


def test_calgo_952_example():
    p0, p1, p4, p5 = CALGO_952.values()
    d0, d1 = 5 * (p1 - p0), 5 * (p5 - p4)
    four = hermite_interpolants(p0, d0, p5, d1)
    assert len({round(c.arc_length(), 9) for c in four}) >= 2        # genuinely different solutions
    for c in four:                                                  # the given control points are reproduced
        cp = c.control_points()
        assert cp[1] == pytest.approx(p1) and cp[4] == pytest.approx(p4)
    chosen = hermite(p0, d0, p5, d1)
    turning = [c.total_turning() for c in four]
    assert chosen.total_turning() == pytest.approx(min(turning))
    assert chosen.total_turning() < 2 * math.pi <= max(turning)     # the 'good' one has no loop, others do
    assert chosen.bending_energy() == pytest.approx(min(c.bending_energy() for c in four))


@settings(max_examples=60, deadline=None)
@given(curves)
def test_curvature_bound_encloses_fine_sampling(curve):
    fine = float(np.abs(curve.curvature(np.linspace(0.0, 1.0, 100_001))).max())
    lower, upper = curvature_bound(curve, rel_tol=1e-3)
    assert lower <= fine * (1 + 1e-9) + 1e-12
    assert upper >= fine * (1 - 1e-9) - 1e-12          # rounding leaves ~1e-16 'curvature' on straight lines
    assert upper <= fine * (1 + 2e-3) + 1e-12


def test_bernstein_product_and_split():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=3), rng.normal(size=4)
    t = np.linspace(0, 1, 17)
    assert np.allclose(bernstein.evaluate(bernstein.product(a, b), t), bernstein.evaluate(a, t) * bernstein.evaluate(b, t))
    left, right = bernstein.split(b, 0.3)
    assert np.allclose(bernstein.evaluate(left, t), bernstein.evaluate(b, 0.3 * t))
    assert np.allclose(bernstein.evaluate(right, t), bernstein.evaluate(b, 0.3 + 0.7 * t))


@pytest.mark.parametrize("degree", [1, 3, 5])
def test_power_coefficients_give_the_bernstein_polynomial(degree):
    rng = np.random.default_rng(degree)
    coefficients = rng.normal(size=degree + 1) * 1000 + 1j * rng.normal(size=degree + 1) * 1000
    t = np.linspace(0.0, 1.0, 101)
    power = bernstein.power_coefficients(coefficients.tolist())
    assert len(power) == degree + 1
    assert np.allclose(np.polyval(power, t), bernstein.evaluate(coefficients, t), rtol=0.0, atol=1e-9)
