"""Mesh convergence of the constant-strain elements and Richardson's extrapolation
(``piezowing.convergence``) on cases with exact solutions: the Mattiasson tip-load cantilever
(tests/reference_solutions/elastica.py) and the Euler-Bernoulli cantilever's bending frequencies
(tests/reference_solutions/cantilever.py). Asserted: the observed order is 2, the Richardson
estimate of the fine mesh's error is the true error, and the extrapolated value is far closer."""

from __future__ import annotations

import numpy as np
import pytest

from piezowing.beam.section import sectional_mass_matrix
from piezowing.convergence import observed_order, richardson
from piezowing.kernels import nodal_states
from piezowing.model import ModelBuilder
from piezowing.solvers.modal import solve_modal
from piezowing.solvers.static import StaticSettings, solve_static
from reference_solutions.cantilever import bending_frequencies
from reference_solutions.elastica import tip_dead_load

L, EI, M = 1.5, 2.0, 0.3  # m, N m^2, kg/m


def _beam(ne, k=0.0):
    mb = ModelBuilder()
    mb.add_segment(ne, L, np.diag([1e9, 5.0, EI, 200.0]), sectional_mass_matrix(M))
    if k:
        mb.add_point_load(3 * ne - 1, force_N=(0.0, 0.0, k * EI / L**2))
    return mb.build().arrays


def _tip_w(ne, k):
    sa = _beam(ne, k)
    st = solve_static(sa, StaticSettings(rtol=1e-12))
    return float(nodal_states(st.x, st.v, sa)[0][-1, 0, 2])


@pytest.mark.parametrize("k", [1.0, 5.0])
def test_tip_deflection_second_order_and_richardson(k):
    exact = tip_dead_load(k).w_over_L * L
    w8, w16, w32 = (_tip_w(ne, k) for ne in (8, 16, 32))
    p = float(observed_order(w8, w16, w32))
    assert 1.9 < p < 2.1, p  # constant-strain elements: second order (measured 2.001, 2.004)
    ext, est = richardson(w16, w32)
    err32 = abs(w32 - exact)
    # the estimate is the fine mesh's error to its O(h^4) remainder: within 5 % (measured 0.02-0.08 %)
    assert abs(est - err32) <= 0.05 * err32
    # extrapolated: the error falls by more than 100x (measured 4e-8, 1.3e-7 relative vs 2.2e-4, 1.7e-4)
    assert abs(ext - exact) <= 1e-2 * err32


def test_bending_frequencies_second_order_and_richardson():
    ref = bending_frequencies(EI, M, L, 3) / (2 * np.pi)
    f = []
    for ne in (8, 16, 32):
        sa = _beam(ne)
        x = np.zeros(sa.layout.n)
        res = solve_modal(sa, x, x, n_modes=6)
        flat = [fr for fr, lab in zip(res.frequency_hz, res.labels) if lab == "flat bending"][:3]
        f.append(np.array(flat))
    p = observed_order(*f)
    assert np.all((p > 1.9) & (p < 2.1)), p  # measured 2.000, 2.029, 2.073 for the first three
    ext, est = richardson(f[1], f[2])
    err = np.abs(f[2] - ref)
    # the estimate holds to 10 % (measured 0.01, 0.5, 1.3 %: the higher modes are less asymptotic)
    np.testing.assert_array_less(np.abs(est - err), 0.1 * err)
    # extrapolated: 1e-8, 9e-6, 5e-5 relative against 1.7e-4, 1.6e-3, 4.1e-3 (32 elements)
    np.testing.assert_array_less(np.abs(ext - ref), 0.05 * err)


def test_richardson_and_order_input_checks():
    with pytest.raises(ValueError, match="ratio must be > 1"):
        richardson(1.0, 2.0, ratio=1.0)
    assert np.isnan(observed_order(1.0, 2.0, 1.5))  # differences change sign: no asymptotic range
    ext, est = richardson([1.0, 4.0], [1.75, 4.0])  # u_h = u + c h^2: exact from two meshes
    np.testing.assert_allclose(ext, [2.0, 4.0])
    np.testing.assert_allclose(est, [0.25, 0.0])
