"""External loads on the beam: gravity, base acceleration, point and distributed loads.

Loads become nodal generalized forces conjugate to the nodal ``H = [p; w_x; w_y; w_z]``
(:mod:`piezowing.beam.kinematics`): a force ``f`` at a node acts on the position row, a moment
``m`` on the frame rows as ``1/2 m x w_i`` (:func:`add_moment`). Follower loads are given in the
local frame (:func:`to_body`). Distributed intensities are interpolated linearly over an element
and integrated with the consistent weights :data:`CONSISTENT_WEIGHTS`; inertial loads use the
lumped weights :data:`LUMP_WEIGHTS` (1/4, 1/2, 1/4 of the element length at its three nodes).
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from .signals import signal


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def add_moment(Fn, Hn, m0, m1, m2, scale):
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
def to_body(Hn, c0, c1, c2, follower):
    """Vector (c0, c1, c2) in B; for a follower load its components are in the local frame."""
    if follower == 0:
        return c0, c1, c2
    g0 = c0 * Hn[1, 0] + c1 * Hn[2, 0] + c2 * Hn[3, 0]
    g1 = c0 * Hn[1, 1] + c1 * Hn[2, 1] + c2 * Hn[3, 1]
    g2 = c0 * Hn[1, 2] + c1 * Hn[2, 2] + c2 * Hn[3, 2]
    return g0, g1, g2


CONSISTENT_WEIGHTS = np.array([[2.0, 1.0, 0.0], [1.0, 4.0, 1.0], [0.0, 1.0, 2.0]]) / 12.0
LUMP_WEIGHTS = np.array([0.25, 0.5, 0.25])


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def external_forces_into(t, lf, H, beam, loads, signals, F):
    """Nodal generalized external forces into ``F`` (3 ne, 4, 3), scaled by the load factor ``lf``:
    gravity and the inertial load of the base acceleration (lumped; on the attached bodies at
    their nodes), point loads, distributed
    loads (consistent). ``H`` are the nodal positions and frames; ``beam``, ``loads`` and
    ``signals`` the model's :class:`~piezowing.model.parameters.BeamParams`,
    :class:`~piezowing.model.parameters.LoadParams` and
    :class:`~piezowing.model.parameters.SignalTable`."""
    ne = beam.lengths.shape[0]
    for m in range(3 * ne):
        for i in range(4):
            for j in range(3):
                F[m, i, j] = 0.0
    g0 = loads.gravity[0] * lf
    g1 = loads.gravity[1] * lf
    g2 = loads.gravity[2] * lf
    if loads.base_sig >= 0 or loads.base_dir[0] != 0.0 or loads.base_dir[1] != 0.0 or loads.base_dir[2] != 0.0:
        ab = signal(loads.base_sig, t, signals)
        g0 -= ab * loads.base_dir[0]
        g1 -= ab * loads.base_dir[1]
        g2 -= ab * loads.base_dir[2]
    # gravity / inertial load of base acceleration: delta h^T N g
    if g0 != 0.0 or g1 != 0.0 or g2 != 0.0:
        for e in range(ne):
            le = beam.lengths[e]
            for k in range(3):
                wk = LUMP_WEIGHTS[k] * le
                for r in range(4):
                    mr = wk * beam.mass_sec[e, 0, r]
                    F[3 * e + k, r, 0] += mr * g0
                    F[3 * e + k, r, 1] += mr * g1
                    F[3 * e + k, r, 2] += mr * g2
        for q in range(beam.pm_node.shape[0]):
            n = beam.pm_node[q]
            for r in range(4):
                mr = beam.pm_mass[q, 0, r]
                F[n, r, 0] += mr * g0
                F[n, r, 1] += mr * g1
                F[n, r, 2] += mr * g2
    # point loads
    for i in range(loads.pl_node.shape[0]):
        n = loads.pl_node[i]
        s = lf * signal(loads.pl_sig[i], t, signals)
        pv = loads.pl_vec[i]
        f0, f1, f2 = to_body(H[n], pv[0], pv[1], pv[2], loads.pl_follower[i])
        m0, m1, m2 = to_body(H[n], pv[3], pv[4], pv[5], loads.pl_follower[i])
        F[n, 0, 0] += f0 * s
        F[n, 0, 1] += f1 * s
        F[n, 0, 2] += f2 * s
        add_moment(F[n], H[n], m0, m1, m2, s)
    # distributed loads (consistent linear interpolation of nodal intensities)
    for i in range(loads.dl_elem.shape[0]):
        e = loads.dl_elem[i]
        s = lf * signal(loads.dl_sig[i], t, signals)
        if s == 0.0:
            continue
        le = beam.lengths[e]
        fol = loads.dl_follower[i]
        dv = loads.dl_vec[i]
        for m_ in range(3):
            nm = 3 * e + m_
            f0, f1, f2 = to_body(H[nm], dv[0], dv[1], dv[2], fol)
            m0, m1, m2 = to_body(H[nm], dv[3], dv[4], dv[5], fol)
            has_m = m0 != 0.0 or m1 != 0.0 or m2 != 0.0
            for k in range(3):
                w = CONSISTENT_WEIGHTS[k, m_] * le * s
                if w == 0.0:
                    continue
                n = 3 * e + k
                F[n, 0, 0] += w * f0
                F[n, 0, 1] += w * f1
                F[n, 0, 2] += w * f2
                if has_m:
                    add_moment(F[n], H[n], m0, m1, m2, w)


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def depend_on_configuration(loads):
    """Whether the nodal forces of :func:`external_forces_into` change with the nodes' ``H``:
    follower loads (given in the local frame) and moments (mapped onto the frame rows through
    the frames themselves, :func:`add_moment`). Gravity and dead forces do not."""
    for i in range(loads.pl_node.shape[0]):
        if loads.pl_follower[i] != 0:
            return True
        for k in range(3, 6):
            if loads.pl_vec[i, k] != 0.0:
                return True
    for i in range(loads.dl_elem.shape[0]):
        if loads.dl_follower[i] != 0:
            return True
        for k in range(3, 6):
            if loads.dl_vec[i, k] != 0.0:
                return True
    return False
