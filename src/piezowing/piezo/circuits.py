"""Piezoelectric ports and the circuits across them: residual rows, energies and powers.

A port is a harvester (or a group wired in parallel) with coupling vector ``B_p`` and
capacitance ``C_p``; its coordinate is the flux linkage, whose rate is the port voltage
``v_p`` (:mod:`piezowing.model.layout`). The rows, with ``lf`` the load factor:

* strains:  ``- sum_p B_p v_p``  (the converse piezoelectric effect, :func:`coupling_add`)
* port (network):  ``B_p . epsdot + C_p vdot_p + sum_q G_pq v_q + i_rl(p)``  (charge balance)
* port (prescribed voltage):  ``(C_p / tau) (v_p - lf u_p(t) - v_fb,p)``, ``tau`` = :data:`TAU_PRESCRIBED_S`,
  with the rate feedback ``v_fb,p`` of an actively driven port (:func:`feedback_voltage`; zero
  without)
* R-L branch ``k`` on port ``p``:  ``L_k di_k/dt + R_k i_k - v_p``
* port in a circuit network: the network's row (:mod:`piezowing.piezo.network`)

The resistive network ``G`` holds loads across single ports and across ports wired in series.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ..loads.signals import signal

#: a port whose charge balance couples it to its resistive network and R-L branch
PORT_NETWORK = 0
#: a port whose voltage follows a signal (actuation, or 0 V for a short)
PORT_PRESCRIBED = 1

#: a port that is an element of a circuit network (its row: :func:`piezowing.piezo.network.network_rows_into`)
PORT_CIRCUIT = 2

#: time constant of the prescribed-voltage rows (s): scales them like the charge balance
TAU_PRESCRIBED_S = 1.0e-3


#: a port's equation at a static equilibrium (no current flows): it keeps its charge (open:
#: ``B_p . (eps - eps0) + C_p v_p = 0``), it is discharged through its load (``C_p v_p = 0``), or
#: its voltage is prescribed (the prescribed-voltage row)
STATIC_OPEN, STATIC_DISCHARGED, STATIC_PRESCRIBED = 0, 1, 2


def static_port_modes(circuit) -> np.ndarray:
    """Each port's equation at a static equilibrium (:data:`STATIC_OPEN`, ...): prescribed ports
    hold their voltage, a port with a load network (conductance or R-L branch) is discharged,
    any other port is open."""
    npo = circuit.port_kind.shape[0]
    loaded = np.any(np.reshape(circuit.port_G, (npo, npo)) != 0, axis=1) | (circuit.port_rl >= 0)
    modes = np.where(loaded, STATIC_DISCHARGED, STATIC_OPEN).astype(np.int64)
    modes[circuit.port_kind == PORT_PRESCRIBED] = STATIC_PRESCRIBED
    return modes


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def static_port_rows_into(t, lf, y, ns, modes, circuit, signals, eps0, r, K):
    """The ports' rows of the static equilibrium (unknowns ``y`` = strains, then port voltages)
    into ``r[ns:]`` and, unless ``K`` is empty, their derivatives into ``K[ns:, :]`` (every entry
    of those rows written)."""
    m = y.shape[0]
    tangent = K.shape[0] > 0
    for p in range(m - ns):
        i = ns + p
        if tangent:
            for j in range(m):
                K[i, j] = 0.0
        vp = y[i]
        Cp = circuit.port_Cp[p]
        if modes[p] == STATIC_PRESCRIBED:
            u = lf * signal(circuit.port_sig[p], t, signals)
            r[i] = Cp / TAU_PRESCRIBED_S * (vp - u)
            if tangent:
                K[i, i] = Cp / TAU_PRESCRIBED_S
        elif modes[p] == STATIC_DISCHARGED:
            r[i] = Cp * vp
            if tangent:
                K[i, i] = Cp
        else:
            Bp = circuit.port_B[p]
            acc = Cp * vp
            for j in range(ns):
                acc += Bp[j] * (y[j] - eps0[j])
            r[i] = acc
            if tangent:
                for j in range(ns):
                    K[i, j] = Bp[j]
                K[i, i] = Cp


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def coupling_add(circuit, layout, v, r):
    """Add the ports' converse coupling ``- sum_p B_p v_p`` to the strain rows of ``r``."""
    ns = layout.n_strain
    p0 = layout.port_start
    for p in range(layout.n_port):
        vp = v[p0 + p]
        Bp = circuit.port_B[p]
        for i in range(ns):
            r[i] -= Bp[i] * vp


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def feedback_voltage(p, v, circuit, ns):
    """The rate feedback of port ``p``: an amplifier drives it with ``-g i_p`` (``g`` =
    ``port_fb_gain``, Ohm), ``i_p = B_p . epsdot`` the port's own current at zero voltage (what a
    charge amplifier across the harvester measures: collocated feedback of the strain rate under
    it), saturated smoothly at ``V_max`` = ``port_fb_vmax``: ``V_max tanh(-g i_p / V_max)``. The
    force on the strains ``B_p v_p = -g B_p (B_p . epsdot)`` opposes the motion: it damps. Zero for
    a port without feedback."""
    g = circuit.port_fb_gain[p]
    if g == 0.0:
        return 0.0
    i_p = 0.0
    Bp = circuit.port_B[p]
    for i in range(ns):
        i_p += Bp[i] * v[i]
    u = -g * i_p
    vmax = circuit.port_fb_vmax[p]
    if math.isfinite(vmax):
        u = vmax * math.tanh(u / vmax)
    return u


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def circuit_rows_into(t, lf, v, a, circuit, signals, layout, r):
    """The port and R-L rows of the residual into ``r`` (the whole state's residual vector)."""
    ns = layout.n_strain
    npo = layout.n_port
    p0 = layout.port_start
    r0 = layout.rl_start
    for p in range(npo):
        vp = v[p0 + p]
        if circuit.port_kind[p] == PORT_PRESCRIBED:
            u = lf * signal(circuit.port_sig[p], t, signals) + feedback_voltage(p, v, circuit, ns)
            r[p0 + p] = circuit.port_Cp[p] / TAU_PRESCRIBED_S * (vp - u)
        elif circuit.port_kind[p] == PORT_NETWORK:
            Bp = circuit.port_B[p]
            acc = circuit.port_Cp[p] * a[p0 + p]
            for i in range(ns):
                acc += Bp[i] * v[i]
            for q in range(npo):
                acc += circuit.port_G[p, q] * v[p0 + q]
            k = circuit.port_rl[p]
            if k >= 0:
                acc += v[r0 + k]
            r[p0 + p] = acc
    for k in range(layout.n_rl):
        p = circuit.rl_port[k]
        r[r0 + k] = circuit.rl_L[k] * a[r0 + k] + circuit.rl_R[k] * v[r0 + k] - v[p0 + p]


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def electrical_energy_powers(v, a, circuit, layout):
    """(stored energy, power into the loads, power delivered by prescribed sources).

    Stored: ``1/2 C_p v_p^2`` and ``1/2 L_k i_k^2``; loads: ``v^T G v`` and ``R_k i_k^2``; a
    prescribed port delivers ``v_p i_p`` with ``i_p = C_p vdot_p + B_p . epsdot``.
    """
    ns = layout.n_strain
    p0 = layout.port_start
    r0 = layout.rl_start
    npo = layout.n_port
    E_el = 0.0
    p_load = 0.0
    p_src = 0.0
    for p in range(npo):
        vp = v[p0 + p]
        E_el += 0.5 * circuit.port_Cp[p] * vp * vp
        if circuit.port_kind[p] == PORT_PRESCRIBED:
            i_p = circuit.port_Cp[p] * a[p0 + p]
            for i in range(ns):
                i_p += circuit.port_B[p, i] * v[i]
            p_src += vp * i_p
        else:
            for q in range(npo):
                p_load += vp * circuit.port_G[p, q] * v[p0 + q]
    for k in range(layout.n_rl):
        ik = v[r0 + k]
        E_el += 0.5 * circuit.rl_L[k] * ik * ik
        p_load += circuit.rl_R[k] * ik * ik
    return E_el, p_load, p_src


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def circuit_work_forces_into(v, a, circuit, layout, Q):
    """The port and R-L rows of the work forces (:func:`piezowing.system.work_forces_into`):
    ``Q[0]`` the stored-energy part (``C_p vdot_p``, ``L_k di_k/dt``), ``Q[1]`` the coupling
    (``B_p . epsdot + i_rl`` on a port, ``-v_p`` on its R-L branch; the strain rows' ``- B v``),
    ``Q[3]`` the loads (``G v``, ``R_k i_k``) and, on a prescribed port, ``Q[5] = -(Q[0] +
    Q[1])``: the current its source delivers. A port in a circuit network contributes only the
    strain rows' coupling here (:func:`piezowing.piezo.network.network_work_forces_into` has its
    currents)."""
    ns = layout.n_strain
    npo = layout.n_port
    p0 = layout.port_start
    r0 = layout.rl_start
    for p in range(npo):
        vp = v[p0 + p]
        Bp = circuit.port_B[p]
        cpl = 0.0
        for i in range(ns):
            cpl += Bp[i] * v[i]
            Q[1, i] -= Bp[i] * vp
        k = circuit.port_rl[p]
        if k >= 0:
            cpl += v[r0 + k]
        cap = circuit.port_Cp[p] * a[p0 + p]
        if circuit.port_kind[p] == PORT_CIRCUIT:
            continue  # its row holds its voltage to its network's nodes, whose rows carry its currents
        Q[0, p0 + p] = cap
        Q[1, p0 + p] = cpl
        if circuit.port_kind[p] == PORT_PRESCRIBED:
            Q[5, p0 + p] = -(cap + cpl)
        else:
            g = 0.0
            for q in range(npo):
                g += circuit.port_G[p, q] * v[p0 + q]
            Q[3, p0 + p] = g
    for k in range(layout.n_rl):
        p = circuit.rl_port[k]
        Q[0, r0 + k] = circuit.rl_L[k] * a[r0 + k]
        Q[1, r0 + k] = -v[p0 + p]
        Q[3, r0 + k] = circuit.rl_R[k] * v[r0 + k]
