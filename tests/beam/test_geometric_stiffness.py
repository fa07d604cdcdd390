"""The analytic second strain derivatives of the kinematic chain (``beam.hessian``) against
central differences of the analytic first derivatives (the adjoint ``J^T F`` and the closed-form
``dE``), and the Jacobian it forms alongside against ``kinematics.jacobian``."""

from __future__ import annotations

import numpy as np
import pytest

from piezowing._jit import njit
from piezowing.beam import hessian, kinematics
from piezowing.beam.expmap import expm_strain_d2


@njit(cache=True)
def _hessian(eps, F, lengths, joints, h_root, want_j):
    ne = lengths.shape[0]
    z = np.zeros_like(eps)
    H, _, _, Es, _ = kinematics.forward(eps, z, z, lengths, joints, h_root)
    K = np.zeros((4 * ne, 4 * ne))
    J = np.zeros((3 * ne if want_j else 0, 4, 3, 4 * ne))
    hessian.nodal_work_hessian_add(eps, F, H, Es, lengths, joints, 1.0, K, J)
    return K, J


@njit(cache=True)
def _gradient(eps, F, lengths, joints, h_root):
    z = np.zeros_like(eps)
    H, _, _, Es, Ap = kinematics.forward(eps, z, z, lengths, joints, h_root)
    return kinematics.adjoint(eps, F, H, Es, Ap, lengths, joints)


@njit(cache=True)
def _element_hessian(eps, s, Y):
    W = np.empty((7, 4, 4))
    T = np.empty((8, 4, 4))
    Hs = np.zeros((4, 4))
    hessian.element_powers_into(eps, W)
    hessian.expm_hessian_inner_into(eps, s, Y, W, T, Hs, 1.0)
    return Hs


@njit(cache=True)
def _derivative(eps, s, b):
    W = np.empty((7, 4, 4))
    T = np.empty((3, 4, 4))
    out = np.empty((4, 4))
    hessian.element_powers_into(eps, W)
    hessian.expm_derivative_into(eps, s, b, W, T, out)
    return out


def _rotation(rng, size):
    w = rng.normal(size=3) * size
    t = np.linalg.norm(w)
    k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / t
    return np.eye(3) + np.sin(t) * k + (1 - np.cos(t)) * k @ k


def _chain(ne, seed, curvature):
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.2, 0.5, ne)
    joints = np.tile(np.eye(4), (ne, 1, 1))
    for e in range(ne):
        joints[e, 1:, 1:] = _rotation(rng, 0.3)
    h_root = np.zeros((4, 3))
    h_root[1:] = _rotation(rng, 0.5)
    eps = rng.normal(size=4 * ne) * curvature
    F = rng.normal(size=(3 * ne, 4, 3))
    return eps, F, lengths, joints, h_root


@pytest.mark.parametrize("curvature", [1e-3, 0.5, 3.0], ids=["small", "moderate", "series-closed-form"])
def test_hessian_of_the_nodal_work_matches_differences_of_the_adjoint(curvature):
    """Random chain (joints, root frame, loads on every node's 12 components). ``mu l^2`` spans
    the Taylor-series branch of the phi functions (< 4) and the closed form (3.0 per unit strain
    over ~0.5 m elements reaches mu s^2 ~ 6)."""
    eps, F, lengths, joints, h_root = _chain(6, 1, curvature)
    K, _ = _hessian(eps, F, lengths, joints, h_root, False)
    ref = np.zeros_like(K)
    h = 1e-6
    for j in range(eps.size):
        ep, em = eps.copy(), eps.copy()
        ep[j] += h
        em[j] -= h
        ref[:, j] = (_gradient(ep, F, lengths, joints, h_root) - _gradient(em, F, lengths, joints, h_root)) / (2 * h)
    scale = np.abs(ref).max()
    # central differences with h = 1e-6 on O(1) curvatures: truncation ~1e-12, rounding ~1e-10
    assert np.abs(K - ref).max() <= 1e-8 * scale
    # the Hessian of a scalar: symmetric (the element blocks to rounding, the rest by construction)
    assert np.abs(K - K.T).max() <= 1e-14 * scale


def test_element_hessian_matches_the_closed_form_second_derivative():
    """``d^2 <Y, E(s)>`` against ``<Y, d2E[u, w]>`` of ``expmap.expm_strain_d2``, an independent
    implementation of the same closed form (matrix products instead of contractions)."""
    rng = np.random.default_rng(7)
    for mu_scale in (1e-4, 1.0, 4.0):
        eps = rng.normal(size=4) * mu_scale
        Y = rng.normal(size=(4, 4))
        s = 0.7
        Hs = _element_hessian(eps, s, Y)
        ref = np.empty((4, 4))
        for a in range(4):
            for b in range(4):
                _, _, _, d2E = expm_strain_d2(eps, s, np.eye(4)[a], np.eye(4)[b])
                ref[a, b] = np.sum(Y * d2E)
        # the same formula evaluated two ways: rounding only
        np.testing.assert_allclose(Hs, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
        for b in range(4):
            _, dE, _, _ = expm_strain_d2(eps, s, np.eye(4)[b], np.eye(4)[b])
            np.testing.assert_allclose(_derivative(eps, s, b), dE, rtol=0, atol=1e-13 * max(np.abs(dE).max(), 1.0))


def test_the_jacobian_formed_alongside_is_the_kinematics_one():
    eps, F, lengths, joints, h_root = _chain(5, 3, 0.8)
    _, J = _hessian(eps, F, lengths, joints, h_root, True)
    ref = kinematics.jacobian(eps, lengths, joints, h_root)
    # the same products in another order: rounding only
    np.testing.assert_allclose(J, ref, rtol=0, atol=1e-14 * np.abs(ref).max())
