"""The finite-difference tangent of the coupled system (``kernels.tangent_fd_into``).

The time integrator's Newton iteration uses ``S = cx dr/dX + cv dr/dV + dr/dA``. It is checked
against central differences of each part and against the directional derivative of the
residual, with the coordinates of the first-order states (flux linkage, inflow integral) made
large: they drift without bound in long runs, and a step sized on them once made the inflow
columns 0.5 % wrong (one-sided differences over a quadratic drag term), which cost the limit-
cycle runs a factor ~2 in Newton work.
"""

import numpy as np
import pytest

import piezowing as pw
from piezowing.build import build_model
from piezowing.solvers.common import block_scales
from piezowing.solvers.genalpha import GeneralizedAlpha
from piezowing.solvers.static import solve_static
from piezowing.kernels import (
    evaluation_workspace,
    workspace,
    mass_columns,
    residual,
    tangent_central,
    tangent_fd,
    tangent_fd_into,
)


@pytest.fixture(scope="module", params=[(0.0, 0.0), (0.02, 1.5)], ids=["no_drag", "profile_drag"])
def lco_state(request):
    """A perturbed state of the limit-cycle wing, without and with a profile drag polar
    (cd0, cd2 per rad^2): the drag's |V| and polar angle enter the velocity columns."""
    sa = build_model(pw.load_case("seed_wing_lco_harvesting")).arrays
    cd0, cd2 = request.param
    ne = sa.aero.strip_b.size
    sa = sa._replace(aero=sa.aero._replace(strip_cd0=np.full(ne, cd0), strip_cd2=np.full(ne, cd2)))
    ns, npo, nrl, n = (sa.layout.n_strain, sa.layout.n_port, sa.layout.n_rl, sa.layout.n)
    x = solve_static(sa).x.copy()
    rng = np.random.default_rng(3)
    v = 0.5 * rng.standard_normal(n)
    v[ns : ns + npo] = 50.0 * rng.standard_normal(npo)  # port voltages of the LCO's size (V)
    a = 20.0 * rng.standard_normal(n)
    x[:ns] += 0.02 * rng.standard_normal(ns)  # a few degrees of twist and curvature
    x[ns:] = 1.0e3  # long-run flux linkage / inflow integral (the residual does not see them)
    am, af, beta, gamma = GeneralizedAlpha(1e-3, 0.9).coefficients
    h = 1e-3
    cx = beta * (1 - af) / (1 - am) * h * h
    cv = gamma * (1 - af) / (1 - am) * h
    return sa, x, v, a, cx, cv, ns


def test_tangent_matches_central_differences(lco_state):
    sa, x, v, a, cx, cv, ns = lco_state
    xs = block_scales(sa)
    S = tangent_fd(x, v, a, 0.0, 1.0, cx, cv, 1.0, xs, sa)
    ref = (
        cx * tangent_central(x, v, a, 0.0, 1.0, 0, xs, sa)
        + cv * tangent_central(x, v, a, 0.0, 1.0, 1, xs, sa)
        + mass_columns(x, v, 0.0, sa)
    )
    col_err = np.abs(S - ref).max(axis=0) / np.maximum(np.abs(ref).max(axis=0), 1e-300)
    # one-sided differences with a 1e-7 relative step; this random state is far more curved
    # than a converged motion: strain columns 6.5e-5 measured (limit 2e-4); the first-order
    # states' columns (flux, inflow: the residual is at most quadratic there) are held to
    # 5e-5, against 5e-3 with the old step sized on their drifting coordinates: their error is
    # rounding (0.5-1.7e-5 measured on states a few 1e-17 apart)
    assert col_err[:ns].max() < 2e-4, (int(np.argmax(col_err[:ns])), col_err[:ns].max())
    assert col_err[ns:].max() < 5e-5, (ns + int(np.argmax(col_err[ns:])), col_err[ns:].max())


def test_tangent_is_the_directional_derivative(lco_state):
    """r(z + s d) - r(z) - s S d shrinks like s^2: S is the derivative along a Newton update."""
    sa, x, v, a, cx, cv, ns = lco_state
    S = tangent_fd(x, v, a, 0.0, 1.0, cx, cv, 1.0, block_scales(sa), sa)
    r0 = residual(x, v, a, 0.0, 1.0, sa)
    d = np.linalg.solve(S, np.random.default_rng(5).standard_normal(x.size))
    dev = []
    for s in (1e-2, 1e-3):
        r = residual(x + s * cx * d, v + s * cv * d, a + s * d, 0.0, 1.0, sa)
        dev.append(np.abs(r - r0 - s * (S @ d)).max() / np.abs(s * (S @ d)).max())
    # second-order remainder: a 10x smaller step gives a 10x smaller relative deviation
    # (measured 0.107); an error in S would leave a floor that does not shrink with s
    assert dev[1] < 0.2 * dev[0], dev
    assert dev[1] < 1e-2, dev  # relative mismatch of the linear model at s = 1e-3 (measured 4.1e-3)


def test_partial_refresh_fills_only_the_named_columns(lco_state):
    sa, x, v, a, cx, cv, ns = lco_state
    xs = block_scales(sa)
    full = tangent_fd(x, v, a, 0.0, 1.0, cx, cv, 1.0, xs, sa)
    S = np.full_like(full, 7.0)
    tangent_fd_into(S, ns, x, v, a, 0.0, 1.0, cx, cv, 1.0, xs, sa, False)
    np.testing.assert_array_equal(S[:, :ns], full[:, :ns])  # same arithmetic: bit-identical
    assert np.all(S[:, ns:] == 7.0)


def test_mass_columns_exact_for_the_linear_dependence(lco_state):
    sa, x, v, a, cx, cv, ns = lco_state
    M = mass_columns(x, v, 0.0, sa)
    r0 = residual(x, v, np.zeros_like(a), 0.0, 1.0, sa)
    r1 = residual(x, v, a, 0.0, 1.0, sa)
    # the residual is linear in A: r(A) - r(0) = M A to round-off of the residual's terms
    np.testing.assert_allclose(r1 - r0, M @ a, rtol=0, atol=1e-9 * np.abs(M @ a).max())


def test_evaluate_modes_agree(lco_state):
    """evaluate's residual, tangent and energy modes are one kernel: each mode gives what it
    gives alone (the residual it returns while filling the tangent or the powers is the same)."""
    from piezowing.kernels import ENERGIES, evaluate, powers, request

    sa, x, v, a, cx, cv, ns = lco_state
    n = x.size
    xs = block_scales(sa)
    r = residual(x, v, a, 0.0, 1.0, sa)
    S = np.zeros((n, n))
    pw7 = np.zeros(7)
    both = request(n, cx, cv, 1.0, energies=True)  # tangent columns and energies in one call
    r_t = evaluate(x, v, a, 0.0, 1.0, sa, both, xs, S, pw7, workspace(sa))
    np.testing.assert_array_equal(r_t, r)  # same arithmetic: bit-identical
    np.testing.assert_array_equal(S, tangent_fd(x, v, a, 0.0, 1.0, cx, cv, 1.0, xs, sa))
    np.testing.assert_array_equal(pw7, np.array(powers(x, v, a, 0.0, sa)))
    only = np.zeros(7)
    r_p = evaluate(x, v, a, 0.0, 1.0, sa, ENERGIES, np.zeros(0), np.zeros((0, 0)), only, workspace(sa))
    np.testing.assert_array_equal(only, pw7)
    # a reused workspace (as the step loops keep one) holds another state's kinematics: every
    # call recomputes it from the root, so the results are bit-identical to fresh arrays
    ne = sa.beam.lengths.size
    ws = evaluation_workspace(ne, n)
    S2 = np.zeros((n, n))
    evaluate(1.1 * x, 0.9 * v, a, 0.0, 1.0, sa, both, xs, S2, np.zeros(7), ws)
    pw_ws = np.zeros(7)
    r_ws = evaluate(x, v, a, 0.0, 1.0, sa, both, xs, S2, pw_ws, ws)
    np.testing.assert_array_equal(r_ws, r)
    np.testing.assert_array_equal(S2, S)
    np.testing.assert_array_equal(pw_ws, pw7)
    i_in = n - sa.aero.strip_b.size * sa.aero.infl_b.size
    assert not np.any(r_p[:i_in])  # the energies-only mode skips the generalized forces


def test_aerodynamics_do_not_see_mass_proportional_damping(lco_state):
    """The apparent mass and the inflow forcing use the structural acceleration itself; the
    mass-proportional damping force alpha M hdot enters the inertial forces only (a bug found
    when the residual and the energy accounting were merged: the strips saw hddot + alpha hdot)."""
    sa, x, v, a, cx, cv, ns = lco_state
    ne = sa.beam.lengths.shape[0]
    rs = [
        residual(x, v, a, 0.0, 1.0, sa._replace(beam=sa.beam._replace(mass_damping=np.full(ne, al))))
        for al in (0.0, 2.0, 4.0)
    ]
    # inflow rows: independent of alpha (exactly: the same arithmetic)
    i_in = rs[0].size - sa.aero.strip_b.size * sa.aero.infl_b.size
    np.testing.assert_array_equal(rs[1][i_in:], rs[0][i_in:])
    np.testing.assert_array_equal(rs[2][i_in:], rs[0][i_in:])
    # strain rows: the damping force is linear in alpha (round-off of the residual's terms)
    d1 = rs[1][:ns] - rs[0][:ns]
    d2 = rs[2][:ns] - rs[0][:ns]
    assert np.abs(d1).max() > 0
    np.testing.assert_allclose(d2, 2.0 * d1, rtol=0, atol=1e-9 * np.abs(d2).max())
