"""The flutter sweep's eigenvalues (``stability.eigenvalues``: prescribed ports dropped, the
standard problem ``M^-1``) against the generalized eigenproblem of the whole pencil
(``stability.eigen``, QZ with eigenvectors), and the central-difference tangent against
independent differences of the residual."""

from __future__ import annotations

import numpy as np
import pytest

import piezowing as pw
from piezowing.build import build_model
from piezowing.kernels import residual, tangent_central
from piezowing.model.parameters import with_flight_condition
from piezowing.solvers.common import block_scales
from piezowing.solvers.stability import eigen, eigenvalues
from piezowing.solvers.static import solve_static


def _match(a, b):
    """Largest distance from each eigenvalue of ``a`` to the nearest of ``b`` (relative to |b|)."""
    return max(np.min(np.abs(b - z)) / max(abs(z), 1.0) for z in a)


@pytest.mark.parametrize("circuit", ["short", "resistor"])
def test_fast_eigenvalues_are_the_pencils(circuit):
    """The seed wing at 60 m/s (strips, 6 inflow states each, 10 ports); ``short``: the ports'
    voltages are prescribed (rows without inertia, dropped); ``resistor``: every row has inertia."""
    case = pw.load_case("seed_wing_lco_harvesting" if circuit == "resistor" else "seed_wing_flutter")
    sa = with_flight_condition(build_model(case).arrays, speed_m_s=60.0)
    st = solve_static(sa)
    fast = eigenvalues(sa, st.x, st.v)
    full = eigen(sa, st.x, st.v).eigenvalues
    slow = full[np.abs(full) < 2e3]  # up to ~300 Hz: the roots the flutter sweep looks at
    # the same matrices, another algorithm (QZ vs Hessenberg QR): the oscillatory roots agree to
    # 1e-8 of |lambda|; the inflow's clustered real roots near -621 1/s (spacing ~1e-5 relative)
    # are ill-conditioned, 5e-8 measured, so 1e-6 for all
    osc = slow[np.abs(slow.imag) > 0.3]
    assert _match(osc, fast) < 1e-8
    assert _match(slow, fast) < 1e-6
    assert _match(fast[np.abs(fast) < 2e3], full) < 1e-6
    assert fast.size == full.size  # no root lost or invented
    assert np.all(np.diff(-fast.real) >= 0)  # sorted by decreasing real part


def test_central_tangent_columns_match_full_residual_differences():
    """``tangent_central`` recomputes the kinematics from each column's element on; check it
    against differences of the whole residual at a perturbed state of the limit-cycle wing."""
    sa = build_model(pw.load_case("seed_wing_lco_harvesting")).arrays
    n, ns = sa.layout.n, sa.layout.n_strain
    rng = np.random.default_rng(4)
    x = np.zeros(n)
    x[:ns] = 0.02 * rng.standard_normal(ns)
    v = 0.3 * rng.standard_normal(n)
    a = 5.0 * rng.standard_normal(n)
    xs = block_scales(sa)
    for which in (0, 1, 2):
        S = tangent_central(x, v, a, 0.0, 1.0, which, xs, sa)
        ref = np.zeros((n, n))
        for j in range(n if which else ns):  # dr/dX has no first-order columns (see the kernel)
            h = 1e-6 * max(abs(x[j]), xs[j])
            args = [x.copy(), v.copy(), a.copy()]
            argm = [x.copy(), v.copy(), a.copy()]
            args[which][j] += h
            argm[which][j] -= h
            ref[:, j] = (residual(*args, 0.0, 1.0, sa) - residual(*argm, 0.0, 1.0, sa)) / (2 * h)
        # the same differences evaluated another way: rounding only
        np.testing.assert_allclose(S, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    S = tangent_central(x, v, a, 0.0, 1.0, 0, xs, sa)
    dx = np.zeros(n)
    dx[ns:] = 1.0  # the first-order coordinates do not enter the residual
    assert np.array_equal(residual(x + dx, v, a, 0.0, 1.0, sa), residual(x, v, a, 0.0, 1.0, sa))
    assert not S[:, ns:].any()
