"""Case -> model translation: geometry conventions of the aerodynamic strips."""

import numpy as np
import pytest

import piezowing as pw
from piezowing.build import build_model


def _case(axis_from_le):
    data = pw.load_case("seed_wing_flutter").model_dump(mode="json")
    data["aerodynamics"]["reference_axis_from_le_m"] = axis_from_le
    return pw.load_case(data)


@pytest.mark.parametrize("axis_from_le, d_expected", [(0.25, 0.0), (0.375, 0.125), (0.125, -0.125)])
def test_midchord_offset_sign(axis_from_le, d_expected):
    # d is the distance of the midchord IN FRONT of the reference axis (FORMULATION sec. 5):
    # an axis behind the midchord (75 % chord) has the midchord 0.125 m ahead of it; exact arithmetic
    sa = build_model(_case(axis_from_le)).arrays
    np.testing.assert_allclose(sa.aero.strip_d, d_expected, atol=1e-15)
    np.testing.assert_allclose(sa.aero.strip_b, 0.25, atol=1e-15)


def test_quarter_chord_axis_has_no_quasi_steady_moment():
    # with the axis at the quarter chord (the thin-airfoil aerodynamic centre) the quasi-steady
    # moment arm b/2 + d vanishes exactly
    sa = build_model(_case(0.125)).arrays
    assert np.all(np.abs(0.5 * sa.aero.strip_b + sa.aero.strip_d) < 1e-15)
