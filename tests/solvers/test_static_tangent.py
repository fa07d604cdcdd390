"""The static equilibrium's analytic tangent (``system.static_system_into`` through
``solvers.static.StaticProblem``) against central differences of its own residual, on every kind
of load: dead forces and gravity (the geometric stiffness alone), follower forces and moments,
distributed follower loads, the steady strip aerodynamics at speed, and ports in each static mode.
The residual itself is checked against the dynamic residual at rest (``kernels.residual``)."""

from __future__ import annotations

import numpy as np
import pytest

import piezowing as pw
from piezowing.beam.section import sectional_mass_matrix
from piezowing.build import build_model
from piezowing.kernels import residual
from piezowing.model import ModelBuilder
from piezowing.piezo.circuits import STATIC_DISCHARGED, STATIC_OPEN, STATIC_PRESCRIBED
from piezowing.solvers.static import StaticProblem, solve_static


def _fd_tangent(problem, y, lf):
    m = y.size
    K = np.empty((m, m))
    for j in range(m):
        h = 1e-6 * max(abs(y[j]), 1e-3 if j < problem.sa.layout.n_strain else 1.0)
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        K[:, j] = (problem.residual(yp, lf) - problem.residual(ym, lf)) / (2 * h)
    return K


def _beam(kind):
    rng = np.random.default_rng(5)
    mb = ModelBuilder()
    K = np.diag([2e6, 40.0, 60.0, 900.0])
    K[2, 3] = K[3, 2] = 20.0  # bending coupling
    rot = np.array([[1.0, 0, 0], [0, np.cos(0.4), -np.sin(0.4)], [0, np.sin(0.4), np.cos(0.4)]])
    mb.add_segment(4, 1.0, K, sectional_mass_matrix(0.8))
    mb.add_segment(4, 0.8, 0.7 * K, sectional_mass_matrix(0.5), rotation=rot)
    tip = 3 * 8 - 1
    mb.set_gravity((0.0, 0.0, -9.81))
    if kind == "dead":
        mb.add_point_load(tip, force_N=(3.0, -4.0, 20.0))
    elif kind == "follower":
        mb.add_point_load(tip, force_N=(1.0, 5.0, 15.0), moment_Nm=(2.0, -3.0, 1.0), follower=True)
        mb.add_point_load(10, moment_Nm=(1.0, 4.0, -2.0))  # a dead moment acts through the frame too
    else:  # distributed follower force and moment
        mb.add_distributed_load(range(8), force_N_m=(0.0, 2.0, 8.0), moment_Nm_m=(0.5, 0.0, -0.3), follower=True)
    sa = mb.build().arrays
    ns = sa.layout.n_strain
    y = 0.05 * rng.standard_normal(ns)  # a bent, twisted, stretched state (not an equilibrium)
    y[0::4] *= 1e-3
    return sa, y


@pytest.mark.parametrize("kind", ["dead", "follower", "distributed"])
def test_static_tangent_matches_central_differences_on_a_jointed_beam(kind):
    sa, y = _beam(kind)
    problem = StaticProblem(sa)
    for lf in (0.6, 1.0):
        r, K = problem.evaluate(y, lf)
        ref = _fd_tangent(problem, y, lf)
        scale = np.abs(ref).max()
        # central differences with a 1e-6 relative step: rounding ~1e-10 of the elastic scale
        assert np.abs(K - ref).max() <= 1e-7 * scale, (kind, lf, np.abs(K - ref).max() / scale)
    # the residual is the dynamic residual's strain rows at rest
    x = np.zeros(sa.layout.n)
    x[: y.size] = y
    r_dyn = residual(x, np.zeros_like(x), np.zeros_like(x), 0.0, 1.0, sa)[: y.size]
    np.testing.assert_allclose(problem.residual(y, 1.0), r_dyn, rtol=0, atol=1e-12 * np.abs(r_dyn).max())
    if kind == "dead":
        # conservative loads: a symmetric tangent (the Hessian of the potential energy)
        assert np.abs(K - K.T).max() <= 1e-12 * np.abs(K).max()


def test_static_tangent_of_the_seed_wing_at_speed_with_ports():
    """The limit-cycle wing at 3 deg root incidence (strip loads at 72.5 m/s, gravity, 10 ports)
    at its static equilibrium and at a perturbed state, with the ports in each static mode."""
    case = pw.load_case("seed_wing_lco_harvesting")
    d = case.model_dump(mode="json")
    d["aerodynamics"]["root_aoa_deg"] = 3.0
    sa = build_model(pw.load_case(d)).arrays
    ns, npo = sa.layout.n_strain, sa.layout.n_port
    st = solve_static(sa)
    y_eq = np.r_[st.x[:ns], st.v[sa.layout.port]]
    rng = np.random.default_rng(2)
    y_pert = y_eq + np.r_[0.01 * rng.standard_normal(ns), 3.0 * rng.standard_normal(npo)]
    problem = StaticProblem(sa, ramp=True)
    problem.modes = np.array([STATIC_OPEN, STATIC_DISCHARGED, STATIC_PRESCRIBED] * 3 + [STATIC_OPEN], dtype=np.int64)
    for y in (y_eq, y_pert):
        for lf in (0.5, 1.0):
            _, K = problem.evaluate(y, lf)
            ref = _fd_tangent(problem, y, lf)
            # the strips' trigonometry is differenced (O(h^2) ~ 1e-12): rounding dominates
            err = np.abs(K - ref).max(axis=0) / np.abs(ref).max()
            assert err.max() <= 1e-7, (lf, int(np.argmax(err)), err.max())
    # the aerodynamic stiffness is present and not symmetric (non-conservative loads)
    _, K = problem.evaluate(y_eq, 1.0)
    Ks = K[:ns, :ns]
    assert np.abs(Ks - Ks.T).max() > 1e-6 * np.abs(Ks).max()
