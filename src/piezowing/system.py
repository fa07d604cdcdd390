"""The coupled electro-mechanical system: state layout, residual and tangent (Numba kernels).

Every unknown is written as a second-order coordinate ``X`` with rate ``V = Xdot`` and
acceleration ``A = Xddot``; first-order physical states are the *rates* of their coordinate:

=========  ==========  ======================  ==========================================
block      size        coordinate X            rate V = Xdot
=========  ==========  ======================  ==========================================
strain     4 ne        eps (1/m, -)            strain rate
port       n_port      flux linkage (V s)      port voltage v (V)
rl         n_rl        charge of R-L branch    branch current (A)
=========  ==========  ======================  ==========================================

Residual rows (FORMULATION.md sec. 4, seed Eqs. 13-14):

* strain:   ``J^T (M hddot - f_ext) + C epsdot + K (eps - eps0) - sum_p B_p v_p``
* port (network):  ``B_p . epsdot + C_p vdot_p + sum_q G_pq v_q + i_rl(p)``
* port (prescribed voltage): ``(C_p / tau) (v_p - u_p(t))`` with ``tau = 1 ms`` for scaling
* rl:       ``L didt + R i - v_port``

The residual costs O(ne): nodal motion comes from forward directional derivatives and the
generalized forces from an adjoint sweep (see :mod:`piezowing.beam.kinematics`). One compiled
kernel, :func:`evaluate`, gives the residual, the tangent's difference columns and the energy
terms; :func:`residual`, :func:`tangent_fd_into` and :func:`powers` are its Python entries.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import types

from piezowing._jit import njit

from . import aot as _aot
from .beam.expmap import N_BASIS
from .beam.kinematics import adjoint_into, forward, forward_scratch_into, inertial_forces_into
from .beam.mass import fill_across_elements, strain_mass_twists_into


PORT_NETWORK = 0
PORT_PRESCRIBED = 1

SIG_CONST = 0
SIG_SINE = 1
SIG_TABLE = 2

_TAU_PRESCRIBED = 1.0e-3


class SystemArrays(NamedTuple):
    """Flat, Numba-friendly description of a discretized model (all SI, float64)."""

    lengths: np.ndarray  # (ne,)
    joints: np.ndarray  # (ne, 4, 4)
    h_root: np.ndarray  # (4, 3)
    stiffness: np.ndarray  # (ne, 4, 4) sectional K (per unit length)
    damping: np.ndarray  # (ne, 4, 4) sectional C (per unit length)
    eps0: np.ndarray  # (4 ne,)
    mass_sec: np.ndarray  # (ne, 4, 4)
    mass_damping: np.ndarray  # (ne,) mass-proportional damping coefficient alpha (1/s): force alpha M hdot
    gravity: np.ndarray  # (3,)
    base_dir: np.ndarray  # (3,) base acceleration direction (m/s^2 per unit signal)
    base_sig: int
    pl_node: np.ndarray  # (npl,) int
    pl_vec: np.ndarray  # (npl, 6) force (N), moment (N m)
    pl_follower: np.ndarray  # (npl,) int 0/1
    pl_sig: np.ndarray  # (npl,) int
    dl_elem: np.ndarray  # (ndl,) int
    dl_vec: np.ndarray  # (ndl, 6) force (N/m), moment (N m/m)
    dl_follower: np.ndarray
    dl_sig: np.ndarray
    sig_kind: np.ndarray  # (nsig,) int
    sig_par: np.ndarray  # (nsig, 4)
    sig_t: np.ndarray  # concatenated tables
    sig_v: np.ndarray
    port_B: np.ndarray  # (np, 4 ne) coupling vectors B_v (C/m... C per unit curvature)
    port_Cp: np.ndarray  # (np,) F
    port_G: np.ndarray  # (np, np) S
    port_kind: np.ndarray  # (np,) int
    port_sig: np.ndarray  # (np,) int prescribed-voltage signal
    port_rl: np.ndarray  # (np,) int index of the R-L branch or -1
    rl_R: np.ndarray  # (nrl,) Ohm
    rl_L: np.ndarray  # (nrl,) H
    rl_port: np.ndarray  # (nrl,) int
    # aerodynamics (empty strip arrays = no aerodynamics); one strip per element at its mid node
    aero_rho: float  # air density, kg/m^3
    aero_U: float  # freestream speed, m/s (air moves along -B_y)
    aero_alpha: float  # root angle of attack of the freestream, rad
    infl_A: np.ndarray  # (N, N) Peters inflow matrices
    infl_b: np.ndarray  # (N,)
    infl_c: np.ndarray  # (N,)
    strip_b: np.ndarray  # (n_strip,) semichord, m
    strip_d: np.ndarray  # (n_strip,) midchord ahead of the reference axis, m
    strip_theta: np.ndarray  # (n_strip,) zero-lift line angle above w_y (incidence - zero-lift angle), rad
    strip_k: np.ndarray  # (n_strip,) lift-slope ratio cl_alpha / (2 pi)
    strip_delay: np.ndarray  # (n_strip,) gust arrival delay, s
    gust_sig: int  # signal index of the vertical gust velocity (m/s), -1 none
    gust_on: int


def sizes(sa: SystemArrays) -> tuple[int, int, int, int]:
    """(n_strain, n_port, n_rl, n_total); inflow states follow the R-L charges."""
    ns = 4 * sa.lengths.shape[0]
    npo = sa.port_Cp.shape[0]
    nrl = sa.rl_R.shape[0]
    return ns, npo, nrl, ns + npo + nrl + n_inflow(sa)


def n_inflow(sa: SystemArrays) -> int:
    return sa.strip_b.shape[0] * sa.infl_b.shape[0]


def step_mass_rows(sa: SystemArrays) -> int:
    """Rows of the array :func:`step_mass_into` fills: the 4 ne strains, plus one gradient row per
    strip when the model has inflow states (the strips' loads act only then)."""
    return 4 * sa.lengths.shape[0] + (sa.strip_b.shape[0] if n_inflow(sa) > 0 else 0)


@njit(cache=True)
def signal(k, t, kind, par, tab_t, tab_v):
    """Value of time signal ``k`` at time ``t`` (index -1 means the constant 1)."""
    if k < 0:
        return 1.0
    kd = kind[k]
    if kd == SIG_CONST:
        return par[k, 0]
    if kd == SIG_SINE:
        return par[k, 3] + par[k, 0] * math.sin(2.0 * math.pi * par[k, 1] * t + par[k, 2])
    i0 = int(par[k, 0])
    i1 = int(par[k, 1])
    if t <= tab_t[i0]:
        return tab_v[i0]
    if t >= tab_t[i1 - 1]:
        return tab_v[i1 - 1]
    j = _segment(tab_t, i0, i1, t)
    w = (t - tab_t[j - 1]) / (tab_t[j] - tab_t[j - 1])
    return (1.0 - w) * tab_v[j - 1] + w * tab_v[j]


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _segment(tab_t, i0, i1, t):
    """Index j with tab_t[j-1] <= t < tab_t[j] for tab_t[i0] < t < tab_t[i1-1] (bisection).

    Written out instead of np.interp / np.searchsorted, whose compiled implementations cost
    about 2 s of first-run compile time.
    """
    lo = i0
    hi = i1 - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if tab_t[mid] <= t:
            lo = mid
        else:
            hi = mid
    return hi


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def signal_rate(k, t, kind, par, tab_t, tab_v):
    """Time derivative of signal ``k`` at ``t`` (the slope of the table segment for tables)."""
    if k < 0:
        return 0.0
    kd = kind[k]
    if kd == SIG_CONST:
        return 0.0
    if kd == SIG_SINE:
        w = 2.0 * math.pi * par[k, 1]
        return par[k, 0] * w * math.cos(w * t + par[k, 2])
    i0 = int(par[k, 0])
    i1 = int(par[k, 1])
    if t <= tab_t[i0] or t >= tab_t[i1 - 1]:
        return 0.0
    j = _segment(tab_t, i0, i1, t)
    return (tab_v[j] - tab_v[j - 1]) / (tab_t[j] - tab_t[j - 1])


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _add_moment(Fn, Hn, m0, m1, m2, scale):
    """Map a moment (in B) at a node onto the conjugate of its frame rows: 1/2 m x w_i."""
    m0 *= 0.5 * scale
    m1 *= 0.5 * scale
    m2 *= 0.5 * scale
    for i in range(3):
        w0 = Hn[1 + i, 0]
        w1 = Hn[1 + i, 1]
        w2 = Hn[1 + i, 2]
        Fn[1 + i, 0] += m1 * w2 - m2 * w1
        Fn[1 + i, 1] += m2 * w0 - m0 * w2
        Fn[1 + i, 2] += m0 * w1 - m1 * w0


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _global(Hn, c0, c1, c2, follower):
    """Vector (c0, c1, c2) in B; for a follower load its components are in the local frame."""
    if follower == 0:
        return c0, c1, c2
    g0 = c0 * Hn[1, 0] + c1 * Hn[2, 0] + c2 * Hn[3, 0]
    g1 = c0 * Hn[1, 1] + c1 * Hn[2, 1] + c2 * Hn[3, 1]
    g2 = c0 * Hn[1, 2] + c1 * Hn[2, 2] + c2 * Hn[3, 2]
    return g0, g1, g2


_WCONS = np.array([[2.0, 1.0, 0.0], [1.0, 4.0, 1.0], [0.0, 1.0, 2.0]]) / 12.0
_WLUMP = np.array([0.25, 0.5, 0.25])


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def external_forces_into(t, lf, H, sa, F):
    """Nodal generalized external forces into ``F`` (3 ne, 4, 3): gravity/base inertia, point,
    distributed."""
    ne = sa.lengths.shape[0]
    for m in range(3 * ne):
        for i in range(4):
            for j in range(3):
                F[m, i, j] = 0.0
    g0 = sa.gravity[0] * lf
    g1 = sa.gravity[1] * lf
    g2 = sa.gravity[2] * lf
    if sa.base_sig >= 0 or sa.base_dir[0] != 0.0 or sa.base_dir[1] != 0.0 or sa.base_dir[2] != 0.0:
        ab = signal(sa.base_sig, t, sa.sig_kind, sa.sig_par, sa.sig_t, sa.sig_v)
        g0 -= ab * sa.base_dir[0]
        g1 -= ab * sa.base_dir[1]
        g2 -= ab * sa.base_dir[2]
    # gravity / inertial load of base acceleration: delta h^T N g
    if g0 != 0.0 or g1 != 0.0 or g2 != 0.0:
        for e in range(ne):
            le = sa.lengths[e]
            for k in range(3):
                wk = _WLUMP[k] * le
                for r in range(4):
                    mr = wk * sa.mass_sec[e, 0, r]
                    F[3 * e + k, r, 0] += mr * g0
                    F[3 * e + k, r, 1] += mr * g1
                    F[3 * e + k, r, 2] += mr * g2
    # point loads
    for i in range(sa.pl_node.shape[0]):
        n = sa.pl_node[i]
        s = lf * signal(sa.pl_sig[i], t, sa.sig_kind, sa.sig_par, sa.sig_t, sa.sig_v)
        pv = sa.pl_vec[i]
        f0, f1, f2 = _global(H[n], pv[0], pv[1], pv[2], sa.pl_follower[i])
        m0, m1, m2 = _global(H[n], pv[3], pv[4], pv[5], sa.pl_follower[i])
        F[n, 0, 0] += f0 * s
        F[n, 0, 1] += f1 * s
        F[n, 0, 2] += f2 * s
        _add_moment(F[n], H[n], m0, m1, m2, s)
    # distributed loads (consistent linear interpolation of nodal intensities)
    for i in range(sa.dl_elem.shape[0]):
        e = sa.dl_elem[i]
        s = lf * signal(sa.dl_sig[i], t, sa.sig_kind, sa.sig_par, sa.sig_t, sa.sig_v)
        if s == 0.0:
            continue
        le = sa.lengths[e]
        fol = sa.dl_follower[i]
        dv = sa.dl_vec[i]
        for m_ in range(3):
            nm = 3 * e + m_
            f0, f1, f2 = _global(H[nm], dv[0], dv[1], dv[2], fol)
            m0, m1, m2 = _global(H[nm], dv[3], dv[4], dv[5], fol)
            has_m = m0 != 0.0 or m1 != 0.0 or m2 != 0.0
            for k in range(3):
                w = _WCONS[k, m_] * le * s
                if w == 0.0:
                    continue
                n = 3 * e + k
                F[n, 0, 0] += w * f0
                F[n, 0, 1] += w * f1
                F[n, 0, 2] += w * f2
                if has_m:
                    _add_moment(F[n], H[n], m0, m1, m2, w)



@njit(cache=True)
def aero_strips(t, H, Hd, Hdd, lam, lamd, sa, F, r_in):
    """Add strip aerodynamic loads (seed Eq. 15) to ``F`` and fill the inflow residual ``r_in``.

    Strip ``e`` sits at the mid node of element ``e``; its loads per unit span are applied as a
    uniform distributed load over the element. The air moves with velocity
    ``U (0, -cos alpha, sin alpha) + (0, 0, w_gust)`` in B.
    """
    ne = sa.strip_b.shape[0]
    N = sa.infl_b.shape[0]
    U = sa.aero_U
    rho = sa.aero_rho
    ca = math.cos(sa.aero_alpha)
    sn = math.sin(sa.aero_alpha)
    for e in range(ne):
        n = 3 * e + 1
        b = sa.strip_b[e]
        d = sa.strip_d[e]
        th = sa.strip_theta[e]
        kl = sa.strip_k[e]
        ct = math.cos(th)
        st = math.sin(th)
        wg = 0.0
        wgd = 0.0
        if sa.gust_on != 0:
            tg = t - sa.strip_delay[e]
            wg = signal(sa.gust_sig, tg, sa.sig_kind, sa.sig_par, sa.sig_t, sa.sig_v)
            wgd = signal_rate(sa.gust_sig, tg, sa.sig_kind, sa.sig_par, sa.sig_t, sa.sig_v)
        # air-relative velocity of the reference point
        u0 = Hd[n, 0, 0]
        u1 = Hd[n, 0, 1] + U * ca
        u2 = Hd[n, 0, 2] - U * sn - wg
        ax0 = H[n, 1, 0]
        ax1 = H[n, 1, 1]
        ax2 = H[n, 1, 2]
        ay0 = ct * H[n, 2, 0] + st * H[n, 3, 0]
        ay1 = ct * H[n, 2, 1] + st * H[n, 3, 1]
        ay2 = ct * H[n, 2, 2] + st * H[n, 3, 2]
        az0 = -st * H[n, 2, 0] + ct * H[n, 3, 0]
        az1 = -st * H[n, 2, 1] + ct * H[n, 3, 1]
        az2 = -st * H[n, 2, 2] + ct * H[n, 3, 2]
        ydot = u0 * ay0 + u1 * ay1 + u2 * ay2
        zdot = u0 * az0 + u1 * az1 + u2 * az2
        # structural normal acceleration (apparent mass); the gust rate enters the inflow forcing
        # only, as the rate of the air-relative downwash (a chord-uniform gust: Wagner-type lag)
        zdd = Hdd[n, 0, 0] * az0 + Hdd[n, 0, 1] * az1 + Hdd[n, 0, 2] * az2
        # angular velocity and acceleration: 1/2 sum w_i x wdot_i, 1/2 sum w_i x wddot_i
        om0 = 0.0
        om1 = 0.0
        om2 = 0.0
        oa0 = 0.0
        oa1 = 0.0
        oa2 = 0.0
        for i in range(3):
            w0 = H[n, 1 + i, 0]
            w1 = H[n, 1 + i, 1]
            w2 = H[n, 1 + i, 2]
            v0 = Hd[n, 1 + i, 0]
            v1 = Hd[n, 1 + i, 1]
            v2 = Hd[n, 1 + i, 2]
            q0 = Hdd[n, 1 + i, 0]
            q1 = Hdd[n, 1 + i, 1]
            q2 = Hdd[n, 1 + i, 2]
            om0 += 0.5 * (w1 * v2 - w2 * v1)
            om1 += 0.5 * (w2 * v0 - w0 * v2)
            om2 += 0.5 * (w0 * v1 - w1 * v0)
            oa0 += 0.5 * (w1 * q2 - w2 * q1)
            oa1 += 0.5 * (w2 * q0 - w0 * q2)
            oa2 += 0.5 * (w0 * q1 - w1 * q0)
        ad = om0 * ax0 + om1 * ax1 + om2 * ax2
        add = oa0 * ax0 + oa1 * ax1 + oa2 * ax2
        lam0 = 0.0
        for j in range(N):
            lam0 += 0.5 * sa.infl_b[j] * lam[e * N + j]
        pi = math.pi
        lift = pi * rho * b * b * (-zdd + ydot * ad - d * add) + kl * 2.0 * pi * rho * b * ydot * (
            -zdot + (0.5 * b - d) * ad - lam0)
        mom = 2.0 * pi * rho * b * b * (kl * (-0.5 * ydot * zdot - 0.5 * d * ydot * ad - 0.5 * ydot * lam0)
                                        - b * b * add / 16.0)
        wl = zdot + d * ad + lam0
        drag = -2.0 * pi * rho * b * wl * wl
        mref = mom + d * lift
        # force (per span) in B: lift along a0_z, drag toward the trailing edge (-a0_y)
        f0 = lift * az0 - drag * ay0
        f1 = lift * az1 - drag * ay1
        f2 = lift * az2 - drag * ay2
        m0 = mref * ax0
        m1 = mref * ax1
        m2 = mref * ax2
        le = sa.lengths[e]
        for k in range(3):
            w = _WLUMP[k] * le
            nk = 3 * e + k
            F[nk, 0, 0] += w * f0
            F[nk, 0, 1] += w * f1
            F[nk, 0, 2] += w * f2
            _add_moment(F[nk], H[nk], m0, m1, m2, w)
        # inflow: A lamdot + (ydot / b) lam - c (-zdd + ydot ad + (b/2 - d) add) = 0   (scaled by b)
        forcing = -zdd + wgd * az2 + ydot * ad + (0.5 * b - d) * add
        for i in range(N):
            acc = 0.0
            for j in range(N):
                acc += sa.infl_A[i, j] * lamd[e * N + j]
            r_in[e * N + i] = b * acc + ydot * lam[e * N + i] - b * sa.infl_c[i] * forcing


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _apparent_mass_add(H, xi, sa, Mff, G, psi_col, psi_row):
    """Add the strips' apparent (non-circulatory) mass ``d r_strain / d A_strain`` to ``Mff`` and
    put the inflow rows' strain-acceleration gradients in ``G``; O(ne^2).

    Strip ``e`` (mid node ``n``) has the plunge acceleration ``zdd = a_z . pddot_n`` and the pitch
    acceleration ``add = a_x . alpha``: in twist coordinates (``xi`` of
    :func:`~piezowing.beam.mass.strain_mass_twists_into`) ``dzdd/dA_d = z_n . xi_d(n)`` with
    ``z_n = (a_z, p_n x a_z)`` and ``dadd/dA_d = t . xi_d(n)`` with ``t = (0, a_x)``. Its lift
    ``-pi rho b^2 (zdd + d add)`` and moment about the reference axis
    ``-pi rho b^2 (d zdd + (d^2 + b^2/8) add)`` act on the element's nodes with the lumping
    weights ``w_k`` of :func:`aero_strips`, i.e. on the twists ``xi_c(n_k)`` through the columns
    ``L_k = w_k [(a_z, p_k x a_z), t]``: strip ``e`` adds ``xi_c(n_k)^T L_k R xi_d(n)`` with
    ``R = pi rho b^2 [[1, d], [d, d^2 + b^2/8]] [z_n; t]``. A strain upstream of the strip moves
    all its nodes by its end twist ``X_c``, so the strips outboard of an element act on its
    strains through the composite ``sum_e (sum_k L_k) R`` (as the structural mass's composite
    inertia; not symmetric here, hence a row and a column vector per strain). The inflow rows of
    strip ``e`` are ``d r_in[e N + i] / d A_d = b c_i G[e, d]``,
    ``G[e, d] = (z_n - (b/2 - d) t) . xi_d(n)``. No strips or no inflow states: nothing added.
    The entries across elements are added to ``psi_col``, ``psi_row`` (the structural ``Psi_d``
    of :func:`~piezowing.beam.mass.fill_across_elements`), not to ``Mff``.
    """
    ne = sa.lengths.shape[0]
    ns = 4 * ne
    nst = sa.strip_b.shape[0]
    if nst == 0 or sa.infl_b.shape[0] == 0:
        return
    if G.shape[0] != nst:
        raise ValueError("step_mass_into: M needs step_mass_rows(sa) = 4 ne + n_strip rows with inflow states")
    if nst > ne:
        raise ValueError("step_mass_into: more strips than elements (strip e sits on element e)")
    rho = sa.aero_rho
    Cmp = np.zeros((6, 6))  # composite sum_e Lsum_e R_e of the strips outboard of the current element
    Ls = np.empty((6, 2))  # Lsum = L_0 + L_1 + L_2 of the current strip (its F = Lsum R has rank 2)
    R = np.empty((2, 6))
    Lw = np.empty((3, 6, 2))  # L_0, L_1, L_2
    L1 = Lw[1]
    L2 = Lw[2]
    tv = np.zeros(6)
    zn = np.empty(6)
    gv = np.empty(6)
    psi = psi_col  # column vectors: M[c, d] += X_c . psi[d] for c upstream of d
    phi = psi_row  # row vectors: M[d, c] += phi[d] . X_c for c upstream of d
    cx = np.empty((4, 6))
    lx = np.empty((4, 2))
    rx = np.zeros((4, 2))  # R xi_d(n) of the element's own strains
    for i in range(nst):
        for d in range(ns):
            G[i, d] = 0.0
    for e in range(ne - 1, -1, -1):
        strip = e < nst
        if strip:
            n = 3 * e + 1
            b = sa.strip_b[e]
            dd = sa.strip_d[e]
            ct = math.cos(sa.strip_theta[e])
            st = math.sin(sa.strip_theta[e])
            tv[3] = H[n, 1, 0]  # t = (0, a_x)
            tv[4] = H[n, 1, 1]
            tv[5] = H[n, 1, 2]
            az0 = -st * H[n, 2, 0] + ct * H[n, 3, 0]
            az1 = -st * H[n, 2, 1] + ct * H[n, 3, 1]
            az2 = -st * H[n, 2, 2] + ct * H[n, 3, 2]
            le = sa.lengths[e]
            ma = math.pi * rho * b * b
            m11 = dd * dd + b * b / 8.0
            # z_n, R, and L_1, L_2, Lsum (the start node's L_0 sees upstream strains only)
            p0 = H[n, 0, 0]
            p1 = H[n, 0, 1]
            p2 = H[n, 0, 2]
            zn[0] = az0
            zn[1] = az1
            zn[2] = az2
            zn[3] = p1 * az2 - p2 * az1
            zn[4] = p2 * az0 - p0 * az2
            zn[5] = p0 * az1 - p1 * az0
            for q in range(6):
                tq = tv[q]
                R[0, q] = ma * (zn[q] + dd * tq)
                R[1, q] = ma * (dd * zn[q] + m11 * tq)
                gv[q] = zn[q] - (0.5 * b - dd) * tq
            for q in range(6):
                Ls[q, 0] = 0.0
                Ls[q, 1] = 0.0
            for k in range(3):
                m = 3 * e + k
                pk0 = H[m, 0, 0]
                pk1 = H[m, 0, 1]
                pk2 = H[m, 0, 2]
                w = _WLUMP[k] * le
                Lk = Lw[k]
                Lk[0, 0] = w * az0
                Lk[1, 0] = w * az1
                Lk[2, 0] = w * az2
                Lk[3, 0] = w * (pk1 * az2 - pk2 * az1)
                Lk[4, 0] = w * (pk2 * az0 - pk0 * az2)
                Lk[5, 0] = w * (pk0 * az1 - pk1 * az0)
                for q in range(6):
                    Lk[q, 1] = w * tv[q]
                    Ls[q, 0] += Lk[q, 0]
                    Ls[q, 1] += Lk[q, 1]
        for jd in range(4):
            d = 4 * e + jd
            X = xi[d, 1]
            Xm = xi[d, 0]
            for q in range(6):
                acc = 0.0
                acct = 0.0
                for r in range(6):
                    acc += Cmp[q, r] * X[r]
                    acct += Cmp[r, q] * X[r]
                cx[jd, q] = acc
                psi[d, q] += acc
                phi[d, q] += acct
            if strip:
                l0 = 0.0
                l1 = 0.0
                for q in range(6):
                    l0 += L1[q, 0] * Xm[q] + L2[q, 0] * X[q]
                    l1 += L1[q, 1] * Xm[q] + L2[q, 1] * X[q]
                lx[jd, 0] = l0
                lx[jd, 1] = l1
                r0 = 0.0
                r1 = 0.0
                for q in range(6):
                    r0 += R[0, q] * Xm[q]
                    r1 += R[1, q] * Xm[q]
                rx[jd, 0] = r0
                rx[jd, 1] = r1
                for q in range(6):
                    # F xi_d(n) = Lsum (R xi_d(n)) into the column vector, R^T (L_1, L_2 parts) into the row one
                    psi[d, q] += Ls[q, 0] * r0 + Ls[q, 1] * r1
                    phi[d, q] += R[0, q] * l0 + R[1, q] * l1
        # the element's own 4 x 4 block: outboard strips through the end twists, its strip directly
        for jc in range(4):
            c = 4 * e + jc
            for jd in range(4):
                d = 4 * e + jd
                acc = 0.0
                for q in range(6):
                    acc += xi[c, 1, q] * cx[jd, q]
                if strip:
                    acc += lx[jc, 0] * rx[jd, 0] + lx[jc, 1] * rx[jd, 1]
                Mff[c, d] += acc
        if strip:
            for q in range(6):
                for r in range(6):
                    Cmp[q, r] += Ls[q, 0] * R[0, r] + Ls[q, 1] * R[1, r]
            for d in range(4 * (e + 1)):
                tw = xi[d, 0] if d >= 4 * e else xi[d, 1]
                acc = 0.0
                for q in range(6):
                    acc += gv[q] * tw[q]
                G[e, d] = acc


@njit(cache=True)  # Python (tests) and, through its C wrapper, the fixed-step loop call it
def step_mass_into(eps, sa, M):
    """The strain columns of ``d r / d A`` at strains ``eps``, the part of the step tangent that
    the fixed-step loop follows between refreshes: ``M[:4 ne]`` (4 ne x 4 ne) gets the strain
    block, the structural mass (:func:`~piezowing.beam.mass.strain_mass_twists_into`) plus the
    strips' apparent mass, and ``M[4 ne:]`` (n_strip rows) the inflow rows' gradients ``G``
    (``d r_in[e N + i] / d A_d = b_e c_i G[e, d]``; see :func:`_apparent_mass_add`)."""
    ne = sa.lengths.shape[0]
    ns = 4 * ne
    H = np.empty((3 * ne, 4, 3))
    xi = np.empty((ns, 2, 6))
    psi = np.empty((ns, 6))
    strain_mass_twists_into(eps, sa.lengths, sa.joints, sa.h_root, sa.mass_sec, M[:ns], H, xi, psi)
    phi = psi.copy()
    _apparent_mass_add(H, xi, sa, M[:ns], M[ns:], psi, phi)
    fill_across_elements(xi, psi, phi, M[:ns])


# a kernel of its own (one call site, in evaluate_into's loop over passes); allocates nothing and
# returns nothing, so it is compiled without reference counts (piezowing._jit; docs/performance.md,
# eleventh and twelfth rounds)
@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _residual_body(x, v, a, t, lf, sa, pw, powers_only, e0, ws, r):
    """Residual r(X, V, A, t) into ``r``; with ``pw`` of length 7 (or 8) also the powers (see
    :func:`_powers_into`).

    ``powers_only`` skips the generalized forces (only the inflow rows are filled). The
    kinematics go into the workspace's ``H, Hd, Hdd, Es, Ap``, recomputed from element ``e0`` on
    (the ones upstream are kept from the previous call: see
    :func:`~piezowing.beam.kinematics.forward_into`); its other arrays are scratch
    (:func:`evaluation_workspace`).
    """
    H, Hd, Hdd, Es, Ap, R, N3, P, E2, cf, A43, Y, gk = ws
    ne = sa.lengths.shape[0]
    ns = 4 * ne
    npo = sa.port_Cp.shape[0]
    nrl = sa.rl_R.shape[0]
    nin = sa.strip_b.shape[0] * sa.infl_b.shape[0]
    i_in = ns + npo + nrl
    for i in range(r.shape[0]):
        r[i] = 0.0
    eps = x[:ns]
    epsd = v[:ns]
    epsdd = a[:ns]
    forward_scratch_into(e0, eps, epsd, epsdd, sa.lengths, sa.joints, sa.h_root, H, Hd, Hdd, Es, Ap, P, E2[0], E2[1],
                         cf)
    Fe = N3[0]
    external_forces_into(t, lf, H, sa, Fe)
    if nin > 0:
        aero_strips(t, H, Hd, Hdd, v[i_in:], a[i_in:], sa, Fe, r[i_in:])
    if pw.shape[0] >= 7:
        _powers_into(x, v, a, Hd, Fe, sa, pw, N3[2])
    if powers_only:
        return
    # mass-proportional damping: inertial forces of hddot + alpha hdot (after the aerodynamics,
    # whose apparent mass sees the motion itself). Explicit loops instead of array expressions
    # throughout: each of those compiles to a kernel of its own (seconds of first-run compile time)
    # (into a copy: Hdd itself is kept for the next call)
    Hi = Hdd
    copied = False
    for e in range(ne):
        al = sa.mass_damping[e]
        if al != 0.0:
            if not copied:
                Hi = N3[1]
                for m in range(3 * ne):
                    for i in range(4):
                        for j in range(3):
                            Hi[m, i, j] = Hdd[m, i, j]
                copied = True
            for k in range(3):
                for i in range(4):
                    for j in range(3):
                        Hi[3 * e + k, i, j] += al * Hd[3 * e + k, i, j]
    Fi = N3[2]
    inertial_forces_into(Hi, sa.lengths, sa.mass_sec, Fi)
    for m in range(3 * ne):
        for i in range(4):
            for j in range(3):
                Fi[m, i, j] -= Fe[m, i, j]
    gen = R[5]
    adjoint_into(eps, Fi, H, Es, Ap, sa.lengths, sa.joints, gen, A43[0], A43[1], Y, gk, A43[2])
    for i in range(ns):
        r[i] = gen[i]
    # stiffness and damping (element K_e = l_e K_s)
    for e in range(ne):
        le = sa.lengths[e]
        for i in range(4):
            acc = 0.0
            for j in range(4):
                acc += le * (sa.stiffness[e, i, j] * (eps[4 * e + j] - sa.eps0[4 * e + j])
                             + sa.damping[e, i, j] * epsd[4 * e + j])
            r[4 * e + i] += acc
    # electrical ports
    for p in range(npo):
        vp = v[ns + p]
        Bp = sa.port_B[p]
        for i in range(ns):
            r[i] -= Bp[i] * vp
        if sa.port_kind[p] == PORT_PRESCRIBED:
            u = lf * signal(sa.port_sig[p], t, sa.sig_kind, sa.sig_par, sa.sig_t, sa.sig_v)
            r[ns + p] = sa.port_Cp[p] / _TAU_PRESCRIBED * (vp - u)
        else:
            acc = sa.port_Cp[p] * a[ns + p]
            for i in range(ns):
                acc += Bp[i] * epsd[i]
            for q in range(npo):
                acc += sa.port_G[p, q] * v[ns + q]
            k = sa.port_rl[p]
            if k >= 0:
                acc += v[ns + npo + k]
            r[ns + p] = acc
    for k in range(nrl):
        p = sa.rl_port[k]
        r[ns + npo + k] = sa.rl_L[k] * a[ns + npo + k] + sa.rl_R[k] * v[ns + npo + k] - v[ns + p]


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _powers_into(x, v, a, Hd, Fe, sa, pw, Fm):
    """Energies and powers for the energy balance (FORMULATION.md sec. 4) into ``pw``.

    ``pw`` = (kinetic, strain, electric_stored, p_ext, p_damp, p_load, p_source); ``Fe`` are the
    nodal external (and aerodynamic) generalized forces, ``Hd`` the nodal rates. A ``pw`` of
    length 8 with ``pw[7] != 0`` asks for the powers without the kinetic energy (``pw[0]`` is left
    as it is; the step loops need it at stored states only), unless mass-proportional damping
    needs it for its power. ``Fm`` (3 ne, 4, 3) is scratch for ``M hdot``.
    """
    ne = sa.lengths.shape[0]
    ns = 4 * ne
    npo = sa.port_Cp.shape[0]
    nrl = sa.rl_R.shape[0]
    kinetic = pw.shape[0] == 7 or pw[7] == 0.0
    for e in range(ne):
        if sa.mass_damping[e] != 0.0:
            kinetic = True  # its power needs hdot^T M hdot
    # sums node by node and element by element (short dependency chains: these loops are
    # latency-bound)
    p_ext = 0.0
    for m in range(3 * ne):
        pm = 0.0
        for i in range(4):
            for j in range(3):
                pm += Fe[m, i, j] * Hd[m, i, j]
        p_ext += pm
    T = pw[0]
    p_mass_damp = 0.0
    if kinetic:
        # T = 1/2 hdot^T M hdot and the mass-proportional damping power alpha hdot^T M hdot,
        # from one product M hdot
        inertial_forces_into(Hd, sa.lengths, sa.mass_sec, Fm)
        T = 0.0
        for e in range(ne):
            te = 0.0
            for k in range(3):
                m = 3 * e + k
                tm = 0.0
                for i in range(4):
                    for j in range(3):
                        tm += Fm[m, i, j] * Hd[m, i, j]
                te += tm
            T += 0.5 * te
            p_mass_damp += sa.mass_damping[e] * te
    U = 0.0
    p_damp = 0.0
    for e in range(ne):
        le = sa.lengths[e]
        ue = 0.0
        pe = 0.0
        for i in range(4):
            di = x[4 * e + i] - sa.eps0[4 * e + i]
            kd = 0.0
            cv = 0.0
            for j in range(4):
                kd += sa.stiffness[e, i, j] * (x[4 * e + j] - sa.eps0[4 * e + j])
                cv += sa.damping[e, i, j] * v[4 * e + j]
            ue += di * kd
            pe += v[4 * e + i] * cv
        U += 0.5 * le * ue
        p_damp += le * pe
    p_damp += p_mass_damp
    E_el = 0.0
    p_load = 0.0
    p_src = 0.0
    for p in range(npo):
        vp = v[ns + p]
        E_el += 0.5 * sa.port_Cp[p] * vp * vp
        if sa.port_kind[p] == PORT_PRESCRIBED:
            i_p = sa.port_Cp[p] * a[ns + p]
            for i in range(ns):
                i_p += sa.port_B[p, i] * v[i]
            p_src += vp * i_p
        else:
            for q in range(npo):
                p_load += vp * sa.port_G[p, q] * v[ns + q]
    for k in range(nrl):
        ik = v[ns + npo + k]
        E_el += 0.5 * sa.rl_L[k] * ik * ik
        p_load += sa.rl_R[k] * ik * ik
    pw[0] = T
    pw[1] = U
    pw[2] = E_el
    pw[3] = p_ext
    pw[4] = p_damp
    pw[5] = p_load
    pw[6] = p_src


@njit(cache=True)
def evaluation_workspace(ne, n):
    """The arrays :func:`evaluate` works in, for ``ne`` elements and ``n`` unknowns.

    ``(H, Hd, Hdd, Es, Ap, R, N3, P, E2, cf, A43, Y, gk)``: the kinematics (H, Hd, Hdd: 3 ne x 4 x 3;
    Es: ne x 2 x 4 x 4; Ap: ne x 3 x 4 x 4; also for
    :func:`~piezowing.beam.kinematics.forward_into`, whose root rates must stay zero), then
    scratch: ``R`` (6, n) the residual, the perturbed residual, the perturbed X, V, A and the
    generalized forces; ``N3`` (3, 3 ne, 4, 3) nodal forces; the forward sweep's ``P``, ``E2``
    and ``cf``; the adjoint's ``A43``, ``Y`` and ``gk``. With these :func:`evaluate` allocates
    nothing per call (docs/performance.md, eleventh round).
    """
    return (np.zeros((3 * ne, 4, 3)), np.zeros((3 * ne, 4, 3)), np.zeros((3 * ne, 4, 3)),
            np.zeros((ne, 2, 4, 4)), np.zeros((ne, 3, 4, 4)), np.zeros((6, n)), np.zeros((3, 3 * ne, 4, 3)),
            np.zeros((N_BASIS, 4, 4)), np.zeros((2, 2, 4, 4)), np.zeros((2, 13)), np.zeros((3, 4, 3)),
            np.zeros((4, 4)), np.zeros(4))


def workspace(sa, n=None):
    """A fresh :func:`evaluation_workspace` for the model ``sa`` (``n`` unknowns: by default the
    model's)."""
    ne = sa.lengths.shape[0]
    return evaluation_workspace_py(ne, sizes(sa)[3] if n is None else int(n))


@njit(cache=True)
def evaluate(x, v, a, t, lf, sa, S, j1, cx, cv, ca, xscale, skip_ext, pw, ws):
    """The system's compiled evaluation: the residual and, on request, tangent columns and powers.

    Returns the residual ``r(X, V, A, t)`` with external loads (and prescribed voltages) scaled
    by ``lf``: a row of the workspace ``ws`` (:func:`evaluate_into` does the work and returns
    nothing, for compiled callers: a function that returns no array is compiled without
    reference counts, see :mod:`piezowing._jit`). The arguments are those of
    :func:`evaluate_into`.
    """
    evaluate_into(x, v, a, t, lf, sa, S, j1, cx, cv, ca, xscale, skip_ext, pw, ws)
    return ws[5][0]


@njit(cache=True)
def evaluate_into(x, v, a, t, lf, sa, S, j1, cx, cv, ca, xscale, skip_ext, pw, ws):
    """:func:`evaluate` without the return value: the residual ``r(X, V, A, t)``, external loads
    (and prescribed voltages) scaled by ``lf``, goes into ``ws[5][0]``.

    * ``j1 > 0``: also columns ``0:j1`` of the tangent ``cx dr/dX + cv dr/dV + ca dr/dA`` into
      ``S`` by one-sided differences of the residual (O(ne) each, so O(ne^2) in all);
      ``skip_ext`` skips the extension columns, which ``EA`` dominates (the time integrator
      refreshes only the twist and bending columns, which follow the configuration).
    * ``pw`` of length 7: the energies and powers at (X, V, A) into it (:func:`_powers_into`;
      length 8 with ``pw[7] != 0``: the powers without the kinetic energy);
      ``j1 < 0`` then skips the generalized forces (only the inflow rows of the returned
      residual are filled, the others are zero).

    One kernel for the three: every compiled kernel that calls the kinematics re-optimizes all
    of their code when it is first compiled, so a tangent and an energy kernel of their own
    would cost seconds of first-run compile time each.

    ``ws``: the arrays it works in (:func:`evaluation_workspace`, sized for the model and for
    ``n`` unknowns; the step loops keep one, Python callers make one: :func:`workspace`). The
    kinematics in it are recomputed from the root on every call. The residual is a row of
    ``ws``: the next call with the same ``ws`` overwrites it.
    """
    ne = sa.lengths.shape[0]
    ns = 4 * ne
    n = x.shape[0]
    R = ws[5]
    if ws[0].shape[0] != 3 * ne or R.shape[1] != n:
        raise ValueError("evaluate: the workspace is sized for another model (see evaluation_workspace)")
    r0 = R[0]
    if j1 > 0:
        rp = R[1]
        xp = R[2]
        vp = R[3]
        ap = R[4]
        for i in range(n):
            xp[i] = x[i]
            vp[i] = v[i]
            ap[i] = a[i]
    else:
        rp = r0
        xp = x
        vp = v
        ap = a
    nopw = pw[:0]
    # passes: the unperturbed one (k = 0), the first-order states' columns (their coordinates
    # and rates do not enter the kinematics: nothing to recompute), then the strain columns from
    # the tip inwards, so that each pass recomputes the kinematics from its element on only and
    # the elements upstream still hold the unperturbed values. One call site of the residual
    # body: the kernel holds one inlined copy of it.
    n_first = max(j1 - ns, 0)
    for k in range(1 + max(j1, 0)):
        if k == 0:
            j = -1
            e0 = 0
        elif k <= n_first:
            j = ns + k - 1
            e0 = ne
        else:
            j = min(j1, ns) - 1 - (k - 1 - n_first)
            e0 = j // 4
        if skip_ext and j >= 0 and j < ns and j % 4 == 0:
            continue
        h = 1.0
        if j >= 0:
            # step sized on the largest of the three perturbations relative to its own scale;
            # the residual does not depend on the coordinates of the first-order states (flux
            # linkage, charge, inflow integral), whose size drifts with time: only their scale
            h = 0.0
            if cx != 0.0:
                xj = abs(x[j]) if j < ns else 0.0
                h = 1.0e-7 * max(xj, xscale[j]) / cx
            if ca != 0.0:
                h = max(h, 1.0e-7 * abs(a[j]) / ca)
            if cv != 0.0:
                h = max(h, 1.0e-7 * abs(v[j]) / cv)
            if cx == 0.0 and cv == 0.0:
                h = 1.0 / ca  # dr/dA alone: the residual is linear in A, a unit step is exact
            xp[j] = x[j] + cx * h
            vp[j] = v[j] + cv * h
            ap[j] = a[j] + ca * h
        _residual_body(xp, vp, ap, t, lf, sa, pw if j < 0 else nopw, j1 < 0, e0, ws, r0 if j < 0 else rp)
        if j < 0:
            continue
        xp[j] = x[j]
        vp[j] = v[j]
        ap[j] = a[j]
        for i in range(S.shape[0]):
            S[i, j] = (rp[i] - r0[i]) / h


@njit(cache=True, inline="always")
def evaluate_residual(ev, x, v, a, t, lf, sa, S0, e0, ws):
    """:func:`evaluate_into` (passed as ``ev``) in its residual-only mode, for compiled callers;
    returns the residual (a row of ``ws``).

    ``ev`` is :func:`evaluate_into` itself, or a first-class function of its signature
    (:func:`evaluate_function_type`) through which the fixed-step loop calls it without holding
    a copy of its code (see :func:`piezowing.solvers.genalpha.march`).

    ``S0`` (0 x 0) and ``e0`` (length 0) are placeholder arrays the caller allocates once. The
    mode arguments are formed at run time here: literal constants passed from compiled code
    would compile another specialization of :func:`evaluate_into` (first-run compile time;
    ``tests/test_compile_specializations.py``). Inlined: no kernel of its own (a kernel taking
    ``evaluate_into`` itself as an argument could not be cached: the dispatcher is a dynamic
    global).
    """
    n = x.shape[0]
    ev(x, v, a, t, lf, sa, S0, n - n, 0.0, 0.0, 0.0, e0, n < 0, e0, ws)
    return ws[5][0]


@njit(cache=True, inline="always")
def evaluate_energies(ev, x, v, a, t, sa, S0, e0, pw, ws):
    """:func:`evaluate_into` in its energies-only mode (see :func:`evaluate_residual`): ``pw`` gets
    (kinetic, strain, electric_stored, p_ext, p_damp, p_load, p_source) at (X, V, A)."""
    n = x.shape[0]
    ev(x, v, a, t, 1.0, sa, S0, -1 - (n - n), 0.0, 0.0, 0.0, e0, n < 0, pw, ws)


#: Numba type of :func:`evaluation_workspace`'s tuple
WORKSPACE_TYPE = types.Tuple((types.float64[:, :, ::1],) * 3 + (types.float64[:, :, :, ::1],) * 2
                             + (types.float64[:, ::1], types.float64[:, :, :, ::1], types.float64[:, :, ::1],
                                types.float64[:, :, :, ::1], types.float64[:, ::1], types.float64[:, :, ::1],
                                types.float64[:, ::1], types.float64[::1]))


def evaluate_signature(sa_type):
    """The Numba signature of :func:`evaluate` for a model whose :class:`SystemArrays` have the
    Numba type ``sa_type`` (the step loop's function type and the ahead-of-time export)."""
    f8 = types.float64
    v1 = types.float64[::1]
    return v1(*evaluate_into_signature(sa_type).args)


def evaluate_into_signature(sa_type):
    """The Numba signature of :func:`evaluate_into` (:func:`evaluate_signature`, returning
    nothing)."""
    f8 = types.float64
    v1 = types.float64[::1]
    return types.none(v1, v1, v1, f8, f8, sa_type, types.float64[:, ::1], types.int64, f8, f8, f8, v1, types.boolean,
                      v1, WORKSPACE_TYPE)


def evaluate_function_type(sa_type):
    """The Numba first-class function type of :func:`evaluate_into`
    (:func:`evaluate_into_signature`): compiled callers that receive ``evaluate_into`` as an
    argument of this type call its compiled code through a pointer instead of linking (and
    re-optimizing) a copy of it and of the whole kinematics into their own code."""
    return types.FunctionType(evaluate_into_signature(sa_type))


def residual(x, v, a, t, lf, sa):
    """Full residual r(X, V, A, t) with external loads (and prescribed voltages) scaled by ``lf``.

    (The Python-side entry of :func:`evaluate` for the residual alone; compiled callers use
    :func:`evaluate` itself: a compiled wrapper would re-optimize the whole kinematics again.)
    """
    e = np.empty(0)
    return evaluate_py(x, v, a, float(t), float(lf), sa, np.empty((0, 0)), 0, 0.0, 0.0, 0.0, e, False, e,
                       workspace(sa, x.shape[0]))


def powers(x, v, a, t, sa):
    """Instantaneous energies and powers for the energy balance (FORMULATION.md sec. 4).

    Returns (kinetic, strain, electric_stored, p_ext, p_damp, p_load, p_source).
    """
    pw = np.zeros(7)
    x = np.ascontiguousarray(x, dtype=float)
    evaluate_py(x, np.ascontiguousarray(v, dtype=float), np.ascontiguousarray(a, dtype=float), float(t), 1.0, sa,
             np.empty((0, 0)), -1, 0.0, 0.0, 0.0, np.empty(0), False, pw, workspace(sa, x.shape[0]))
    return tuple(float(p) for p in pw)


def tangent_fd_into(S, j1, x, v, a, t, lf, cx, cv, ca, xscale, sa, skip_ext):
    """Columns ``0:j1`` of the tangent ``cx dr/dX + cv dr/dV + ca dr/dA`` into ``S`` (in place).

    One-sided differences of the residual (see :func:`evaluate`).
    """
    evaluate_py(x, v, a, float(t), float(lf), sa, S, int(j1), float(cx), float(cv), float(ca), xscale,
             bool(skip_ext), np.empty(0), workspace(sa, np.shape(x)[0]))


def tangent_fd(x, v, a, t, lf, cx, cv, ca, xscale, sa):
    """The whole tangent ``cx dr/dX + cv dr/dV + ca dr/dA`` (see :func:`evaluate`)."""
    n = x.shape[0]
    S = np.zeros((n, n))
    tangent_fd_into(S, n, x, v, a, t, lf, cx, cv, ca, xscale, sa, False)
    return S


def mass_columns(x, v, t, sa):
    """dr/dA exactly: the residual is linear in A, so unit steps difference it without error."""
    x = np.asarray(x, float)
    return tangent_fd(x, np.asarray(v, float), np.zeros_like(x), t, 1.0, 0.0, 0.0, 1.0, np.ones_like(x), sa)


@njit(cache=True)
def tangent_central(x, v, a, t, lf, which, xscale, sa):
    """Central-difference derivative of the residual w.r.t. X (0), V (1) or A (2)."""
    n = x.shape[0]
    S = np.zeros((n, n))
    S0 = np.empty((0, 0))
    e0 = np.empty(0)
    ws = evaluation_workspace(sa.lengths.shape[0], n)
    rp = np.empty(n)
    for j in range(n):
        h = 1.0e-6 * max(abs(x[j]), xscale[j])
        xp = x.copy()
        vp = v.copy()
        ap = a.copy()
        xm = x.copy()
        vm = v.copy()
        am = a.copy()
        if which == 0:
            xp[j] += h
            xm[j] -= h
        elif which == 1:
            vp[j] += h
            vm[j] -= h
        else:
            ap[j] += h
            am[j] -= h
        r = evaluate_residual(evaluate_into, xp, vp, ap, t, lf, sa, S0, e0, ws)
        for i in range(n):
            rp[i] = r[i]  # the next call overwrites r (a row of ws)
        rm = evaluate_residual(evaluate_into, xm, vm, am, t, lf, sa, S0, e0, ws)
        for i in range(n):
            S[i, j] = (rp[i] - rm[i]) / (2.0 * h)
    return S


@njit(cache=True)
def nodal_states(x, v, sa):
    """Nodal H and Hdot for output."""
    ns = 4 * sa.lengths.shape[0]
    H, Hd, _, _, _ = forward(x[:ns], v[:ns], np.zeros(ns), sa.lengths, sa.joints, sa.h_root)
    return H, Hd


# Python-side entries: the ahead-of-time compiled kernels where built (piezowing.aot), else the JIT
# kernels above (compiled callers call those directly)
evaluate_py = _aot.entry("evaluate", evaluate)
tangent_central_py = _aot.entry("tangent_central", tangent_central)
nodal_states_py = _aot.entry("nodal_states", nodal_states)
signal_py = _aot.entry("signal", signal)
evaluation_workspace_py = _aot.entry("evaluation_workspace", evaluation_workspace)
