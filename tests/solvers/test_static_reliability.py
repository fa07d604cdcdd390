"""The static solver does not call nonsense converged; static and modal results say whether the
equilibrium is stable.

1. A non-finite load vector or residual (absurd inputs) is a failure, not the undeformed shape.
2. An element shortened to zero length or beyond (``eps_x <= -1``) stops the solve naming it.
3. The equilibrium's stability (stiffness eigenvalues relative to the elastic stiffness) is on
   the result; the default load stepping finds the stable hanging branch of a very heavy wing.
4. Modal analysis about an unstable equilibrium counts and explains the imaginary frequencies.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from piezowing.beam.section import sectional_mass_matrix
from piezowing.build import build_model
from piezowing.case import Case, load_case
from piezowing.kernels import nodal_states
from piezowing.model import ModelBuilder
from piezowing.solvers.common import SolverError
from piezowing.solvers.modal import solve_modal
from piezowing.solvers.static import StaticSettings, solve_static, stiffness_eigenvalues

L_SEED = 8.0  # m, span of the seed wing


def _seed(mass_factor: float = 1.0, mass_per_length: float | None = None):
    """The built-in seed_wing_static case (gravity), its mass and inertias scaled."""
    d = load_case("seed_wing_static").model_dump()
    for s in d["beam"]["segments"]:
        for k in ("mass_per_length_kg_m", "Ixx_kg_m", "Iyy_kg_m", "Izz_kg_m"):
            s["inertia"][k] *= mass_factor
        if mass_per_length is not None:
            s["inertia"]["mass_per_length_kg_m"] = mass_per_length
    return build_model(Case.model_validate(d)).arrays


def _tip(st, sa):
    H, _ = nodal_states(st.x, st.v, sa)
    return H[-1, 0]


# ------------------------------------------------------------------ 1. non-finite residual
@pytest.mark.parametrize("mass", [1e160, 1e308], ids=["inf-norm", "nan-entries"])
def test_non_finite_load_vector_is_a_failure(mass):
    """1e160 kg/m: finite loads whose norm overflows (before: the undeformed state returned as
    converged with residual inf); 1e308 kg/m: inf/nan entries (before: 13 halvings and
    'reference nan')."""
    sa = _seed(mass_per_length=mass)
    with pytest.raises(SolverError, match="load vector on the initial state is not finite"):
        solve_static(sa)


# ------------------------------------------------------------------ 2. zero length
EA_SOFT = 10.0  # N: a deliberately soft bar so that a moderate load crushes it


def _crushed_bar(ne=4, P_over_EA=2.5):
    """A straight cantilever of length 1 m under an axial dead tip load P = 2.5 EA along -x:
    the 'equilibrium' of the linear constitutive law is eps_x = -2.5 (negative length)."""
    mb = ModelBuilder()
    mb.add_segment(ne, 1.0, np.diag([EA_SOFT, 5.0, 2.0e3, 2.0e4]), sectional_mass_matrix(1.0))
    mb.add_point_load(3 * ne - 1, force_N=(-P_over_EA * EA_SOFT, 0.0, 0.0))
    return mb.build().arrays


def test_newton_does_not_cross_zero_length():
    """Before: converged in 2 iterations to eps_x = -2.5 in every element."""
    sa = _crushed_bar()
    with pytest.raises(SolverError, match=r"element \d of 4 .*shortened to zero length.*eps_x = ") as exc:
        solve_static(sa)
    ex = exc.value.partial.x[0:16:4]
    # the last accepted state is physical: every iterate keeps 10 % of the remaining length
    assert np.all(ex > -1.0), ex
    # it got as close as the load allows: zero length at the load factor 1/2.5 = 0.4, so the
    # accepted load factor is within 1e-2 of it (measured 0.3999...)
    assert exc.value.partial.history[-1][0] == pytest.approx(0.4, abs=1e-2)


def test_equilibrium_beyond_zero_length_is_not_converged():
    """Started at the (non-physical) equilibrium itself, Newton converges at once; before, that
    state was returned."""
    sa = _crushed_bar()
    y0 = np.zeros(16)
    y0[0::4] = -2.5
    with pytest.raises(SolverError, match=r"element 1 of 4 \(index 0\).*at the equilibrium.*eps_x = -2.5 <= -1"):
        solve_static(sa, y0=y0)


# ------------------------------------------------------------------ 3. stability, heavy wing
HEAVY = 1000.0


@pytest.fixture(scope="module")
def heavy():
    return _seed(HEAVY)


@pytest.fixture(scope="module")
def heavy_fine(heavy):
    """Independent reference: 200 equal increments of gravity, each from the previous
    equilibrium (natural-parameter continuation; no step control involved)."""
    sa = heavy
    g = sa.loads.gravity.copy()
    y = None
    for k in range(1, 201):
        sk = sa._replace(loads=sa.loads._replace(gravity=g * k / 200))
        st = solve_static(sk, StaticSettings(load_steps=1), y0=y)
        assert st.load_steps == 1  # each increment converged in one step from the previous state
        y = np.r_[st.x[sa.layout.strain], st.v[sa.layout.port]]
    return st


@pytest.mark.parametrize("settings", [StaticSettings(), StaticSettings(load_steps=50)], ids=["default", "50-steps"])
def test_heavy_wing_reaches_the_stable_hanging_branch(heavy, heavy_fine, settings):
    """Before: the default (one load step) ended on an S-curled shape, tip x = -0.97 m."""
    st = solve_static(heavy, settings)
    tip, ref = _tip(st, heavy), _tip(heavy_fine, heavy)
    assert st.stable and st.n_unstable == 0 and st.note == ""
    # the hanging beam is stiffened by its own tension: measured min eigenvalue 0.9956 of the
    # elastic stiffness; 0.5 says 'positive definite with margin'
    assert st.min_stiffness_eigenvalue > 0.5
    # 919 N/m on EI = 2710 N m^2 over 8 m: the wing hangs (measured tip x = 1.405 m, z = -7.42 m)
    assert tip[0] < 0.25 * L_SEED and tip[2] < -0.9 * L_SEED
    # same equilibrium as the fine continuation: both converge to rtol 1e-10 of the load, so
    # 1e-6 L leaves room for the conditioning of the hanging beam (measured ~1e-13 m)
    np.testing.assert_allclose(tip, ref, rtol=0, atol=1e-6 * L_SEED)
    assert heavy_fine.stable


def test_large_step_lands_on_an_unstable_branch_and_says_so():
    """One full load step without the safeguards (no shape limit, no stability retries) from the
    undeformed wing 1500 times as heavy: Newton lands on an S-curled equilibrium, converged but
    reported unstable; the default solver reaches the stable hanging branch."""
    sa = _seed(1500.0)
    st = solve_static(sa, StaticSettings(max_rotation_step=1e9, max_axial_step=1e9, stability_retries=0))
    assert _tip(st, sa)[0] < 0.0  # the S-curl: the tip is behind the root (measured -1.29 m)
    assert not st.stable
    # measured eigenvalue -1.97 of the elastic stiffness: one unstable direction
    assert st.n_unstable == 1 and st.min_stiffness_eigenvalue < -0.1
    assert "unstable equilibrium: 1 negative stiffness eigenvalue" in st.note
    default = solve_static(sa)
    assert default.stable and _tip(default, sa)[0] > 0.0  # hanging: measured tip x = +1.12 m


def test_seed_wing_static_is_stable_and_one_step():
    """The common case keeps its single load step and two Newton iterations."""
    sa = _seed()
    st = solve_static(sa)
    assert st.stable and st.load_steps == 1 and st.iterations == 2
    # gravity pre-load is small (tip 8.6 cm on 8 m): measured 0.9999..., within 1e-3 of the elastic
    assert st.min_stiffness_eigenvalue == pytest.approx(1.0, abs=1e-3)


# ------------------------------------------------------------------ 4. column beyond buckling
L_COL, EI_FLAT, EI_CHORD = 1.5, 2.0, 20.0  # m, N m^2, N m^2
P_CR = math.pi**2 * EI_FLAT / (4 * L_COL**2)  # Euler load of the cantilever in flat bending, N


def _column(P_over_Pcr, ne=8):
    mb = ModelBuilder()
    mb.add_segment(ne, L_COL, np.diag([1e6, 5.0, EI_FLAT, EI_CHORD]), sectional_mass_matrix(1.0))
    mb.add_point_load(3 * ne - 1, force_N=(-P_over_Pcr * P_CR, 0.0, 0.0))
    return mb.build().arrays


def test_straight_column_beyond_buckling_is_reported_unstable():
    """The straight shape is an equilibrium at any load (no imperfection): beyond the Euler
    load in flat bending (and below the chordwise one, 10x higher) it has one unstable direction."""
    st = solve_static(_column(2.0))
    assert np.abs(st.x[0:32:4] + 2.0 * P_CR / 1e6).max() < 1e-12  # still straight: eps_x = -P/EA
    assert not st.stable and st.n_unstable == 1
    # the lowest eigenvalue ~ 1 - P/P_cr for the first buckling mode (geometric stiffness linear
    # in P): measured -1.0 at P = 2 P_cr; -0.5 allows for the 8-element mesh and mode mixing
    assert st.min_stiffness_eigenvalue < -0.5
    below = solve_static(_column(0.5))
    assert below.stable and below.min_stiffness_eigenvalue == pytest.approx(0.5, abs=0.05)  # 1 - 0.5; mesh ~1 %


def test_modal_about_a_buckled_column_counts_imaginary_frequencies():
    sa = _column(2.0)
    st = solve_static(sa)
    mr = solve_modal(sa, st.x, st.v, n_modes=4)
    # independent count: negative eigenvalues of the (symmetric) tangent modal used
    n_neg = int(np.count_nonzero(np.linalg.eigvalsh(mr.stiffness) < 0))
    assert mr.n_unstable == n_neg == st.n_unstable == 1
    assert np.count_nonzero(mr.frequency_hz < 0) == 1 and mr.frequency_hz[0] < 0  # the imaginary one, first
    assert "1 negative stiffness eigenvalue" in mr.note and "reported negative" in mr.note


def test_modal_about_a_stable_equilibrium_has_no_note():
    sa = _seed()
    st = solve_static(sa)
    mr = solve_modal(sa, st.x, st.v, n_modes=3)
    assert mr.n_unstable == 0 and mr.note == "" and np.all(mr.frequency_hz > 0)


def test_stiffness_eigenvalues_are_one_for_the_elastic_stiffness():
    """K = K_el gives all eigenvalues 1 (the normalization)."""
    sa = _seed()
    Kel = np.zeros((40, 40))
    for e in range(10):
        Kel[4 * e : 4 * e + 4, 4 * e : 4 * e + 4] = sa.beam.lengths[e] * sa.beam.stiffness[e]
    np.testing.assert_allclose(stiffness_eigenvalues(Kel, sa), 1.0, rtol=1e-12)  # exact up to roundoff
