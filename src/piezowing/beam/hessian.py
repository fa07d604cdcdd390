"""Second strain derivatives of the kinematic chain: the geometric stiffness of nodal loads.

For nodal generalized forces ``F`` held fixed, the work ``W(eps) = sum_n <F[n], H[n](eps)>``
has the gradient ``J^T F`` (:func:`~piezowing.beam.kinematics.adjoint`) and the Hessian
``d^2 W / d eps d eps``, the geometric stiffness of the loads (dead loads, gravity and the
current value of any other nodal force). :func:`nodal_work_hessian_add` forms it analytically
in O(ne^2) small operations, with the full Jacobian alongside when a caller needs it for the
loads' own dependence on the configuration (``J^T (dF/dH) J``, composed in
:mod:`piezowing.system`).

The chain (:mod:`piezowing.beam.kinematics`): element ``e`` starts at ``H0_e = G_e H_{e-1,end}``
and its mid and end nodes are ``E_e(s) H0_e`` at ``s = l_e/2, l_e``. With the adjoint
``Lam_e`` (the forces at and beyond the end node of element ``e``, transported there: the reverse
sweep of the adjoint), the gradient is ``dW/d eps_{e,b} = <N_{e,b}, H0_e>`` with

    N_{e,b} = dE_e(l/2)/d eps_b ^T F_mid + dE_e(l)/d eps_b ^T Lam_e,

and the Hessian has two kinds of entries:

* within element ``e``: ``d^2 <Y, E(s)> / d eps_a d eps_b`` with ``Y = F_mid H0^T`` at
  ``s = l/2`` and ``Y = Lam_e H0^T`` at ``s = l`` (:func:`expm_hessian_inner_into`, from the
  closed form of ``E`` in :mod:`piezowing.beam.expmap`);
* between elements ``i < j``: ``<N_{j,b}, dH0_j / d eps_{i,a}>``, the derivative of the start
  node of element ``j`` carried down the chain, ``dH0_{j+1} = G_{j+1} E_j(l) dH0_j`` (and the
  symmetric entry: ``W`` is a scalar function of the strains).
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from .expmap import _coeffs


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _mm4(A, B, out):
    """out = A B (4 x 4)."""
    for i in range(4):
        for j in range(4):
            acc = 0.0
            for k in range(4):
                acc += A[i, k] * B[k, j]
            out[i, j] = acc


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _mmt4(A, B, out):
    """out = A B^T (4 x 4)."""
    for i in range(4):
        for j in range(4):
            acc = 0.0
            for k in range(4):
                acc += A[i, k] * B[j, k]
            out[i, j] = acc


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _tmm4(A, B, out):
    """out = A^T B (4 x 4)."""
    for i in range(4):
        for j in range(4):
            acc = 0.0
            for k in range(4):
                acc += A[k, i] * B[k, j]
            out[i, j] = acc


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _dmat_inner(Z, g):
    """``g[b] = <Z, d a / d eps_b>`` (the sparsity of the kinematic matrix ``a(eps)``)."""
    g[0] = Z[0, 1]
    g[1] = Z[2, 3] - Z[3, 2]
    g[2] = -Z[1, 3] + Z[3, 1]
    g[3] = Z[1, 2] - Z[2, 1]


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _fill_amat(eps, a):
    for i in range(4):
        for j in range(4):
            a[i, j] = 0.0
    a[0, 1] = 1.0 + eps[0]
    a[1, 2] = eps[3]
    a[1, 3] = -eps[2]
    a[2, 1] = -eps[3]
    a[2, 3] = eps[1]
    a[3, 1] = eps[2]
    a[3, 2] = -eps[1]


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _fill_dmat(b, d):
    """``d = d a / d eps_b`` (constant: ``a`` is affine in the strains)."""
    for i in range(4):
        for j in range(4):
            d[i, j] = 0.0
    if b == 0:
        d[0, 1] = 1.0
    elif b == 1:
        d[2, 3] = 1.0
        d[3, 2] = -1.0
    elif b == 2:
        d[1, 3] = -1.0
        d[3, 1] = 1.0
    else:
        d[1, 2] = 1.0
        d[2, 1] = -1.0


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def element_powers_into(eps, W):
    """``W[0:3] = a, a^2, a^3`` and ``W[3:7] = d a / d eps_b`` (b = 0..3) of one element."""
    _fill_amat(eps, W[0])
    _mm4(W[0], W[0], W[1])
    _mm4(W[1], W[0], W[2])
    for b in range(4):
        _fill_dmat(b, W[3 + b])


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def expm_derivative_into(eps, s, b, W, T, out):
    """``out = d E(s) / d eps_b`` (4 x 4) from the element's powers ``W``
    (:func:`element_powers_into`); ``T`` (3, 4, 4) is scratch."""
    c2, c3, c2m, c3m, _, _ = _coeffs(eps, s)
    mub = 2.0 * eps[b] if b > 0 else 0.0
    a = W[0]
    a2 = W[1]
    a3 = W[2]
    d = W[3 + b]
    _mm4(d, a, T[0])  # d a
    _mm4(a, d, T[1])  # a d
    _mm4(T[1], a, T[2])  # a d a
    for i in range(4):
        for j in range(4):
            da2 = 0.0  # d a^2 and a^2 d
            ad2 = 0.0
            for k in range(4):
                da2 += T[0, i, k] * a[k, j]
                ad2 += a2[i, k] * d[k, j]
            out[i, j] = (
                s * d[i, j]
                + (c2m * a2[i, j] + c3m * a3[i, j]) * mub
                + c2 * (T[0, i, j] + T[1, i, j])
                + c3 * (da2 + T[2, i, j] + ad2)
            )


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def expm_hessian_inner_into(eps, s, Y, W, T, Hs, scale):
    """``Hs[a, b] += scale d^2 <Y, E(s)> / d eps_a d eps_b`` (4 x 4, symmetric) from the closed
    form ``E = I + s a + c2(mu) a^2 + c3(mu) a^3`` (:mod:`piezowing.beam.expmap`): with
    ``mu_a = d mu / d eps_a`` and the contractions ``y_n = <Y, a^n>``,
    ``g_n[b] = <Y, d a^n / d eps_b>`` and ``h_n[a, b] = <Y, d^2 a^n / d eps_a d eps_b>``,

        d^2 <Y, E> = (c2'' y2 + c3'' y3) mu_a mu_b + (c2' y2 + c3' y3) mu_ab
                     + mu_a (c2' g2 + c3' g3)_b + mu_b (c2' g2 + c3' g3)_a + c2 h2 + c3 h3.

    ``W``: the element's powers (:func:`element_powers_into`); ``T`` (8, 4, 4) scratch."""
    c2, c3, c2m, c3m, c2mm, c3mm = _coeffs(eps, s)
    a = W[0]
    a2 = W[1]
    a3 = W[2]
    y2 = 0.0
    y3 = 0.0
    for i in range(4):
        for j in range(4):
            y2 += Y[i, j] * a2[i, j]
            y3 += Y[i, j] * a3[i, j]
    # g2 = <Y a^T + a^T Y, d_b>, g3 = <Y a2^T + a^T Y a^T + a2^T Y, d_b>
    Z = T[0]
    aTY = T[1]
    YaT = T[2]
    _tmm4(a, Y, aTY)
    _mmt4(Y, a, YaT)
    for i in range(4):
        for j in range(4):
            Z[i, j] = YaT[i, j] + aTY[i, j]
    g2 = np.empty(4)
    _dmat_inner(Z, g2)
    _mmt4(Y, a2, Z)
    X = T[3]
    _mmt4(aTY, a, X)  # a^T Y a^T
    for i in range(4):
        for j in range(4):
            Z[i, j] += X[i, j]
    _tmm4(a2, Y, X)
    for i in range(4):
        for j in range(4):
            Z[i, j] += X[i, j]
    g3 = np.empty(4)
    _dmat_inner(Z, g3)
    mu = np.empty(4)
    mu[0] = 0.0
    for b in range(1, 4):
        mu[b] = 2.0 * eps[b]
    h2 = np.empty(4)
    h3 = np.empty(4)
    P = T[4]
    Q = T[5]
    for ia in range(4):
        d = W[3 + ia]
        # h2[a, .] = <d^T Y + Y d^T, d_b>
        _tmm4(d, Y, P)  # d^T Y
        _mmt4(Y, d, Q)  # Y d^T
        for i in range(4):
            for j in range(4):
                Z[i, j] = P[i, j] + Q[i, j]
        _dmat_inner(Z, h2)
        # h3[a, .] = <d^T Y a^T + a^T d^T Y + Y a^T d^T + d^T a^T Y + Y d^T a^T + a^T Y d^T, d_b>
        _mmt4(P, a, Z)  # d^T Y a^T
        _tmm4(a, P, X)  # a^T d^T Y
        for i in range(4):
            for j in range(4):
                Z[i, j] += X[i, j]
        _mmt4(YaT, d, X)  # Y a^T d^T
        for i in range(4):
            for j in range(4):
                Z[i, j] += X[i, j]
        _tmm4(d, aTY, X)  # d^T a^T Y
        for i in range(4):
            for j in range(4):
                Z[i, j] += X[i, j]
        _mmt4(Q, a, X)  # Y d^T a^T
        for i in range(4):
            for j in range(4):
                Z[i, j] += X[i, j]
        _mmt4(aTY, d, X)  # a^T Y d^T
        for i in range(4):
            for j in range(4):
                Z[i, j] += X[i, j]
        _dmat_inner(Z, h3)
        for ib in range(4):
            mab = 2.0 if (ia == ib and ia > 0) else 0.0
            val = (
                (c2mm * y2 + c3mm * y3) * mu[ia] * mu[ib]
                + (c2m * y2 + c3m * y3) * mab
                + mu[ia] * (c2m * g2[ib] + c3m * g3[ib])
                + mu[ib] * (c2m * g2[ia] + c3m * g3[ia])
                + c2 * h2[ib]
                + c3 * h3[ib]
            )
            Hs[ia, ib] += scale * val


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def nodal_work_hessian_add(eps, F, H, Es, lengths, joints, scale, K, J):
    """``K += scale d^2 W / d eps d eps`` for ``W = sum_n <F[n], H[n]>`` with ``F`` (3 ne, 4, 3)
    fixed; ``H`` and ``Es`` are the nodes and element propagators at ``eps`` (as the forward
    sweep leaves them). ``K``: at least 4 ne x 4 ne (its strain block is added to). If ``J`` is
    not empty it gets the full Jacobian ``d H[n] / d eps_c`` (3 ne, 4, 3, 4 ne), every entry
    written. O(ne^2); see the module docstring."""
    ne = lengths.shape[0]
    ns = 4 * ne
    want_j = J.shape[0] > 0
    if want_j:
        for n in range(J.shape[0]):
            for i in range(4):
                for c in range(3):
                    for q in range(ns):
                        J[n, i, c, q] = 0.0
    # reverse sweep: Lam_e, the forces at and beyond the end node of element e
    Lam = np.empty((ne, 4, 3))
    lam = np.zeros((4, 3))
    gam = np.empty((4, 3))
    for e in range(ne - 1, -1, -1):
        for i in range(4):
            for c in range(3):
                Lam[e, i, c] = F[3 * e + 2, i, c] + lam[i, c]
        E1 = Es[e, 0]
        E2 = Es[e, 1]
        for i in range(4):
            for c in range(3):
                acc = F[3 * e, i, c]
                for k in range(4):
                    acc += E1[k, i] * F[3 * e + 1, k, c] + E2[k, i] * Lam[e, k, c]
                gam[i, c] = acc
        G = joints[e]
        for i in range(4):
            for c in range(3):
                acc = 0.0
                for k in range(4):
                    acc += G[k, i] * gam[k, c]
                lam[i, c] = acc
    # per element: the derivative matrices dE/d eps_b at both nodes, N_{e,b} and the element block
    W = np.empty((7, 4, 4))
    T = np.empty((8, 4, 4))
    dE = np.empty((ne, 2, 4, 4, 4))  # element, node (mid, end), b, 4 x 4
    N = np.empty((ne, 4, 4, 3))
    Y = np.empty((4, 4))
    Hs = np.empty((4, 4))
    for e in range(ne):
        ee = eps[4 * e : 4 * e + 4]
        element_powers_into(ee, W)
        H0 = H[3 * e]
        for k in range(2):
            s = 0.5 * lengths[e] * (k + 1)
            for b in range(4):
                expm_derivative_into(ee, s, b, W, T, dE[e, k, b])
        for b in range(4):
            for i in range(4):
                for c in range(3):
                    acc = 0.0
                    for k in range(4):
                        acc += dE[e, 0, b, k, i] * F[3 * e + 1, k, c] + dE[e, 1, b, k, i] * Lam[e, k, c]
                    N[e, b, i, c] = acc
        for i in range(4):
            for j in range(4):
                Hs[i, j] = 0.0
        for k in range(2):
            Fk = F[3 * e + 1] if k == 0 else Lam[e]
            for i in range(4):
                for j in range(4):
                    Y[i, j] = Fk[i, 0] * H0[j, 0] + Fk[i, 1] * H0[j, 1] + Fk[i, 2] * H0[j, 2]
            expm_hessian_inner_into(ee, 0.5 * lengths[e] * (k + 1), Y, W, T, Hs, 1.0)
        for i in range(4):
            for j in range(4):
                K[4 * e + i, 4 * e + j] += scale * Hs[i, j]
    # between elements: column (i, a) carried down the chain
    D = np.empty((4, 3))
    D2 = np.empty((4, 3))
    for ie in range(ne):
        H0 = H[3 * ie]
        for a in range(4):
            col = 4 * ie + a
            if want_j:
                for k in range(2):
                    for r in range(4):
                        for c in range(3):
                            acc = 0.0
                            for q in range(4):
                                acc += dE[ie, k, a, r, q] * H0[q, c]
                            J[3 * ie + k + 1, r, c, col] = acc
            if ie == ne - 1:
                continue
            # D = dH0_{ie+1} / d eps_col = G_{ie+1} dE(l) H0_ie
            for r in range(4):
                for c in range(3):
                    acc = 0.0
                    for q in range(4):
                        acc += dE[ie, 1, a, r, q] * H0[q, c]
                    D2[r, c] = acc
            G = joints[ie + 1]
            for r in range(4):
                for c in range(3):
                    acc = 0.0
                    for q in range(4):
                        acc += G[r, q] * D2[q, c]
                    D[r, c] = acc
            for je in range(ie + 1, ne):
                for b in range(4):
                    acc = 0.0
                    for r in range(4):
                        for c in range(3):
                            acc += N[je, b, r, c] * D[r, c]
                    K[4 * je + b, col] += scale * acc
                    K[col, 4 * je + b] += scale * acc
                if want_j:
                    for r in range(4):
                        for c in range(3):
                            J[3 * je, r, c, col] = D[r, c]
                    for k in range(2):
                        Ek = Es[je, k]
                        for r in range(4):
                            for c in range(3):
                                acc = 0.0
                                for q in range(4):
                                    acc += Ek[r, q] * D[q, c]
                                J[3 * je + k + 1, r, c, col] = acc
                if je < ne - 1:
                    # carry on: D <- G_{je+1} E_je(l) D
                    E2 = Es[je, 1]
                    for r in range(4):
                        for c in range(3):
                            acc = 0.0
                            for q in range(4):
                                acc += E2[r, q] * D[q, c]
                            D2[r, c] = acc
                    G = joints[je + 1]
                    for r in range(4):
                        for c in range(3):
                            acc = 0.0
                            for q in range(4):
                                acc += G[r, q] * D2[q, c]
                            D[r, c] = acc
