"""Nonlinear circuit networks across the harvesters: modified nodal analysis (MNA) rows,
element currents, energies and powers, and the build-time assembly with its checks.

A network has named nodes and a ground; its unknowns (:mod:`piezowing.model.layout`, blocks
``node`` and ``ind``) are the voltage ``e_n`` of every non-ground node (the rate of a node flux
linkage, as a port voltage is the rate of the port's flux) and the current ``i_L`` of every
inductor (the rate of a charge, as an R-L branch current). An element connects node ``a`` to
node ``b`` (``-1`` is ground); its branch voltage is ``u = e_a - e_b`` and its current ``i`` flows
from ``a`` through the element to ``b``. The rows, with ``lf`` the load factor:

* node ``n`` (Kirchhoff's current law, A):  ``sum_el (+i if a = n, -i if b = n) = 0`` with
  resistor ``u / R``; capacitor ``C du/dt``; inductor ``i_L``; diode ``i_D(u)``
  (:func:`diode_current`); constant-power load ``i_P(u)`` (:func:`constant_power_current`);
  current source ``-lf I(t)`` (it drives ``I(t)`` from node ``b`` through itself into node ``a``);
  harvester port ``p`` ``B_p . epsdot + C_p vdot_p`` (its piezoelectric current source and
  capacitance: the current into its + terminal ``a``, the port row's charge balance);
* inductor:  ``L di_L/dt - u = 0`` (V);
* harvester port ``p`` in a network (the port's own row, :data:`~piezowing.piezo.circuits.PORT_CIRCUIT`):
  ``(C_p / tau) (v_p - u) = 0`` with ``tau`` = :data:`TAU_PORT_S` (as the prescribed-voltage rows),
  which ties the port voltage that the strains see to its nodes.

Element parameters ``el_par[k]`` (SI): resistor ``[R]``; capacitor ``[C, u0]`` (initial voltage);
inductor ``[L]``; diode ``[V_f, R_on, G_off, V_s]``; constant-power load ``[P, V_cut, V_w]``;
switch ``[R_on, G_off, k_open]``; port and current source none.

**Switch** (an ideal switch with a conductance per state): ``i_S = G(s) u`` with
``G(1) = 1 / R_on`` (closed) and ``G(0) = G_off`` (open), ``s`` its discrete state
``circuit.sw_state[k]``. The state is the step loop's, not Newton's: within a step ``G`` is a
constant, and the loop changes ``s`` only at a located switching instant
(:func:`switch_control`, :func:`switch_event_fraction`; :func:`piezowing.solvers.genalpha._march`
splits the step there). The control law (``el_ref[k]``: the element it watches):

* an open switch closes when the source current of element ``el_ref[k]`` (a harvester port's
  piezoelectric current ``B_p . epsdot``, or a current source's ``lf I(t)``) changes sign: an
  extremum of that source's charge, i.e. of the strain (the displacement) that drives it, and
  of an open-circuit port's voltage;
* a closed switch opens when, with ``k_open < 0``, its own current changes sign (after half an
  electrical oscillation of an L-C loop: SSHI), or, with ``k_open >= 0``, when the voltage
  across element ``k_open`` changes sign (the inductor of an SECE flyback: its current is
  then at its peak and the port's energy is in the inductor).

A switch in the state it just entered is not watched until the next step (its control value at
the switching instant is zero by construction). A model's ``circuit.sw_state`` holds the
initial states (all open) and no run changes it: the step loop evaluates with the switch states
of its own state (:class:`piezowing.solvers.genalpha.MarchState`, ``sw``), switches them there
(:func:`switch_toggle`) and logs the events (time, element, new state), from which the results
rebuild each stored state's switch states.

**Diode** (a regularized ideal diode: piecewise linear with a rounded corner):

    i_D(u) = G_off u + ramp(u - V_f) / R_on,
    ramp(z) = 0 (z <= -V_s),  (z + V_s)^2 / (4 V_s) (|z| < V_s),  z (z >= V_s),

a forward drop ``V_f`` in series with ``R_on`` above ``V_f + V_s`` (``i_D = (u - V_f)/R_on + G_off u``),
a leakage conductance ``G_off`` below ``V_f - V_s``, and between them a quadratic corner of
half-width ``V_s`` over which the slope rises linearly from ``G_off`` to ``G_off + 1/R_on``. It is
continuously differentiable with a Lipschitz slope (what Newton's iteration needs), increasing,
and, with ``V_f >= V_s``, zero at ``u = 0`` and ``u i_D(u) >= 0``: the diode only dissipates. The
ideal diode is the limit ``V_f, V_s, R_on, G_off -> 0``. Below the corner it is exactly linear:
a Shockley exponential tail there would make the voltage of a node that only leaking diodes hold
(the common mode of a bridge's inputs while no diode conducts) swing through decades of
conductance every step, and the stored Newton tangent would have to be rebuilt at every step.

**Constant-power load** with an under-voltage cut-off (a DC-DC converter feeding a fixed power):

    i_P(u) = P s(u) / u,   s = 0 (u <= V_cut - V_w),  1 (u >= V_cut + V_w),
    s = 3 x^2 - 2 x^3 with x = (u - V_cut + V_w) / (2 V_w) between,

``P / u`` above ``V_cut + V_w``, off below ``V_cut - V_w`` (``0 < V_w < V_cut``), continuously
differentiable between (no hysteresis).

Energies: capacitors store ``1/2 C u^2``, inductors ``1/2 L i_L^2``; resistors, diodes and loads
absorb ``u i``; a current source delivers ``lf I u``. The port's ``1/2 C_p v_p^2`` and its
mechanical power stay with the port (:func:`~piezowing.piezo.circuits.electrical_energy_powers`).
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from ..loads.signals import signal as _signal

EL_RESISTOR = 0
EL_CAPACITOR = 1
EL_INDUCTOR = 2
EL_DIODE = 3
EL_PORT = 4
EL_CURRENT = 5
EL_CONSTANT_POWER = 6
EL_SWITCH = 7

#: the element kinds by name (case files, results)
ELEMENT_KINDS = {
    "resistor": EL_RESISTOR,
    "capacitor": EL_CAPACITOR,
    "inductor": EL_INDUCTOR,
    "diode": EL_DIODE,
    "harvester": EL_PORT,
    "current_source": EL_CURRENT,
    "constant_power_load": EL_CONSTANT_POWER,
    "switch": EL_SWITCH,
}
#: kinds whose current is a nonlinear function of their voltage (linear analyses cannot take them)
NONLINEAR_KINDS = (EL_DIODE, EL_CONSTANT_POWER)
#: kinds whose conductance a control law switches in time (linear analyses cannot take them)
SWITCHING_KINDS = (EL_SWITCH,)
#: kinds that conduct at DC (a path of these must join every node to ground; a switch's
#: ``G_off > 0`` conducts while it is open)
DC_KINDS = (EL_RESISTOR, EL_INDUCTOR, EL_DIODE, EL_CONSTANT_POWER, EL_SWITCH)
#: rows of a switching run's event log (``MarchState.sw_log``); a run with more events logs the first
SWITCH_LOG_ROWS = 1 << 16

#: time constant of the port rows of a network (s), as the prescribed-voltage rows
TAU_PORT_S = 1.0e-3


@njit(cache=True)
def diode_current(u, vf, ron, goff, vs):
    """(current, conductance di/du) of the regularized diode at voltage ``u`` (module docstring)."""
    z = u - vf
    if z <= -vs:
        return goff * u, goff
    if z >= vs:
        return goff * u + z / ron, goff + 1.0 / ron
    w = z + vs
    return goff * u + w * w / (4.0 * vs * ron), goff + w / (2.0 * vs * ron)


#: the tangent's difference step of a node voltage, as a fraction of the narrowest diode corner
#: half-width ``V_s`` (:func:`node_difference_voltage`)
NODE_DIFFERENCE_FRACTION = 1.0e-2


@njit(cache=True, inline="always")
def node_difference_voltage(circuit):
    """The largest perturbation (V) of a node voltage in the tangent's one-sided differences:
    ``NODE_DIFFERENCE_FRACTION`` times the narrowest diode corner half-width ``V_s`` (``inf``
    without diodes). A larger step would difference a diode across its corner: a secant of the
    two sides instead of its conductance, and one that differs between the columns of its two
    nodes (one perturbs into conduction, the other away from it). The conductance error of the
    quadratic corner is then at most ``NODE_DIFFERENCE_FRACTION / (2 R_on)``."""
    dv = np.inf
    for k in range(circuit.el_kind.shape[0]):
        if circuit.el_kind[k] == EL_DIODE:
            d = NODE_DIFFERENCE_FRACTION * circuit.el_par[k, 3]
            if d < dv:
                dv = d
    return dv


@njit(cache=True, inline="always")
def diode_step_fraction(circuit, n0, v, g, cv):
    """The fraction ``lam`` (0, 1] of a Newton update of the rates ``dV = -cv g`` that carries no
    diode across its whole corner: a diode whose branch voltage is outside the corner on one side
    (``|u - V_f| >= V_s``) and would end beyond its other edge stops at that edge
    (``u - V_f = +-V_s``); 1.0 when none would (and for networks without diodes). The damped
    Newton update of the step loop (docs/theory.md, "Newton at a diode's corner")."""
    lam = 1.0
    for k in range(circuit.el_kind.shape[0]):
        if circuit.el_kind[k] != EL_DIODE:
            continue
        ka = circuit.el_a[k]
        kb = circuit.el_b[k]
        z = _node_v(v, n0, ka) - _node_v(v, n0, kb) - circuit.el_par[k, 0]
        du = 0.0
        if ka >= 0:
            du -= cv * g[n0 + ka]
        if kb >= 0:
            du += cv * g[n0 + kb]
        vs = circuit.el_par[k, 3]
        if z <= -vs and z + du > vs:
            f = (vs - z) / du
        elif z >= vs and z + du < -vs:
            f = (-vs - z) / du
        else:
            continue
        if f < lam:
            lam = f
    return lam


@njit(cache=True)
def constant_power_current(u, p, vcut, vw):
    """(current, conductance di/du) of the constant-power load at voltage ``u`` (module docstring)."""
    if u <= vcut - vw:
        return 0.0, 0.0
    if u >= vcut + vw:
        return p / u, -p / (u * u)
    x = (u - vcut + vw) / (2.0 * vw)
    s = x * x * (3.0 - 2.0 * x)
    ds = 6.0 * x * (1.0 - x) / (2.0 * vw)
    return p * s / u, p * (ds / u - s / (u * u))


@njit(cache=True, inline="always")
def switch_conductance(ron, goff, s):
    """The switch's conductance (S) in state ``s`` (1 closed, 0 open)."""
    return 1.0 / ron if s > 0.5 else goff


@njit(cache=True, inline="always")
def _node_v(v, n0, n):
    return v[n0 + n] if n >= 0 else 0.0


@njit(cache=True, inline="always")
def _node_a(a, n0, n):
    return a[n0 + n] if n >= 0 else 0.0


@njit(cache=True)
def element_current(k, t, lf, v, a, circuit, signals, layout):
    """The current of network element ``k`` from its node ``a`` to its node ``b`` (A): the term it
    adds to node ``a``'s row (and subtracts from ``b``'s)."""
    n0 = layout.node_start
    ka = circuit.el_a[k]
    kb = circuit.el_b[k]
    u = _node_v(v, n0, ka) - _node_v(v, n0, kb)
    kind = circuit.el_kind[k]
    par = circuit.el_par[k]
    if kind == EL_RESISTOR:
        return u / par[0]
    if kind == EL_CAPACITOR:
        return par[0] * (_node_a(a, n0, ka) - _node_a(a, n0, kb))
    if kind == EL_INDUCTOR:
        return v[layout.ind_start + circuit.el_ref[k]]
    if kind == EL_DIODE:
        i, _ = diode_current(u, par[0], par[1], par[2], par[3])
        return i
    if kind == EL_CONSTANT_POWER:
        i, _ = constant_power_current(u, par[0], par[1], par[2])
        return i
    if kind == EL_SWITCH:
        return switch_conductance(par[0], par[1], circuit.sw_state[k]) * u
    if kind == EL_CURRENT:
        return -lf * _signal(circuit.el_ref[k], t, signals)
    # harvester port: its piezoelectric current and its capacitance's
    p = circuit.el_ref[k]
    i = circuit.port_Cp[p] * a[layout.port_start + p]
    Bp = circuit.port_B[p]
    for j in range(layout.n_strain):
        i += Bp[j] * v[j]
    return i


@njit(cache=True)
def source_current(k, t, lf, v, circuit, signals, layout):
    """The source current (A) of element ``k``: a harvester port's piezoelectric current
    ``B_p . epsdot`` or a current source's ``lf I(t)`` (the current it drives into its node ``a``)."""
    if circuit.el_kind[k] == EL_CURRENT:
        return lf * _signal(circuit.el_ref[k], t, signals)
    Bp = circuit.port_B[circuit.el_ref[k]]
    i = 0.0
    for j in range(layout.n_strain):
        i += Bp[j] * v[j]
    return -i


@njit(cache=True)
def switch_control(k, t, lf, v, a, circuit, signals, layout):
    """The control value of switch ``k`` whose change of sign switches it (module docstring):
    open, the source current of the element it watches; closed, its own current or the voltage
    across its opening element."""
    if circuit.sw_state[k] < 0.5:
        return source_current(circuit.el_ref[k], t, lf, v, circuit, signals, layout)
    ko = int(circuit.el_par[k, 2])
    if ko < 0:
        return element_current(k, t, lf, v, a, circuit, signals, layout)
    n0 = layout.node_start
    return _node_v(v, n0, circuit.el_a[ko]) - _node_v(v, n0, circuit.el_b[ko])


@njit(cache=True)
def switch_event_fraction(t0, v0, a0, t1, v1, a1, circuit, signals, layout, armed):
    """(theta, k): the earliest switching instant ``t0 + theta (t1 - t0)`` within a step from
    (``t0``, ``v0``, ``a0``) to (``t1``, ``v1``, ``a1``) and its switch, located by the secant of
    the control values at the two ends, ``theta = g0 / (g0 - g1)``; (2.0, -1) if no armed switch
    (``armed[k] != 0``) changes sign."""
    best = 2.0
    kb = -1
    for k in range(circuit.el_kind.shape[0]):
        if circuit.el_kind[k] != EL_SWITCH or armed[k] == 0:
            continue
        g0 = switch_control(k, t0, 1.0, v0, a0, circuit, signals, layout)
        g1 = switch_control(k, t1, 1.0, v1, a1, circuit, signals, layout)
        if (g0 > 0.0 and g1 <= 0.0) or (g0 < 0.0 and g1 >= 0.0):
            th = g0 / (g0 - g1)
            if th < best:
                best = th
                kb = k
    return best, kb


@njit(cache=True)
def switch_toggle(k, t, sw, log, count):
    """Switch ``k`` of the run's switch states ``sw`` to its other state at time ``t`` and log
    the event (``log``: rows time, element, new state; ``count[0]``: events so far)."""
    s = 0.0 if sw[k] > 0.5 else 1.0
    sw[k] = s
    m = count[0]
    if m < log.shape[0]:
        log[m, 0] = t
        log[m, 1] = k
        log[m, 2] = s
    count[0] = m + 1


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def network_rows_into(t, lf, v, a, circuit, signals, layout, r):
    """The node, inductor and network-port rows of the residual into ``r`` (the whole state's
    residual; the node rows are accumulated, the others set)."""
    n0 = layout.node_start
    l0 = layout.ind_start
    p0 = layout.port_start
    for n in range(layout.n_node):
        r[n0 + n] = 0.0
    for k in range(circuit.el_kind.shape[0]):
        i = element_current(k, t, lf, v, a, circuit, signals, layout)
        ka = circuit.el_a[k]
        kb = circuit.el_b[k]
        if ka >= 0:
            r[n0 + ka] += i
        if kb >= 0:
            r[n0 + kb] -= i
        kind = circuit.el_kind[k]
        if kind == EL_INDUCTOR or kind == EL_PORT:
            u = _node_v(v, n0, ka) - _node_v(v, n0, kb)
            m = circuit.el_ref[k]
            if kind == EL_INDUCTOR:
                r[l0 + m] = circuit.el_par[k, 0] * a[l0 + m] - u
            else:
                r[p0 + m] = circuit.port_Cp[m] / TAU_PORT_S * (v[p0 + m] - u)


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def network_energy_powers(t, lf, v, a, circuit, signals, layout):
    """(stored energy, power absorbed by resistors, diodes, switches and loads, power delivered by current
    sources) of the networks' elements (the ports' terms are the port rows')."""
    n0 = layout.node_start
    E = 0.0
    p_abs = 0.0
    p_src = 0.0
    for k in range(circuit.el_kind.shape[0]):
        kind = circuit.el_kind[k]
        if kind == EL_PORT:
            continue
        u = _node_v(v, n0, circuit.el_a[k]) - _node_v(v, n0, circuit.el_b[k])
        if kind == EL_CAPACITOR:
            E += 0.5 * circuit.el_par[k, 0] * u * u
        elif kind == EL_INDUCTOR:
            iL = v[layout.ind_start + circuit.el_ref[k]]
            E += 0.5 * circuit.el_par[k, 0] * iL * iL
        elif kind == EL_CURRENT:
            p_src -= u * element_current(k, t, lf, v, a, circuit, signals, layout)
        else:
            p_abs += u * element_current(k, t, lf, v, a, circuit, signals, layout)
    return E, p_abs, p_src


@njit(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def network_work_forces_into(t, lf, v, a, circuit, signals, layout, Q):
    """The node and inductor rows of the work forces (:func:`piezowing.system.work_forces_into`),
    each element's current split by the energy it exchanges: ``Q[0]`` capacitors and the ports'
    capacitance currents (stored), ``Q[1]`` the inductors' currents on the node rows and
    ``-u`` on the inductor rows, and the ports' piezoelectric currents ``B_p . epsdot``
    (coupling), ``Q[3]`` resistors, diodes, switches and constant-power loads (absorbed), ``Q[5]`` current
    sources; ``Q[0]`` of an inductor row is ``L di/dt``. The rows' sum is
    :func:`network_rows_into`'s residual of those rows."""
    n0 = layout.node_start
    l0 = layout.ind_start
    p0 = layout.port_start
    for k in range(circuit.el_kind.shape[0]):
        kind = circuit.el_kind[k]
        ka = circuit.el_a[k]
        kb = circuit.el_b[k]
        if kind == EL_PORT:
            p = circuit.el_ref[k]
            i_cap = circuit.port_Cp[p] * a[p0 + p]
            i_cpl = 0.0
            Bp = circuit.port_B[p]
            for j in range(layout.n_strain):
                i_cpl += Bp[j] * v[j]
            if ka >= 0:
                Q[0, n0 + ka] += i_cap
                Q[1, n0 + ka] += i_cpl
            if kb >= 0:
                Q[0, n0 + kb] -= i_cap
                Q[1, n0 + kb] -= i_cpl
            continue
        i = element_current(k, t, lf, v, a, circuit, signals, layout)
        row = 3
        if kind == EL_CAPACITOR:
            row = 0
        elif kind == EL_INDUCTOR:
            row = 1
        elif kind == EL_CURRENT:
            row = 5
        if ka >= 0:
            Q[row, n0 + ka] += i
        if kb >= 0:
            Q[row, n0 + kb] -= i
        if kind == EL_INDUCTOR:
            m = circuit.el_ref[k]
            Q[0, l0 + m] = circuit.el_par[k, 0] * a[l0 + m]
            Q[1, l0 + m] = -(_node_v(v, n0, ka) - _node_v(v, n0, kb))


# ---------------------------------------------------------------------------------------------
# build time: the assembly and its checks (Python)
# ---------------------------------------------------------------------------------------------
GROUND_NAMES = ("ground", "gnd", "0")


class NetworkError(ValueError):
    """A network that cannot be assembled: the message names the element or node and the reason."""


def check_topology(name: str, nodes: list[str], elements: list[tuple[str, int, int, int]]) -> None:
    """Check a network's graph: ``elements`` are (element name, kind, node a, node b) with node
    indices into ``nodes`` (-1 ground). Raises :class:`NetworkError` for an element across one
    node, a sub-network not connected to ground (floating), or a node without a DC path to
    ground (joined to the rest only through capacitors, current sources or harvester ports)."""
    nn = len(nodes)
    for el, _kind, a, b in elements:
        if a == b:
            where = "ground" if a < 0 else f"node {nodes[a]!r}"
            raise NetworkError(f"network {name!r}: element {el!r} connects {where} to itself")
    for n in range(nn):
        if not any(n in (a, b) for _, _, a, b in elements):
            raise NetworkError(f"network {name!r}: node {nodes[n]!r} is not connected to any element")

    def reach(kinds):
        # nodes reachable from ground through elements of ``kinds`` (None: any)
        seen = {-1}
        frontier = [-1]
        while frontier:
            m = frontier.pop()
            for _, kind, a, b in elements:
                if kinds is not None and kind not in kinds:
                    continue
                for x, y in ((a, b), (b, a)):
                    if x == m and y not in seen:
                        seen.add(y)
                        frontier.append(y)
        return seen

    anyway = reach(None)
    floating = [nodes[n] for n in range(nn) if n not in anyway]
    if floating:
        els = [
            el
            for el, _, a, b in elements
            if a in [nodes.index(f) for f in floating] or b in [nodes.index(f) for f in floating]
        ]
        raise NetworkError(
            f"network {name!r}: nodes {floating} (elements {els}) form a floating sub-network: "
            f"no element joins them to the rest of the network or to ground"
        )
    dc = reach(DC_KINDS)
    for n in range(nn):
        if n not in dc:
            els = [el for el, _, a, b in elements if n in (a, b)]
            raise NetworkError(
                f"network {name!r}: node {nodes[n]!r} has no DC path to ground: its elements {els} "
                f"join it to ground only through capacitors, current sources or harvester ports "
                f"(its DC voltage is undetermined); add a resistor (e.g. a bleed resistor) or a "
                f"diode to a node that has one"
            )


def initial_node_voltages(name: str, nodes: list[str], constraints: list[tuple[str, int, int, float]]) -> np.ndarray:
    """Node voltages (V) that satisfy the capacitors' initial voltages and the ports' (0 V):
    ``constraints`` are (element name, a, b, u0) asking ``e_a - e_b = u0``; the smallest such
    voltages (least squares). Raises :class:`NetworkError` if they conflict (a loop of
    capacitors and ports whose initial voltages do not add up to zero)."""
    nn = len(nodes)
    if nn == 0 or not constraints:
        return np.zeros(nn)
    A = np.zeros((len(constraints), nn))
    rhs = np.zeros(len(constraints))
    for i, (_, a, b, u0) in enumerate(constraints):
        if a >= 0:
            A[i, a] += 1.0
        if b >= 0:
            A[i, b] -= 1.0
        rhs[i] = u0
    e, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    bad = np.abs(A @ e - rhs) > 1e-9 * max(1.0, float(np.abs(rhs).max()))
    if np.any(bad):
        els = [constraints[i][0] for i in np.flatnonzero(bad)]
        raise NetworkError(
            f"network {name!r}: the initial voltages of {els} conflict (a loop of capacitors and "
            f"harvester ports, which start at 0 V, whose initial voltages do not add up to zero)"
        )
    return e
