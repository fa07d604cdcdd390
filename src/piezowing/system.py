"""The coupled electro-mechanical system: composes the domains' contributions into the residual,
its tangent columns and the energy terms (compiled kernels).

The state layout is :class:`~piezowing.model.layout.StateLayout` (``sa.layout``); the residual
rows are, with their owners:

* strains:  ``J^T (M (hddot + alpha hdot) - f_ext - f_aero)``  (inertia: :mod:`piezowing.beam.kinematics`;
  external loads: :mod:`piezowing.loads.external`; strip loads: :mod:`piezowing.aero.strips`)
  ``+ l_e [K (eps - eps0) + C epsdot]``  (:mod:`piezowing.beam.forces`)
  ``- sum_p B_p v_p``  (:mod:`piezowing.piezo.circuits`)
* ports and R-L branches:  the circuit equations (:mod:`piezowing.piezo.circuits`)
* circuit-network nodes and inductors (and the ports in networks):  modified nodal analysis
  (:mod:`piezowing.piezo.network`)
* inflow:  the Peters inflow equations of each strip (:mod:`piezowing.aero.strips`)

The residual costs O(ne): nodal motion comes from forward directional derivatives and the
generalized forces from an adjoint sweep. One compiled kernel, :func:`evaluate_into`, gives the
residual, the tangent's difference columns and the energy terms; the Python-side entries live in
the compiled layer (:mod:`piezowing.kernels`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ._jit import njit
from .aero.strips import apparent_mass_add, strip_loads_into
from .beam.expmap import N_BASIS
from .beam.forces import damped_accelerations_into, elastic_damping_add, has_mass_damping, strain_energy_damping_power
from .beam.hessian import nodal_work_hessian_add
from .beam.kinematics import adjoint_into, forward, forward_scratch_into, inertial_forces_into, point_inertia_add
from .beam.mass import fill_across_elements, strain_mass_twists_into
from .loads.external import configuration_nodes_into, depend_on_configuration, external_forces_into
from .model.parameters import SystemArrays
from .piezo.circuits import (
    circuit_rows_into,
    circuit_work_forces_into,
    coupling_add,
    electrical_energy_powers,
    static_port_rows_into,
)
from .piezo.network import (
    network_energy_powers,
    network_rows_into,
    network_work_forces_into,
    node_difference_voltage,
)

__all__ = [
    "EvalRequest",
    "SystemArrays",
    "evaluate",
    "evaluate_into",
    "evaluation_workspace",
    "nodal_states",
    "static_system_into",
    "step_mass_into",
    "step_mass_rows",
    "tangent_central",
]


class EvalRequest(NamedTuple):
    """What one call of :func:`evaluate_into` computes besides the residual.

    Build it with the same Python types (int, float, bool) field by field: Numba types the
    structure by its fields, and one type means one compiled evaluation. Compiled callers build
    theirs with :func:`residual_request`, :func:`energies_request` and :func:`tangent_request`.
    """

    n_columns: int  # tangent columns 0:n_columns into S (0: none)
    cx: float  # the tangent is cx dr/dX + cv dr/dV + ca dr/dA
    cv: float
    ca: float
    skip_extension: bool  # skip the extension columns (EA dominates them; the loops refresh the rest)
    energies: bool  # the energies and powers at (X, V, A) into pw
    kinetic: bool  # with energies: the kinetic energy too (else pw[0] is left as it is)
    forces: bool  # the generalized forces (False: only the inflow rows of the residual are filled)


@njit(cache=True, inline="always")
def residual_request(n):
    """The residual alone (for compiled callers: ``n`` is any run-time integer, which keeps the
    fields from being typed as compile-time literals, each of which would compile another
    specialization of the evaluation)."""
    z = n - n
    f = n < 0
    return EvalRequest(z, 0.0, 0.0, 0.0, f, f, f, not f)


@njit(cache=True, inline="always")
def energies_request(n, kinetic):
    """The energies and powers without the generalized forces (see :func:`residual_request`)."""
    f = n < 0
    return EvalRequest(n - n, 0.0, 0.0, 0.0, f, not f, kinetic, f)


@njit(cache=True, inline="always")
def tangent_request(n_columns, cx, cv, ca, skip_extension):
    """Tangent columns ``0:n_columns`` with the residual (see :func:`residual_request`)."""
    f = n_columns < 0
    return EvalRequest(n_columns, cx, cv, ca, skip_extension, f, f, not f)


def step_mass_rows(sa: SystemArrays) -> int:
    """Rows of the array :func:`step_mass_into` fills: the strains, plus one gradient row per
    strip when the model has inflow states (the strips' loads act only then)."""
    lay = sa.layout
    return lay.n_strain + (lay.n_strip if lay.n_inflow > 0 else 0)


@njit(cache=True)  # Python (tests) and, through its C wrapper, the fixed-step loop call it
def step_mass_into(eps, sa, M):
    """The strain columns of ``d r / d A`` at strains ``eps``, the part of the step tangent that
    the fixed-step loop follows between refreshes: ``M[:4 ne]`` (4 ne x 4 ne) gets the strain
    block, the structural mass (:func:`~piezowing.beam.mass.strain_mass_twists_into`) plus the
    strips' apparent mass, and ``M[4 ne:]`` (n_strip rows) the inflow rows' gradients ``G``
    (``d r_in[e N + i] / d A_d = b_e c_i G[e, d]``; see
    :func:`~piezowing.aero.strips.apparent_mass_add`)."""
    beam = sa.beam
    ne = beam.lengths.shape[0]
    ns = 4 * ne
    H = np.empty((3 * ne, 4, 3))
    xi = np.empty((ns, 2, 6))
    psi = np.empty((ns, 6))
    strain_mass_twists_into(
        eps, beam.lengths, beam.joints, beam.h_root, beam.mass_sec, beam.pm_node, beam.pm_mass, M[:ns], H, xi, psi
    )
    phi = psi.copy()
    if sa.layout.n_inflow > 0:
        apparent_mass_add(H, xi, sa.aero, beam.lengths, M[:ns], M[ns:], psi, phi)
    fill_across_elements(xi, psi, phi, M[:ns])


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _residual_body(x, v, a, t, lf, sa, energies, kinetic, forces, pw, e0, ws, r):
    """Residual r(X, V, A, t) into ``r``; with ``energies`` also the energies and powers into
    ``pw`` (with the kinetic energy if ``kinetic``; see :func:`_powers_into`).

    Without ``forces`` the generalized forces are skipped (only the inflow rows are filled). The
    kinematics go into the workspace's ``H, Hd, Hdd, Es, Ap``, recomputed from element ``e0`` on
    (the ones upstream are kept from the previous call: see
    :func:`~piezowing.beam.kinematics.forward_into`); its other arrays are scratch
    (:func:`evaluation_workspace`).
    """
    H, Hd, Hdd, Es, Ap, R, N3, P, E2, cf, A43, Y, gk = ws
    lay = sa.layout
    beam = sa.beam
    ns = lay.n_strain
    for i in range(r.shape[0]):
        r[i] = 0.0
    eps = x[:ns]
    epsd = v[:ns]
    epsdd = a[:ns]
    forward_scratch_into(
        e0, eps, epsd, epsdd, beam.lengths, beam.joints, beam.h_root, H, Hd, Hdd, Es, Ap, P, E2[0], E2[1], cf
    )
    Fe = N3[0]
    external_forces_into(t, lf, H, beam, sa.loads, sa.signals, Fe)
    if lay.n_inflow > 0:
        i_in = lay.inflow_start
        strip_loads_into(t, H, Hd, Hdd, v[i_in:], a[i_in:], sa.aero, sa.signals, beam.lengths, Fe, r[i_in:])
    if energies:
        _powers_into(x, v, a, t, lf, Hd, Fe, sa, kinetic, pw, N3[2])
    if not forces:
        return
    # inertial forces of hddot + alpha hdot (mass-proportional damping; after the aerodynamics,
    # whose apparent mass sees the motion itself), into a copy: Hdd is kept for the next call
    Hi = Hdd
    if has_mass_damping(beam):
        Hi = N3[1]
        damped_accelerations_into(Hd, Hdd, beam, Hi)
    Fi = N3[2]
    inertial_forces_into(Hi, beam.lengths, beam.mass_sec, Fi)
    point_inertia_add(Hi, beam.pm_node, beam.pm_mass, Fi)
    for m in range(Fi.shape[0]):
        for i in range(4):
            for j in range(3):
                Fi[m, i, j] -= Fe[m, i, j]
    gen = R[5]
    adjoint_into(eps, Fi, H, Es, Ap, beam.lengths, beam.joints, gen, A43[0], A43[1], Y, gk, A43[2])
    for i in range(ns):
        r[i] = gen[i]
    elastic_damping_add(eps, epsd, beam, r)
    coupling_add(sa.circuit, lay, v, r)
    circuit_rows_into(t, lf, v, a, sa.circuit, sa.signals, lay, r)
    if sa.circuit.el_kind.shape[0] > 0:
        network_rows_into(t, lf, v, a, sa.circuit, sa.signals, lay, r)


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _powers_into(x, v, a, t, lf, Hd, Fe, sa, kinetic, pw, Fm):
    """Energies and powers for the energy balance into ``pw`` at time ``t`` (load factor ``lf``).

    ``pw`` = (kinetic, strain, electric_stored, p_ext, p_damp, p_load, p_source), the circuit
    networks' terms included (stored in electric_stored, absorbed in p_load, current sources in
    p_source); ``Fe`` are the
    nodal external (and aerodynamic) generalized forces, ``Hd`` the nodal rates. Without
    ``kinetic`` the kinetic energy is not evaluated (``pw[0]`` is left as it is; the step loops
    need it at stored states only), and ``p_damp`` leaves out the mass-proportional damping's
    power, which comes from the same product ``M hdot`` (the step loops sum the damping's work
    from the work forces instead, :func:`work_forces_into`).
    ``Fm`` (3 ne, 4, 3) is scratch for ``M hdot``.
    """
    beam = sa.beam
    lay = sa.layout
    ne = beam.lengths.shape[0]
    ns = lay.n_strain
    # power of the external and aerodynamic loads, node by node (short dependency chains)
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
        inertial_forces_into(Hd, beam.lengths, beam.mass_sec, Fm)
        point_inertia_add(Hd, beam.pm_node, beam.pm_mass, Fm)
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
            p_mass_damp += beam.mass_damping[e] * te
    U, p_damp = strain_energy_damping_power(x[:ns], v[:ns], beam)
    E_el, p_load, p_src = electrical_energy_powers(v, a, sa.circuit, lay)
    if sa.circuit.el_kind.shape[0] > 0:
        # the networks' capacitors and inductors store, their resistors, diodes and loads absorb,
        # their current sources deliver
        E_net, p_net, p_net_src = network_energy_powers(t, lf, v, a, sa.circuit, sa.signals, lay)
        E_el += E_net
        p_load += p_net
        p_src += p_net_src
    pw[0] = T
    pw[1] = U
    pw[2] = E_el
    pw[3] = p_ext
    pw[4] = p_damp + p_mass_damp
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
    nothing per call.
    """
    return (
        np.zeros((3 * ne, 4, 3)),
        np.zeros((3 * ne, 4, 3)),
        np.zeros((3 * ne, 4, 3)),
        np.zeros((ne, 2, 4, 4)),
        np.zeros((ne, 3, 4, 4)),
        np.zeros((6, n)),
        np.zeros((3, 3 * ne, 4, 3)),
        np.zeros((N_BASIS, 4, 4)),
        np.zeros((2, 2, 4, 4)),
        np.zeros((2, 13)),
        np.zeros((3, 4, 3)),
        np.zeros((4, 4)),
        np.zeros(4),
    )


@njit(cache=True)
def evaluate(x, v, a, t, lf, sa, req, xscale, S, pw, ws):
    """The system's compiled evaluation: the residual and, on request, tangent columns and powers.

    Returns the residual ``r(X, V, A, t)`` with external loads (and prescribed voltages) scaled
    by ``lf``: a row of the workspace ``ws`` (:func:`evaluate_into` does the work and returns
    nothing, for compiled callers: a function that returns no array is compiled without
    reference counts). The arguments are those of :func:`evaluate_into`.
    """
    evaluate_into(x, v, a, t, lf, sa, req, xscale, S, pw, ws)
    return ws[5][0]


@njit(cache=True)
def evaluate_into(x, v, a, t, lf, sa, req, xscale, S, pw, ws):
    """:func:`evaluate` without the return value: the residual ``r(X, V, A, t)``, external loads
    (and prescribed voltages) scaled by ``lf``, goes into ``ws[5][0]``; ``req``
    (:class:`EvalRequest`) says what else:

    * ``req.n_columns > 0``: columns ``0:n_columns`` of the tangent
      ``cx dr/dX + cv dr/dV + ca dr/dA`` into ``S`` by one-sided differences of the residual
      (O(ne) each, so O(ne^2) in all), with steps sized on ``xscale``; ``skip_extension`` skips
      the extension columns.
    * ``req.energies``: the energies and powers at (X, V, A) into ``pw`` (length 7,
      :func:`_powers_into`); ``req.forces = False`` skips the generalized forces (only the
      inflow rows of the returned residual are filled, the others are zero).

    One kernel for the three: every compiled kernel that calls the kinematics re-optimizes all
    of their code when it is first compiled, so a tangent and an energy kernel of their own
    would cost seconds of first-run compile time each.

    ``ws``: the arrays it works in (:func:`evaluation_workspace`, sized for the model and for
    ``n`` unknowns; the step loops keep one, Python callers make one: :func:`piezowing.kernels.workspace`). The
    kinematics in it are recomputed from the root on every call. The residual is a row of
    ``ws``: the next call with the same ``ws`` overwrites it.
    """
    ne = sa.layout.n_elements
    ns = sa.layout.n_strain
    n = x.shape[0]
    R = ws[5]
    if ws[0].shape[0] != 3 * ne or R.shape[1] != n:
        raise ValueError("evaluate: the workspace is sized for another model (see evaluation_workspace)")
    if req.energies and pw.shape[0] < 7:
        raise ValueError("evaluate: energies need pw of length 7")
    j1 = req.n_columns
    cx = req.cx
    cv = req.cv
    ca = req.ca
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
    # passes: the unperturbed one (k = 0), the first-order states' columns (their coordinates
    # and rates do not enter the kinematics: nothing to recompute), then the strain columns from
    # the tip inwards, so that each pass recomputes the kinematics from its element on only and
    # the elements upstream still hold the unperturbed values. One call site of the residual
    # body: the kernel holds one inlined copy of it.
    n_first = max(j1 - ns, 0)
    # node-voltage columns: a step within the diodes' corners (node_difference_voltage)
    dv_node = node_difference_voltage(sa.circuit) if j1 > ns else np.inf
    n0 = sa.layout.node_start
    n1 = sa.layout.ind_start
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
        if req.skip_extension and j >= 0 and j < ns and j % 4 == 0:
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
            elif n0 <= j < n1 and cv * h > dv_node:
                h = dv_node / cv
            xp[j] = x[j] + cx * h
            vp[j] = v[j] + cv * h
            ap[j] = a[j] + ca * h
        _residual_body(
            xp, vp, ap, t, lf, sa, req.energies and j < 0, req.kinetic, req.forces, pw, e0, ws, r0 if j < 0 else rp
        )
        if j < 0:
            continue
        xp[j] = x[j]
        vp[j] = v[j]
        ap[j] = a[j]
        for i in range(S.shape[0]):
            S[i, j] = (rp[i] - r0[i]) / h


@njit(cache=True, inline="always")
def evaluate_residual(ev, x, v, a, t, lf, sa, ws):
    """:func:`evaluate_into` (passed as ``ev``) for the residual alone, for compiled callers;
    returns the residual (a row of ``ws``).

    ``ev`` is :func:`evaluate_into` itself, or a first-class function of its signature through
    which the fixed-step loop calls it without holding a copy of its code (see
    :mod:`piezowing.kernels`). Inlined: no kernel of its own (a kernel taking ``evaluate_into``
    itself as an argument could not be cached: the dispatcher is a dynamic global).
    """
    e = x[:0]
    ev(x, v, a, t, lf, sa, residual_request(x.shape[0]), e, ws[5][:0], e, ws)
    return ws[5][0]


#: rows of :func:`work_forces_into`: the generalized forces whose discrete works the energy
#: accounting sums (a conservative part, the coupling, damping, loads, external loads, sources)
WORK_STORED, WORK_COUPLING, WORK_DAMPING, WORK_LOADS, WORK_EXTERNAL, WORK_SOURCE = 0, 1, 2, 3, 4, 5
N_WORK_ROWS = 6


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def work_forces_into(x, v, a, t, sa, ws, Q):
    """The residual's rows split by the energy they exchange, into ``Q`` (6, n), at the state (and time ``t``) of
    the evaluation with energies that has just filled ``ws`` (its kinematics and its external
    and aerodynamic nodal forces).

    Strain rows: ``Q[0] = J^T M hddot + K (eps - eps0)`` (the forces of the kinetic and strain
    energies), ``Q[1] = - sum_p B_p v_p``, ``Q[2] = C epsdot + J^T alpha M hdot``,
    ``Q[4] = J^T F_ext`` (loads and aerodynamics). Port rows: ``Q[0] = C_p vdot_p``,
    ``Q[1] = B_p . epsdot + i_rl``, ``Q[3] = sum_q G_pq v_q``; a prescribed port's row is not a
    charge balance, and ``Q[5] = -(Q[0] + Q[1])`` is its source. R-L rows: ``Q[0] = L di/dt``,
    ``Q[1] = -v_p``, ``Q[3] = R i``. So ``Q[0] + Q[1] + Q[2] + Q[3] - Q[4] + Q[5]`` is the
    residual of the strain, port and R-L rows (:func:`_residual_body`); the inflow rows store no
    energy and are left zero. The energy accounting of the step loops sums
    ``(X_{n+1} - X_n) . (Q_n + Q_{n+1}) / 2`` per row (docs/theory.md, section 9).
    """
    H, Hd, Hdd, Es, Ap, R, N3, P, E2, cf, A43, Y, gk = ws
    lay = sa.layout
    beam = sa.beam
    ns = lay.n_strain
    for k in range(Q.shape[0]):
        for i in range(Q.shape[1]):
            Q[k, i] = 0.0
    eps = x[:ns]
    gen = R[5]
    Fm = N3[2]
    # inertia of the motion itself
    inertial_forces_into(Hdd, beam.lengths, beam.mass_sec, Fm)
    point_inertia_add(Hdd, beam.pm_node, beam.pm_mass, Fm)
    adjoint_into(eps, Fm, H, Es, Ap, beam.lengths, beam.joints, gen, A43[0], A43[1], Y, gk, A43[2])
    for i in range(ns):
        Q[WORK_STORED, i] = gen[i]
    # external and aerodynamic loads (the evaluation left them in N3[0])
    adjoint_into(eps, N3[0], H, Es, Ap, beam.lengths, beam.joints, gen, A43[0], A43[1], Y, gk, A43[2])
    for i in range(ns):
        Q[WORK_EXTERNAL, i] = gen[i]
    # mass-proportional damping alpha M hdot
    if has_mass_damping(beam):
        Hi = N3[1]
        for m in range(Hi.shape[0]):
            for i in range(4):
                for j in range(3):
                    Hi[m, i, j] = 0.0
        damped_accelerations_into(Hd, Hi, beam, Hi)
        inertial_forces_into(Hi, beam.lengths, beam.mass_sec, Fm)
        point_inertia_add(Hi, beam.pm_node, beam.pm_mass, Fm)
        adjoint_into(eps, Fm, H, Es, Ap, beam.lengths, beam.joints, gen, A43[0], A43[1], Y, gk, A43[2])
        for i in range(ns):
            Q[WORK_DAMPING, i] = gen[i]
    # elasticity and structural damping (an all-zero rate or strain selects one of the two)
    zero = R[4][:ns]
    for i in range(ns):
        zero[i] = 0.0
    elastic_damping_add(eps, zero, beam, Q[WORK_STORED])
    elastic_damping_add(beam.eps0, v[:ns], beam, Q[WORK_DAMPING])
    # the ports and R-L branches, and the circuit networks
    circuit_work_forces_into(v, a, sa.circuit, lay, Q)
    if sa.circuit.el_kind.shape[0] > 0:
        network_work_forces_into(t, 1.0, v, a, sa.circuit, sa.signals, lay, Q)


@njit(cache=True, inline="always")
def evaluate_energies(ev, x, v, a, t, sa, kinetic, pw, ws):
    """:func:`evaluate_into` for the energies alone (see :func:`evaluate_residual`): ``pw`` gets
    (kinetic, strain, electric_stored, p_ext, p_damp, p_load, p_source) at (X, V, A); the
    kinetic energy only if ``kinetic``."""
    e = x[:0]
    ev(x, v, a, t, 1.0, sa, energies_request(x.shape[0], kinetic), e, ws[5][:0], pw, ws)


@njit(cache=True)
def tangent_central(x, v, a, t, lf, which, xscale, sa):
    """Central-difference derivative of the residual w.r.t. X (0), V (1) or A (2), steps
    ``1e-6 max(|x_j|, xscale_j)``.

    Each column recomputes the kinematics from its element on only (as the one-sided columns of
    :func:`evaluate_into`): the first-order states' columns first (their coordinates and rates
    do not enter the kinematics), then the strain columns from the tip inwards. The residual does
    not depend on the first-order states' coordinates (flux linkage, charge, inflow integral), so
    their columns of ``dr/dX`` are zero and are not evaluated.
    """
    n = x.shape[0]
    ne = sa.layout.n_elements
    ns = sa.layout.n_strain
    S = np.zeros((n, n))
    ws = evaluation_workspace(ne, n)
    R = ws[5]
    rp = R[0]
    rm = R[1]
    xp = R[2]
    vp = R[3]
    ap = R[4]
    for i in range(n):
        xp[i] = x[i]
        vp[i] = v[i]
        ap[i] = a[i]
    pw = x[:0]
    # the kinematics at (x, v, a), from the root (a run-time zero: a literal would type another
    # specialization of the residual body)
    _residual_body(xp, vp, ap, t, lf, sa, False, False, True, pw, ne - ne, ws, rp)
    n_first = n - ns if which != 0 else 0
    for k in range(n_first + ns):
        if k < n_first:
            j = ns + k
            e0 = ne
        else:
            j = ns - 1 - (k - n_first)
            e0 = j // 4
        h = 1.0e-6 * max(abs(x[j]), xscale[j])
        for side in range(2):
            d = h if side == 0 else -h
            if which == 0:
                xp[j] = x[j] + d
            elif which == 1:
                vp[j] = v[j] + d
            else:
                ap[j] = a[j] + d
            _residual_body(xp, vp, ap, t, lf, sa, False, False, True, pw, e0, ws, rp if side == 0 else rm)
        xp[j] = x[j]
        vp[j] = v[j]
        ap[j] = a[j]
        for i in range(n):
            S[i, j] = (rp[i] - rm[i]) / (2.0 * h)
    return S


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _static_nodal_loads_into(t, lf, aero_scale, H, Hz, sa, F, Fa, lam, r_in):
    """The nodal forces at rest (nodes ``H``, zero rates ``Hz``) into ``F``: the external loads
    scaled by ``lf`` and the steady strip loads scaled by ``aero_scale`` (``Fa``, ``r_in``:
    scratch; ``lam``: zeros, the strips' inflow, at least ``n_inflow`` long)."""
    external_forces_into(t, lf, H, sa.beam, sa.loads, sa.signals, F)
    if sa.layout.n_inflow > 0 and aero_scale != 0.0:
        for m in range(Fa.shape[0]):
            for i in range(4):
                for j in range(3):
                    Fa[m, i, j] = 0.0
        ni = sa.layout.n_inflow
        strip_loads_into(t, H, Hz, Hz, lam[:ni], lam[:ni], sa.aero, sa.signals, sa.beam.lengths, Fa, r_in[:ni])
        for m in range(F.shape[0]):
            for i in range(4):
                for j in range(3):
                    F[m, i, j] += aero_scale * Fa[m, i, j]


@njit(cache=True)
def static_system_into(y, t, lf, aero_scale, port_modes, sa, r, K, ws):
    """The equations of a static equilibrium and their tangent, analytic.

    Unknowns ``y``: the strains, then the port voltages (rates and accelerations zero). Into
    ``r`` (length ``4 ne + n_port``) the residual: the strain rows of :func:`evaluate_into`
    at rest, ``K_el (eps - eps0) - J^T F(H) - sum_p B_p v_p``, with the external loads scaled by
    ``lf`` and the steady strip loads by ``aero_scale``, and the ports' static rows
    (:func:`~piezowing.piezo.circuits.static_port_rows_into`, modes ``port_modes``). Into ``K``
    (square, same size; empty: the residual alone) its derivative:

        dr/d eps = K_el - d^2 <F, H> / d eps^2 - J^T (dF/dH) J,   dr/dv_p = -B_p,

    the elastic stiffness, the geometric stiffness of the current nodal forces
    (:func:`~piezowing.beam.hessian.nodal_work_hessian_add`) and, where the forces follow the
    configuration (follower loads, moments, strips), their own derivative: ``dF/dH`` couples only
    the nodes of one element (point loads act at a node, distributed and strip loads on their
    element), so it is differenced for all elements at once, each of the 36 nodal components of
    an element perturbed in every element together (central differences: exact for the loads'
    linear and quadratic dependence on ``H``, O(h^2) for the strips).

    ``ws``: an evaluation workspace (:func:`evaluation_workspace`) whose kinematics are left at
    ``y``.
    """
    H, Hd, Hdd, Es, Ap, R, N3, P, E2, cf, A43, Y, gk = ws
    lay = sa.layout
    beam = sa.beam
    ne = lay.n_elements
    ns = lay.n_strain
    npo = lay.n_port
    m = ns + npo
    with_tangent = K.shape[0] > 0
    if y.shape[0] != m or r.shape[0] != m or (with_tangent and (K.shape[0] != m or K.shape[1] != m)):
        raise ValueError("static_system_into: y, r and K must be sized for the strains and port voltages")
    eps = y[:ns]
    zero = R[3][:ns]
    for i in range(ns):
        zero[i] = 0.0
    # from the root (a run-time zero: a literal would type another specialization)
    forward_scratch_into(
        ne - ne, eps, zero, zero, beam.lengths, beam.joints, beam.h_root, H, Hd, Hdd, Es, Ap, P, E2[0], E2[1], cf
    )
    Fe = N3[0]
    lam = R[2]
    for i in range(lam.shape[0]):
        lam[i] = 0.0
    _static_nodal_loads_into(t, lf, aero_scale, H, Hd, sa, Fe, N3[1], lam, R[4])
    # strain rows: - J^T F + K_el (eps - eps0) - sum_p B_p v_p
    Fm = N3[2]
    for q in range(Fm.shape[0]):
        for i in range(4):
            for j in range(3):
                Fm[q, i, j] = -Fe[q, i, j]
    gen = R[5]
    adjoint_into(eps, Fm, H, Es, Ap, beam.lengths, beam.joints, gen, A43[0], A43[1], Y, gk, A43[2])
    for i in range(ns):
        r[i] = gen[i]
    elastic_damping_add(eps, zero, beam, r)
    for p in range(npo):
        Bp = sa.circuit.port_B[p]
        vp = y[ns + p]
        for i in range(ns):
            r[i] -= Bp[i] * vp
    if not with_tangent:
        static_port_rows_into(t, lf, y, ns, port_modes, sa.circuit, sa.signals, beam.eps0, r, K)
        return
    # tangent of the strain rows
    for i in range(ns):
        for j in range(m):
            K[i, j] = 0.0
    for e in range(ne):
        le = beam.lengths[e]
        for i in range(4):
            for j in range(4):
                K[4 * e + i, 4 * e + j] = le * beam.stiffness[e, i, j]
    follows = depend_on_configuration(sa.loads) or (lay.n_inflow > 0 and aero_scale != 0.0)
    J = np.empty((3 * ne if follows else 0, 4, 3, ns))
    nodal_work_hessian_add(eps, Fe, H, Es, beam.lengths, beam.joints, -1.0, K, J)
    if follows:
        _load_stiffness_add(t, lf, aero_scale, sa, J, ws, K)
    for p in range(npo):
        Bp = sa.circuit.port_B[p]
        for i in range(ns):
            K[i, ns + p] = -Bp[i]
    static_port_rows_into(t, lf, y, ns, port_modes, sa.circuit, sa.signals, beam.eps0, r, K)


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _load_stiffness_add(t, lf, aero_scale, sa, J, ws, K):
    """``K[:4 ne, :4 ne] -= J^T (dF/dH) J`` with ``dF/dH`` element by element (see
    :func:`static_system_into`); ``ws`` holds the kinematics at rest."""
    H, Hd, Hdd, Es, Ap, R, N3, P, E2, cf, A43, Y, gk = ws
    ne = sa.layout.n_elements
    ns = sa.layout.n_strain
    Hp = H.copy()
    Fp = np.empty_like(H)
    Fm = np.empty_like(H)
    Fa = N3[1]
    r_in = R[4]
    D = np.zeros((ne, 36, 36))  # element, (node, row, component) of F, of H
    big = 1.0
    for q in range(H.shape[0]):
        for i in range(4):
            for j in range(3):
                big = max(big, abs(H[q, i, j]))
    h = 1.0e-6 * big
    # the element-local nodes whose H some load depends on (the others' columns are zero)
    need = np.zeros(3, dtype=np.bool_)
    configuration_nodes_into(sa.loads, need)
    if sa.layout.n_inflow > 0 and aero_scale != 0.0:
        # a strip's lift acts at its mid node, its moment at all three (through their frames)
        for k in range(3):
            need[k] = True
    for k in range(3):
        if not need[k]:
            continue
        for i in range(4):
            for j in range(3):
                col = 12 * k + 3 * i + j
                for e in range(ne):
                    Hp[3 * e + k, i, j] = H[3 * e + k, i, j] + h
                _static_nodal_loads_into(t, lf, aero_scale, Hp, Hd, sa, Fp, Fa, R[2], r_in)
                for e in range(ne):
                    Hp[3 * e + k, i, j] = H[3 * e + k, i, j] - h
                _static_nodal_loads_into(t, lf, aero_scale, Hp, Hd, sa, Fm, Fa, R[2], r_in)
                for e in range(ne):
                    Hp[3 * e + k, i, j] = H[3 * e + k, i, j]
                    for kk in range(3):
                        for ii in range(4):
                            for jj in range(3):
                                D[e, 12 * kk + 3 * ii + jj, col] = (Fp[3 * e + kk, ii, jj] - Fm[3 * e + kk, ii, jj]) / (
                                    2.0 * h
                                )
    DJ = np.empty((36, ns))
    for e in range(ne):
        nz = False
        for a in range(36):
            for b in range(36):
                if D[e, a, b] != 0.0:
                    nz = True
        if not nz:
            continue
        nc = 4 * (e + 1)  # the strains upstream of the element's nodes and its own
        for a in range(36):
            for c in range(nc):
                acc = 0.0
                for b in range(36):
                    dab = D[e, a, b]
                    if dab != 0.0:
                        acc += dab * J[3 * e + b // 12, (b % 12) // 3, b % 3, c]
                DJ[a, c] = acc
        for c1 in range(nc):
            for c2 in range(nc):
                acc = 0.0
                for a in range(36):
                    acc += J[3 * e + a // 12, (a % 12) // 3, a % 3, c1] * DJ[a, c2]
                K[c1, c2] -= acc


@njit(cache=True)
def nodal_states(x, v, sa):
    """Nodal H and Hdot for output."""
    ns = sa.layout.n_strain
    b = sa.beam
    H, Hd, _, _, _ = forward(x[:ns], v[:ns], np.zeros(ns), b.lengths, b.joints, b.h_root)
    return H, Hd
