"""Generalized-alpha time integration (Chung & Hulbert 1993, in the form of Arnold & Bruls 2007).

The residual ``r(X, V, A, t) = 0`` is enforced at the end of each step; pseudo-accelerations
``At`` carry the alpha averaging:

    (1 - alpha_m) At_{n+1} + alpha_m At_n = (1 - alpha_f) A_{n+1} + alpha_f A_n
    X_{n+1} = X_n + h V_n + h^2 (1/2 - beta) At_n + h^2 beta At_{n+1}
    V_{n+1} = V_n + h (1 - gamma) At_n + h gamma At_{n+1}

with ``alpha_m = (2 rho - 1)/(rho + 1)``, ``alpha_f = rho/(rho + 1)``,
``gamma = 1/2 + alpha_f - alpha_m``, ``beta = (gamma + 1/2)^2 / 4``: second order, unconditionally
stable, high-frequency spectral radius ``rho_inf``. ``rho_inf = 1`` is the trapezoidal rule.
First-order states (voltages, currents, inflow) are the rates V of their coordinates, so the
same update integrates them (the first-order generalized-alpha of Jansen et al. 2000).

Each step runs a modified Newton iteration on ``A_{n+1}`` with a stored inverse tangent that is
refreshed only when the iteration fails to contract: first its strain columns (the part that
follows the configuration; with diodes or constant-power loads also the circuit columns), then,
if Newton still fails, all of it. The whole loop is compiled.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._jit import njit

from ..piezo.circuits import PORT_CIRCUIT
from ..piezo.network import (
    diode_step_fraction,
    EL_CONSTANT_POWER,
    EL_DIODE,
    EL_SWITCH,
    switch_event_fraction,
    switch_toggle,
)
from ..model.parameters import CircuitParams, SystemArrays
from ..system import (
    evaluate_energies,
    evaluate_into,
    evaluate_residual,
    evaluation_workspace,
    tangent_request,
    work_forces_into,
)
from .settings import PREDICTORS, NewtonSettings  # noqa: F401  (re-exported)
from .linalg import inverse_into, lu_factor_scratch_into, row_envelopes, schur_solve_columns_into, transpose_into


@dataclass(frozen=True)
class GeneralizedAlpha:
    """Integrator settings.

    Attributes
    ----------
    dt_s : float
        Time step (s).
    rho_inf : float
        Spectral radius at infinite frequency, in [0, 1]; 1 = no numerical dissipation.
    """

    dt_s: float
    rho_inf: float = 0.9

    def __post_init__(self):
        if not (self.dt_s > 0 and math.isfinite(self.dt_s)):
            raise ValueError(f"dt_s must be a positive finite time step, got {self.dt_s!r}")
        if not (0.0 <= self.rho_inf <= 1.0):
            raise ValueError(f"rho_inf must lie in [0, 1], got {self.rho_inf!r}")

    @property
    def coefficients(self) -> tuple[float, float, float, float]:
        """(alpha_m, alpha_f, beta, gamma)."""
        r = self.rho_inf
        am = (2 * r - 1) / (r + 1)
        af = r / (r + 1)
        g = 0.5 + af - am
        b = 0.25 * (g + 0.5) ** 2
        return am, af, b, g


@njit(cache=True, inline="always")
def with_switch_states(sa, sw):
    """The model's arrays ``sa`` with the switch states ``sw`` (a run's, (nel,)) in place of
    its own (``sa.circuit.sw_state``, the initial states): the arrays a step loop evaluates
    with. Nothing is copied, and ``sa`` is not changed."""
    c = sa.circuit
    circuit = CircuitParams(
        c.port_B,
        c.port_Cp,
        c.port_G,
        c.port_kind,
        c.port_sig,
        c.port_rl,
        c.port_fb_gain,
        c.port_fb_vmax,
        c.rl_R,
        c.rl_L,
        c.rl_port,
        c.el_kind,
        c.el_a,
        c.el_b,
        c.el_ref,
        c.el_par,
        c.node_v0,
        sw,
    )
    return SystemArrays(sa.layout, sa.beam, sa.loads, sa.signals, circuit, sa.aero)


def with_switch_states_py(sa, sw):
    """:func:`with_switch_states` for Python callers (the same arrays)."""
    return sa._replace(circuit=sa.circuit._replace(sw_state=sw))


@njit(cache=True, inline="always")  # glue: inlined so its callees are optimized once, in march
def _block_reference(v, block_start, vref):
    """vref[i] = largest |v| of the block holding i (the relative-tolerance reference)."""
    for bk in range(block_start.shape[0] - 1):
        mx = 0.0
        for i in range(block_start[bk], block_start[bk + 1]):
            if abs(v[i]) > mx:
                mx = abs(v[i])
        for i in range(block_start[bk], block_start[bk + 1]):
            vref[i] = mx


@njit(
    cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, fastmath={"reassoc", "contract"}
)  # not nnan/ninf: non-finite values must show
def broyden_pass(A, u, w, pending, r, s, g, wn, want_w):
    """One pass over ``A``: ``A += u w^T`` if ``pending``, then ``g = A r`` and, if ``want_w``,
    ``wn = s^T A`` (of the updated ``A``). Three products of a Broyden iteration in one sweep."""
    n = A.shape[0]
    for j in range(n):
        wn[j] = 0.0
    for i in range(n):
        acc = 0.0
        ui = u[i]
        si = s[i]
        if pending and want_w:
            for j in range(n):
                aij = A[i, j] + ui * w[j]
                A[i, j] = aij
                acc += aij * r[j]
                wn[j] += si * aij
        elif pending:
            for j in range(n):
                aij = A[i, j] + ui * w[j]
                A[i, j] = aij
                acc += aij * r[j]
        elif want_w:
            for j in range(n):
                aij = A[i, j]
                acc += aij * r[j]
                wn[j] += si * aij
        else:
            for j in range(n):
                acc += A[i, j] * r[j]
        g[i] = acc


@njit(cache=True, inline="always")  # glue: inlined into both Newton loops
def _apply_increment(g, x1, v1, a1, cx, cv, atol, rtol, vref, s, i_abs0, i_abs1, circuit):
    """A Newton update ``dA = -lam g`` (X and V follow by the integrator's coefficients), stored in
    ``s``; returns (the weighted RMS of the rate increment ``cv dA``, the convergence measure;
    ``lam``).

    ``lam`` (:func:`~piezowing.piezo.network.diode_step_fraction`, 1.0 without diodes) damps an
    update that would carry a diode across its whole corner to the corner's far edge: the
    tangent the update came from has the conductance of the side it left (``G_off`` or
    ``1 / R_on``, eight decades apart for the defaults), which a step taken from the other side
    cannot contract with; the caller rebuilds the tangent there (:func:`dense_step`) or goes on.

    Unknowns ``i_abs0 <= i < i_abs1`` (the circuit networks' node voltages) are judged by their
    absolute tolerance alone: a conducting diode turns a node-voltage error ``d`` into a current
    error ``d / R_on``, which a tolerance relative to the node voltages would leave far too large."""
    n = g.shape[0]
    err = 0.0
    lam = diode_step_fraction(circuit, i_abs0, v1, g, cv)
    for i in range(n):
        da = -lam * g[i]
        s[i] = da
        a1[i] += da
        x1[i] += cx * da
        v1[i] += cv * da
        rel = 0.0 if i_abs0 <= i < i_abs1 else rtol * max(abs(v1[i]), vref[i])
        e_i = cv * da / (atol[i] + rel)
        err += e_i * e_i
    return math.sqrt(err / n), lam


@njit(cache=True, inline="always")  # glue: inlined into both Newton loops
def _newton_verdict(it, err, prev_err, err0, contraction, kappa):
    """(stop, converged, improved) after iteration ``it``: stop when converged, non-finite, or
    contracting by less than ``contraction`` from the third iteration on; ``improved``: the
    iterate is at least 10x closer than the first.

    Converged: the increment is within the tolerance (``err <= 1``, ``err`` its weighted norm in
    units of the tolerance) or, from the third iteration on, the error left in the updated
    iterate, estimated from the last contraction ``theta = err / prev_err`` as
    ``theta / (1 - theta) err`` (the geometric tail of the remaining increments), is at most
    ``kappa`` (the rate test of stiff integrators: Hairer & Wanner's RADAU5, IDA's 0.33). Not
    from the second iteration: its ratio measures the predictor error's fast (mass-controlled)
    part, which converges ~4x faster than what remains (the seed wing's limit cycle: median
    0.013 against 0.055), and would accept too early.
    """
    if not math.isfinite(err):
        return True, False, False
    if err <= 1.0:
        return True, True, True
    if it > 1 and err < prev_err and err * err <= kappa * (prev_err - err):
        # theta / (1 - theta) err <= kappa with theta = err / prev_err, without the division
        return True, True, True
    if it > 1 and err > contraction * prev_err:
        return True, False, err < 0.1 * err0
    return False, False, False


@njit(cache=True, inline="always")  # glue: inlined so its callees are optimized once, in march
def _newton(x1, v1, a1, t1, cx, cv, Sinv, atol, rtol, vref, max_iter, contraction, kappa, broyden, sa, ws):
    """Modified Newton on A_{n+1} in place. Returns (converged, iterations, improved).

    ``improved``: the last iterate is at least 10x closer than the first (a retry may go on
    from it instead of from the predictor).

    With ``broyden`` the stored inverse tangent takes a rank-one ("good" Broyden) update from
    each iteration's secant pair (increment, change of residual), so it follows a tangent that
    drifts with the configuration between refreshes; the update is kept for later steps.
    """
    n = x1.shape[0]
    prev_err = 1e300
    err0 = 1e300
    s_old = np.empty(n)
    g = np.empty(n)
    u = np.empty(n)
    w = np.empty(n)
    wn = np.empty(n)
    # the rank-one update of an iteration is applied in the next iteration's pass over Sinv
    # (which also forms Sinv r and s^T Sinv), and flushed at the end: one pass per iteration.
    # ``pending`` is set by run-time comparisons: a literal True/False passed on would compile
    # another specialization of the pass
    pending = n < 0
    converged = False
    improved = False
    its = max_iter
    k_eff = 0  # iterations since the last damped update (the verdict's count)
    for it in range(max_iter):
        r = evaluate_residual(evaluate_into, x1, v1, a1, t1, 1.0, sa, ws)
        want_w = broyden and it > 0
        broyden_pass(Sinv, u, w, pending, r, s_old, g, wn, want_w)
        pending = n < 0
        if want_w:
            # secant pair (s, y = r - r_old); the matrix that produced s gives Sinv r_old = -s,
            # so Sinv y = g + s and the update u w^T has u = (s - Sinv y) / den = -g / den and
            # w = s^T Sinv
            den = 0.0
            nh = 0.0
            ns_ = 0.0
            for i in range(n):
                hy_i = g[i] + s_old[i]
                den += s_old[i] * hy_i
                nh += hy_i * hy_i
                ns_ += s_old[i] * s_old[i]
            if abs(den) > 1e-8 * math.sqrt(nh * ns_):
                wr = 0.0
                for j in range(n):
                    wr += wn[j] * r[j]
                    w[j] = wn[j]
                for i in range(n):
                    u[i] = -g[i] / den
                pending = n >= 0
                # (Sinv + u w^T) r = g + u (w . r)
                f = 1.0 - wr / den
                for i in range(n):
                    g[i] *= f
        err, lam = _apply_increment(
            g, x1, v1, a1, cx, cv, atol, rtol, vref, s_old, sa.layout.node_start, sa.layout.ind_start, sa.circuit
        )
        if it == 0:
            err0 = err
        if lam < 1.0:
            # a damped update (a diode stopped at its corner's edge): not a converged one, and the
            # verdict starts again from the next (its rate and contraction tests need two
            # undamped iterations)
            k_eff = 0
            continue
        stop, converged, improved = _newton_verdict(k_eff, err, prev_err, err0, contraction, kappa)
        k_eff += 1
        if stop:
            its = it + 1
            break
        prev_err = err
    else:
        improved = prev_err < 0.1 * err0
    if pending:
        broyden_pass(Sinv, u, w, pending, r, s_old, g, wn, n < 0)
    return converged, its, improved


@njit(cache=True, inline="always")  # glue: inlined so its callees are optimized once, in march
def _work_forces(ev, x, v, a, t, sa, kinetic, pw, ws, Q):
    """The energies and powers (``pw``) and the work forces (``Q``, (6, n),
    :func:`~piezowing.system.work_forces_into`) at (X, V, A)."""
    evaluate_energies(ev, x, v, a, t, sa, kinetic, pw, ws)
    work_forces_into(x, v, a, t, sa, ws, Q)


@njit(cache=True, inline="always")  # glue: inlined into march
def _works_start(ev, x, v, a, t, sa, wbuf, pw, ws, Q):
    """The work forces and coordinates at the start of the accounting, into ``wbuf`` (6 n + n),
    if it does not hold them yet (its last entry NaN)."""
    n = x.shape[0]
    if not math.isnan(wbuf[7 * n - 1]):
        return
    _work_forces(ev, x, v, a, t, sa, False, pw, ws, Q)
    for k in range(6):
        for i in range(n):
            wbuf[k * n + i] = Q[k, i]
    for i in range(n):
        wbuf[6 * n + i] = x[i]


@njit(cache=True, inline="always")  # glue: inlined so its callees are optimized once, in march
def _record(ev, x, v, a, t, W, wbuf, sa, out_t, out_x, out_v, out_a, out_e, i_out, store, energy, ws, pw, Q):
    """Accumulate the step's works and store the state if asked.

    The work of each group of forces over the step is ``(X_{n+1} - X_n) . (Q_n + Q_{n+1}) / 2``
    over the strain, port and R-L coordinates (:func:`~piezowing.system.work_forces_into`; the
    previous step's ``Q_n`` and ``X_n`` are kept in ``wbuf``), accumulated in ``W`` (6,).
    Without ``energy`` nothing is evaluated (``pw``, the caller's zeroed array of 7, stays zero
    and zeros are stored). The kinetic energy is evaluated at the stored states only.
    """
    if energy:
        n = x.shape[0]
        m = sa.layout.inflow_start
        _work_forces(ev, x, v, a, t, sa, store, pw, ws, Q)
        for k in range(6):
            acc = 0.0
            for i in range(m):
                acc += (x[i] - wbuf[6 * n + i]) * (wbuf[k * n + i] + Q[k, i])
            W[k] += 0.5 * acc
            for i in range(n):
                wbuf[k * n + i] = Q[k, i]
        for i in range(n):
            wbuf[6 * n + i] = x[i]
    if store and i_out < out_t.shape[0]:
        out_t[i_out] = t
        for i in range(x.shape[0]):
            out_x[i_out, i] = x[i]
            out_v[i_out, i] = v[i]
            out_a[i_out, i] = a[i]
        energy_columns_into(pw, W, out_e[i_out])
        return i_out + 1
    return i_out


#: columns of the energy output: T, U, E_el, W_ext, W_damp, W_load, W_source, W_conservative
N_ENERGY_COLUMNS = 8


@njit(cache=True)
def energy_columns_into(pw, W, row):
    """One row of the energy output (8 columns): T, U, E_el at the state (``pw``), then the
    cumulative works W_ext, W_damp, W_load, W_source and W_conservative (the work of the forces
    of the stored energies and of the piezoelectric coupling) from ``W`` (6,)."""
    row[0] = pw[0]
    row[1] = pw[1]
    row[2] = pw[2]
    row[3] = W[4]
    row[4] = W[2]
    row[5] = W[3]
    row[6] = -W[5]
    row[7] = W[0] + W[1]


@njit(cache=True, inline="always")  # glue: inlined into march
def _tangent_derived(Di, BDi, DiC, aero, ns, i_strip, env_Di, beta_s, delta_s, BDiT, DiCT):
    """What the step loop derives from the stored tangent's Schur blocks (:func:`~piezowing.solvers.linalg.schur_parts`)
    whenever they are new: ``D^-1``'s row envelopes, the inflow directions
    (:func:`_inflow_directions`) and ``B D^-1``, ``D^-1 C`` by columns
    (:func:`schur_solve_columns_into`)."""
    row_envelopes(Di, env_Di)
    _inflow_directions(BDi, Di, aero, ns, i_strip, beta_s, delta_s)
    transpose_into(BDi, BDiT)
    transpose_into(DiC, DiCT)


@njit(cache=True, inline="always")  # glue: inlined so its callees are optimized once, in march
def _newton_schur(
    ev,
    x1,
    v1,
    a1,
    t1,
    cx,
    cv,
    ns,
    LU,
    piv,
    Di,
    BDiT,
    DiCT,
    env_Di,
    atol,
    rtol,
    vref,
    max_iter,
    contraction,
    kappa,
    sa,
    ws,
    g,
):
    """Modified Newton on A_{n+1} in place with the Schur-complement solve of the step's tangent
    (see :func:`march`). Returns (converged, iterations, improved) as :func:`_newton`. ``g`` (length n)
    are the caller's scratch arrays, allocated once per loop."""
    prev_err = 1e300
    err0 = 1e300
    converged = False
    improved = False
    its = max_iter
    k_eff = 0  # iterations since the last damped update (the verdict's count)
    for it in range(max_iter):
        r = evaluate_residual(ev, x1, v1, a1, t1, 1.0, sa, ws)
        schur_solve_columns_into(r, ns, LU, piv, Di, BDiT, DiCT, env_Di, g)
        # the increment overwrites g (the next iteration solves into it again)
        err, lam = _apply_increment(
            g, x1, v1, a1, cx, cv, atol, rtol, vref, g, sa.layout.node_start, sa.layout.ind_start, sa.circuit
        )
        if it == 0:
            err0 = err
        if lam < 1.0:
            k_eff = 0  # a damped update (as in _newton)
            continue
        stop, converged, improved = _newton_verdict(k_eff, err, prev_err, err0, contraction, kappa)
        k_eff += 1
        if stop:
            its = it + 1
            break
        prev_err = err
    else:
        improved = prev_err < 0.1 * err0
    return converged, its, improved


@njit(cache=True, inline="always")  # glue: inlined into march
def _inflow_directions(BDi, Di, aero, ns, i_strip, beta_s, delta_s):
    """``beta_s[e] = B D^-1 u_e`` and ``delta_s[e] = D^-1 u_e`` for the inflow gradient direction
    ``u_e`` of strip ``e`` (``b_e c`` in its inflow rows, zero elsewhere), which the step's
    updates of ``Z`` and ``D^-1 C`` use (see :func:`_step_matrix`)."""
    nst = beta_s.shape[0]
    N = aero.infl_b.shape[0]
    m = Di.shape[0]
    for e in range(nst):
        b = aero.strip_b[e]
        c0 = i_strip + e * N
        for i in range(ns):
            acc = 0.0
            for k in range(N):
                acc += BDi[i, c0 + k] * aero.infl_c[k]
            beta_s[e, i] = b * acc
        for r in range(m):
            acc = 0.0
            for k in range(N):
                acc += Di[r, c0 + k] * aero.infl_c[k]
            delta_s[e, r] = b * acc


@njit(cache=True, inline="always")  # glue: inlined into march
def _step_matrix(Zref, Mnow, Mref, DiCT, beta_s, delta_s, moved, Z, DiCsT, dG):
    """The step's Schur complement ``Z`` and ``D^-1 C`` (by columns: ``DiCsT`` = its transpose)
    with the strain-acceleration columns moved from the stored tangent's (``Mref``) to this
    configuration's (``Mnow``, both from :func:`~piezowing.system.step_mass_into`):
    ``Z = Zref + dM - sum_e beta_e dG_e``, ``D^-1 C = (D^-1 C)_ref + sum_e delta_e dG_e``
    (``DiCT``: the stored tangent's, transposed; ``dM``, ``dG``: the strain block's and the
    inflow rows' changes; the first-order block ``D`` and ``B`` stay those of the stored
    tangent). Strip ``e``'s gradient reaches the strains of elements ``0..e`` only
    (``4 (e + 1)``). ``dG`` (n_strip x ns): the caller's scratch."""
    ns = Z.shape[0]
    nst = beta_s.shape[0]
    m = DiCT.shape[1]
    for i in range(ns):
        for j in range(ns):
            Z[i, j] = Zref[i, j] + Mnow[i, j] - Mref[i, j] if moved else Zref[i, j]
    for j in range(ns):
        for r in range(m):
            DiCsT[j, r] = DiCT[j, r]
    if moved and nst > 0:
        for e in range(nst):
            for j in range(ns):
                dG[e, j] = Mnow[ns + e, j] - Mref[ns + e, j]
        for e in range(nst):
            je = min(4 * (e + 1), ns)
            for i in range(ns):
                f = beta_s[e, i]
                for j in range(je):
                    Z[i, j] -= f * dG[e, j]
            for r in range(m):
                f = delta_s[e, r]
                if f != 0.0:
                    for j in range(je):
                        DiCsT[j, r] += f * dG[e, j]


@njit(cache=True)
def dense_step(
    ev,
    x,
    v,
    a,
    at,
    t,
    hs,
    am,
    af,
    beta,
    gamma,
    Se,
    Sie,
    work,
    xscale,
    atol,
    rtol,
    vref,
    max_iter,
    kappa,
    sa,
    ws,
    g,
    x1,
    v1,
    a1,
    pw,
    commit,
):
    """One step of length ``hs`` from (``x``, ``v``, ``a``, ``at``) at ``t`` into (``x1``, ``v1``,
    ``a1``), and with ``commit`` into the state itself, if it converges (returns whether it did):
    Newton's iteration with the full tangent of this step's coefficients, rebuilt at the iterate
    when an iteration does not contract or an update is damped at a diode's corner (up to eight
    times). The step loop of a model with switches takes it for the two parts of a step split
    at a switching instant, whose lengths differ from the loop's step, and for a step its own
    iteration fails on (a diode's corner right after a switching) (``Se``, ``Sie``, ``work``:
    n x n scratch). Called by :func:`switching_step` alone."""
    n = x.shape[0]
    bp = beta * (1.0 - af) / (1.0 - am)
    gp = gamma * (1.0 - af) / (1.0 - am)
    cx = bp * hs * hs
    cv = gp * hs
    t1 = t + hs
    for i in range(n):
        a1[i] = a[i]
        at1 = ((1.0 - af) * a1[i] + af * a[i] - am * at[i]) / (1.0 - am)
        x1[i] = x[i] + hs * v[i] + hs * hs * (0.5 - beta) * at[i] + hs * hs * beta * at1
        v1[i] = v[i] + hs * (1.0 - gamma) * at[i] + hs * gamma * at1
    converged = False
    for _outer in range(8):
        # n < 0: a run-time False (a literal would compile another specialization)
        ev(x1, v1, a1, t1, 1.0, sa, tangent_request(n, cx, cv, 1.0, n < 0), xscale, Se, pw, ws)
        if not inverse_into(Se, Sie, work):
            return False
        prev_err = 1e300
        err0 = 1e300
        for it in range(max_iter):
            r = evaluate_residual(ev, x1, v1, a1, t1, 1.0, sa, ws)
            for i in range(n):
                acc = 0.0
                for j in range(n):
                    acc += Sie[i, j] * r[j]
                g[i] = acc
            err, lam = _apply_increment(
                g, x1, v1, a1, cx, cv, atol, rtol, vref, g, sa.layout.node_start, sa.layout.ind_start, sa.circuit
            )
            if it == 0:
                err0 = err
            if lam < 1.0:
                # a diode stopped at its corner's edge: the tangent is rebuilt there (that of the
                # side it left cannot contract on this one)
                break
            stop, converged, _ = _newton_verdict(it, err, prev_err, err0, 0.5, kappa)
            if stop:
                break
            prev_err = err
        if converged:
            break
    if not converged or not commit:
        return converged
    for i in range(n):
        at[i] = ((1.0 - af) * a1[i] + af * a[i] - am * at[i]) / (1.0 - am)
        x[i] = x1[i]
        v[i] = v1[i]
        a[i] = a1[i]
    return True


def switching_step(
    ev, settings, state, tol, out, i_out, t, converged, sa, ws, Se, Sie, work_e, vref, g, x1, v1, a1, pw, Qw, armed
):
    """The switching part of a fixed step of :func:`_march` for a model with switches, after the
    loop's own iteration (``converged``: whether it converged; its result in ``x1``, ``v1``,
    ``a1``): at most three dense steps (:func:`dense_step`), from one call site. Part 0 takes the
    step again with Newton's full tangent when the loop's iteration failed; then, if an armed
    switch's control value changes sign over the step (``armed``: the switches watched), parts 1
    and 2 take it again in two parts, to the switching instant and from it, recording the state
    at the instant (its works, and an extra output row) and toggling the switch between them.

    Returns (code, i_out): code -1 the step failed, 0 nothing done (``x1``, ``v1``, ``a1`` hold
    the loop's step), 1 the step retried (its result in ``x1``, ``v1``, ``a1``), 2 the step split
    (the state advanced to its end, committed). With 1 and 2 the stored tangent is to be
    replaced. A kernel of its own, which the loop receives as a first-class function
    (``switch_fn``): the compiled layer passes :func:`no_switching_step` to the loops of models
    without switches, whose first run then compiles none of this.
    """
    h, _, am, af, beta, gamma, rtol, max_iter, _, kappa, _, _, _, _, _, energy = settings
    x, v, a, at, _, W, wbuf, sw, sw_log, sw_count = state
    atol, xscale, _ = tol
    out_t, out_x, out_v, out_a, out_e = out
    n = x.shape[0]
    t1 = t + h
    code = 0
    k_sw = -1
    t_sw = t1
    for part in range(3):
        if part == 0 and converged:
            ok = True
        elif part > 0 and k_sw < 0:
            break
        else:
            # part 0: the whole step with Newton's full tangent, rebuilt at the iterate (its
            # result in x1, v1, a1); part 1: to the instant, a generalized-alpha step; part 2:
            # from it, with the switch in its new state, a backward-Euler step (alpha_m =
            # alpha_f = 0, beta = 1/2, gamma = 1; its At is its A), whose local error is
            # O(hs^2): it restarts the integration (the accelerations of the other switch
            # state are not this one's: a node voltage jumps, an inductor's current starts to
            # ramp); the generalized-alpha step would take the old state's rates for half the
            # part and shift the next switching instant by ~hs/2, a first-order error
            hs = h if part == 0 else (t_sw - t if part == 1 else t1 - t)
            restart = part == 2
            ok = True
            if hs > 1e-9 * h:
                ok = dense_step(
                    ev,
                    x,
                    v,
                    a,
                    at,
                    t,
                    hs,
                    0.0 if restart else am,
                    0.0 if restart else af,
                    0.5 if restart else beta,
                    1.0 if restart else gamma,
                    Se,
                    Sie,
                    work_e,
                    xscale,
                    atol,
                    rtol,
                    vref,
                    max_iter,
                    kappa,
                    sa,
                    ws,
                    g,
                    x1,
                    v1,
                    a1,
                    pw,
                    part > 0,
                )
                if part > 0:
                    t = t + hs
            elif part > 0:
                t = t_sw if part == 1 else t1
            code = 1 if part == 0 else 2  # a fresh stored tangent at the next step
        if part == 0:
            if not ok:
                return -1, i_out
            th_sw, k_sw = switch_event_fraction(t, v, a, t1, v1, a1, sa.circuit, sa.signals, sa.layout, armed)
            for k in range(armed.shape[0]):
                armed[k] = 1
            t_sw = t + th_sw * h
        elif not ok:
            return -1, i_out
        elif part == 1:
            # the state at the instant: its works, stored (the output's extra row), then the switch
            i_out = _record(
                ev,
                x,
                v,
                a,
                t,
                W,
                wbuf,
                sa,
                out_t,
                out_x,
                out_v,
                out_a,
                out_e,
                i_out,
                n < 0,
                energy,
                ws,
                pw,
                Qw,
            )
            switch_toggle(k_sw, t, sw, sw_log, sw_count)
            armed[k_sw] = 0
    return code, i_out


def no_switching_step(
    ev, settings, state, tol, out, i_out, t, converged, sa, ws, Se, Sie, work_e, vref, g, x1, v1, a1, pw, Qw, armed
):
    """:func:`switching_step`'s stand-in for the loop of a model without switches (which never
    calls it): its signature, no code."""
    return 0 if converged else -1, i_out


class MarchSettings(NamedTuple):
    """The fixed-step loop's settings, fixed over a run (:func:`_march`)."""

    h: float  # time step, s
    out_every: int  # store every out_every-th step
    am: float  # generalized-alpha coefficients alpha_m, alpha_f, beta, gamma
    af: float
    beta: float
    gamma: float
    rtol: float  # Newton: relative tolerance on rate increments
    max_iter: int  # Newton: iterations per attempt
    contraction: float  # Newton: refresh when an iteration contracts by less
    kappa: float  # Newton: rate-test constant
    refresh_after: int  # refresh the stored tangent after a step needing more iterations
    mass_after: int  # move the mass columns after a step needing more iterations
    predictor: int  # NewtonSettings.predictor_code
    theta: float  # error-feedback weight of the predictor
    blend: float  # weight of the new tangent in a routine refresh
    energy: bool  # evaluate the energy terms every step


class MarchState(NamedTuple):
    """The integrator's state, advanced in place: coordinates, rates, accelerations and
    pseudo-accelerations, the predictor's history, and the energy accumulators."""

    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    at: np.ndarray
    a_hist: np.ndarray  # the predictor's memory (last acceleration or last predictor error)
    W: np.ndarray  # (6,) the works of the six groups of work forces (system.work_forces_into), cumulative
    wbuf: np.ndarray  # (7 n,) the work forces (6 n) and the coordinates (n) at the end of the last step;
    # NaN in the last entry: not yet evaluated (the loop evaluates them at its start)
    # the circuit networks' switches (piezowing.piezo.network, "Switch"), the discrete part of the
    # state: the fixed-step loop switches them at located instants and logs the events
    sw: np.ndarray  # (nel,) 1.0 closed, 0.0 open (switches; unused for other elements)
    sw_log: np.ndarray  # (rows, 3) the run's switching events: time (s), element, new state
    sw_count: np.ndarray  # (1,) int64 events of the run (those beyond the log's rows are counted only)


class StoredTangent(NamedTuple):
    """The stored step tangent and its Schur blocks, kept across chunks of a run."""

    S: np.ndarray  # (n, n) difference columns of the step tangent
    Di: np.ndarray  # D^-1 of the first-order block
    BDi: np.ndarray  # B D^-1
    DiC: np.ndarray  # D^-1 C
    Zref: np.ndarray  # the Schur complement A - B D^-1 C
    Mref: np.ndarray  # the analytic mass columns at the stored tangent (step_mass_rows x ns)
    flags: np.ndarray  # int64 (1,): 0 while S is new (its blocks not yet built)


class Tolerances(NamedTuple):
    """Newton's per-unknown tolerances and scales."""

    atol: np.ndarray  # absolute tolerance of each rate
    xscale: np.ndarray  # characteristic size of each coordinate (difference steps)
    block_start: np.ndarray  # int64 block boundaries (StateLayout.block_starts)


class AdaptiveSettings(NamedTuple):
    """The error-controlled loop's settings (:func:`march_adaptive`; see :class:`StepControl`)."""

    am: float  # generalized-alpha coefficients alpha_m, alpha_f, beta, gamma
    af: float
    beta: float
    gamma: float
    rtol: float  # Newton: relative tolerance on rate increments
    max_iter: int
    contraction: float
    kappa: float
    broyden: bool  # rank-one updates of the stored inverse
    e_rtol: float  # local error: relative tolerance
    e_atol: np.ndarray  # local error: absolute tolerance of each coordinate
    dt_min: float  # step bounds, s
    dt_max: float
    safety: float  # step factor safety * e^(-1/3), within [shrink, grow]
    shrink: float
    grow: float


class Output(NamedTuple):
    """The stored history (rows filled from ``i_out`` on)."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    e: np.ndarray  # (rows, 7) kinetic, strain, electric, W_ext, W_damp, W_load, W_source


def _march(ev, mass_fn, schur_fn, switch_fn, settings, state, t, n_steps, tangent, tol, out, i_out, sa):
    """Advance ``n_steps`` steps from time ``t`` in place. Returns (status, steps_done, t, i_out,
    n_refresh, n_iter).

    ``settings`` (:class:`MarchSettings`), ``state`` (:class:`MarchState`, advanced in place),
    ``tangent`` (:class:`StoredTangent`, kept from chunk to chunk), ``tol``
    (:class:`Tolerances`), ``out`` (:class:`Output`, filled from row ``i_out``); ``ev``,
    ``mass_fn``, ``schur_fn`` and ``switch_fn`` are :func:`~piezowing.system.evaluate_into`,
    :func:`~piezowing.system.step_mass_into`, :func:`~piezowing.solvers.linalg.schur_parts` and
    :func:`switching_step` (:func:`no_switching_step` for a model without switches; passed in
    so that the compiled layer can bind them directly or through pointers).

    status: 0 ok, 1 Newton failed, 2 non-finite state. Without ``energy`` the energy terms are not
    evaluated (zeros stored; a run that only needs the motion saves ~a third of a residual per step).
    ``W`` accumulates the works of the six groups of work forces over each step (``_record``);
    ``wbuf`` holds the work forces and coordinates at the end of the last step.

    The Newton matrix of a step is the stored tangent ``S`` (difference columns, refreshed
    lazily) with its strain-acceleration columns moved to the step's predicted configuration.
    Those columns are analytic (:func:`~piezowing.system.step_mass_into`): the structural mass
    and the strips' apparent mass in the strain rows, rank-one gradients ``b_e c G_e`` in the
    inflow rows of strip ``e``. For the Schur complement ``Zref = A - B D^-1 C`` of ``S``
    (strain block ``A``, first-order block ``D``) the step solves with
    ``Z = Zref + dM - sum_e (B D^-1 b_e c) dG_e`` and ``D^-1 C + sum_e (D^-1 b_e c) dG_e``
    (:func:`_step_matrix`), ``dM``, ``dG`` the changes from ``Mref`` (the analytic columns at
    the refresh) to the predicted configuration. The mass block drifts fastest with the
    configuration: on the seed wing's limit cycle a tangent one step old contracts Newton by
    ~0.2 per iteration, ~0.04 with the mass moved, and after 80 steps >1 (diverging) against ~0.2.
    With the structural mass alone moved, the 100 s limit cycle at 72.5 m/s needed 5.46
    iterations per step and 2 refreshes (4163 without blending); with the apparent mass and the
    inflow rows moved too, 3.90 and none.
    ``Z`` is factored again before a step whose predecessor needed more than ``mass_after``
    iterations. ``flags[0] == 0`` means ``S`` is new (from the caller): its blocks ``Di``,
    ``BDi``, ``DiC``, ``Zref`` and ``Mref`` are built first. A routine refresh and the first
    retry of a step recompute the twist and bending columns of ``S`` (the part that follows the
    configuration), the second retry all of them. A retry continues from the failed attempt's
    last iterate when that is 10x closer than its first, otherwise from the predictor.

    A routine refresh (after a step that needed more than ``refresh_after`` iterations) stores
    ``(1 - blend) S_old + blend S_new`` (and the same blend of the two masses as ``Mref``): on a
    limit cycle the slow steps come at the extremes of the motion, so a tangent replaced there
    is the one farthest from the opposite extreme, which then needs a refresh in its turn (two
    per cycle, indefinitely, on the seed wing); blended, the stored tangent settles between them.
    ``blend = 1`` replaces it. Retries always take the new tangent.

    With switches in a circuit network (:mod:`piezowing.piezo.network`, "Switch"), each
    converged step is checked for a switching instant (a sign change of a watched control
    value, :func:`~piezowing.piezo.network.switch_event_fraction`; :func:`switching_step`); a
    step with one is taken again in two parts by :func:`dense_step`, a generalized-alpha part to the secant's instant
    and, after the switch toggles, a backward-Euler part to the step's end (docs/theory.md,
    "Switches and SSHI"), and the stored tangent is replaced at the next step. Such a model also
    retries a step that its iteration cannot converge with :func:`dense_step`. The switch states
    and the event log are the run's (``state.sw``, ``sw_log``, ``sw_count``); the network rows
    evaluate with them in place of the model's initial states (``sa.circuit.sw_state``), which no
    run changes.
    """
    (
        h,
        out_every,
        am,
        af,
        beta,
        gamma,
        rtol,
        max_iter,
        contraction,
        kappa,
        refresh_after,
        mass_after,
        predictor,
        theta,
        blend,
        energy,
    ) = settings
    x, v, a, at, a_hist, W, wbuf, sw, sw_log, sw_count = state
    # the run's switch states, which the network rows read: the model's arrays with them
    # (``sa.circuit.sw_state``, the model's initial states, is never changed)
    sa = with_switch_states(sa, sw)
    S, Di, BDi, DiC, Zref, Mref, flags = tangent
    atol, xscale, block_start = tol
    out_t, out_x, out_v, out_a, out_e = out
    n = x.shape[0]
    ns = sa.layout.n_strain
    vref = np.zeros(n)
    bp = beta * (1.0 - af) / (1.0 - am)
    gp = gamma * (1.0 - af) / (1.0 - am)
    cx = bp * h * h
    cv = gp * h
    n_refresh = 0
    n_iter_total = 0
    need_refresh = False
    a1 = np.empty(n)
    a_pred = np.empty(n)
    x1 = np.empty(n)
    v1 = np.empty(n)
    LU = np.empty((ns, ns))
    Mnow = np.empty_like(Mref)
    Sold = np.empty((n, ns))
    piv = np.empty(ns, dtype=np.int64)
    rc_lu = np.empty(ns)  # the LU's scratch row
    env_Di = np.zeros((n - ns, 2), dtype=np.int64)
    ws = evaluation_workspace(sa.layout.n_elements, n)
    g = np.empty(n)  # scratch of the Newton loop and the step's energy terms
    pw = np.zeros(7)  # the step's energy terms
    Qw = np.empty((6, n))  # the step's work forces
    if energy:
        _works_start(ev, x, v, a, t, sa, wbuf, pw, ws, Qw)
    nst = Mref.shape[0] - ns  # strips whose inflow rows follow the configuration (see step_mass_into)
    i_strip = sa.layout.inflow_start - ns  # first inflow state within the first-order block
    # B D^-1 and D^-1 C by columns (schur_solve_columns_into): the stored tangent's, and the
    # step matrix's D^-1 C
    BDiT = np.empty((n - ns, ns))
    DiCT = np.empty((ns, n - ns))
    DiCsT = np.empty((ns, n - ns))
    beta_s = np.zeros((nst, ns))  # B D^-1 applied to strip e's inflow gradient direction b_e c
    delta_s = np.zeros((nst, n - ns))  # D^-1 applied to it
    dG = np.empty((nst, ns))  # scratch of _step_matrix: the inflow rows' change of gradient
    # columns of a routine refresh and a first retry: the strains', and with nonlinear circuit
    # elements (diodes, constant-power loads) also the ports', R-L branches' and networks' (a
    # diode that switches changes them; they cost no kinematics), with D^-1 rebuilt
    n_cols = ns
    n_sw = 0
    for k in range(sa.circuit.el_kind.shape[0]):
        kind = sa.circuit.el_kind[k]
        if kind == EL_DIODE or kind == EL_CONSTANT_POWER or kind == EL_SWITCH:
            n_cols = sa.layout.inflow_start
        if kind == EL_SWITCH:
            n_sw += 1
    # switching instants (see the docstring): the dense steps' scratch, and which switches are
    # watched (not in the step after they switched)
    ne_sw = n if n_sw > 0 else 0
    Se = np.empty((ne_sw, ne_sw))
    Sie = np.empty((ne_sw, ne_sw))
    work_e = np.empty((ne_sw, ne_sw))
    armed = np.ones(sa.circuit.el_kind.shape[0], dtype=np.int64)
    fresh = False  # the next refresh replaces the stored tangent (after a switching)
    cv_pred = np.zeros(n, dtype=np.bool_)
    for i in range(sa.layout.node_start, sa.layout.ind_start):
        cv_pred[i] = True
    for p in range(sa.layout.n_port):
        if sa.circuit.port_kind[p] == PORT_CIRCUIT:
            cv_pred[sa.layout.port_start + p] = True
    if flags[0] == 0:
        # n >= 0: a run-time True (a literal argument would compile another specialization)
        if not schur_fn(S, ns, Di, BDi, DiC, Zref, n >= 0):
            return 1, 0, t, i_out, n_refresh, n_iter_total
        mass_fn(x[:ns], sa, Mref)
        flags[0] = 1
    _tangent_derived(Di, BDi, DiC, sa.aero, ns, i_strip, env_Di, beta_s, delta_s, BDiT, DiCT)
    mass_due = True  # the step tangent is factored before the first step
    for step in range(n_steps):
        t1 = t + h
        converged = False
        # reference rate of each block: its largest magnitude at the start of the step, so that
        # nearly-zero components are judged relative to their block, not to round-off
        _block_reference(v, block_start, vref)
        # predictor (explicit loops rather than array expressions: each of those is a compiled
        # kernel of its own, seconds of first-run compile time in all)
        for i in range(n):
            if cv_pred[i]:
                # circuit-network nodes and their ports: constant rate (most are algebraic, held
                # by conducting diodes, and their accelerations alternate step to step)
                a1[i] = ((1.0 - am) * (-(1.0 - gamma) / gamma) * at[i] + am * at[i] - af * a[i]) / (1.0 - af)
            elif predictor == 3:
                # error feedback: a_hist holds the last step's predictor error
                a1[i] = a[i] + theta * a_hist[i]
            elif predictor == 2:
                # linear extrapolation of the accelerations from the last two steps (smooth motions)
                a1[i] = 2.0 * a[i] - a_hist[i]
            elif predictor == 1:
                # constant velocity: V_{n+1} = V_n, i.e. At_{n+1} = -(1 - gamma)/gamma At_n; suits
                # motions dominated by stiff (h omega >> 1) components
                a1[i] = ((1.0 - am) * (-(1.0 - gamma) / gamma) * at[i] + am * at[i] - af * a[i]) / (1.0 - af)
            else:
                # constant acceleration (the usual Newmark predictor); suits resolved motions
                a1[i] = a[i]
            a_pred[i] = a1[i]
        it_used = 0
        improved = False
        for attempt in range(3):
            for i in range(n):
                if attempt > 0 and not improved:
                    a1[i] = a_pred[i]  # a retry starts again from the predictor unless Newton got closer
                at1 = ((1.0 - af) * a1[i] + af * a[i] - am * at[i]) / (1.0 - am)
                x1[i] = x[i] + h * v[i] + h * h * (0.5 - beta) * at[i] + h * h * beta * at1
                v1[i] = v[i] + h * (1.0 - gamma) * at[i] + h * gamma * at1
            # a retry of a model with nonlinear circuit elements is a full Newton iteration: the
            # tangent (strain and circuit columns) is rebuilt at every iterate, so that the
            # iteration follows a diode through its corner (a frozen tangent of the other side
            # does not contract)
            full = attempt > 0 and n_cols > ns
            it_used = 0
            lu_failed = False
            for _outer in range(max_iter if full else 1):
                need_refresh_now = need_refresh or attempt > 0
                moved = False  # the step matrix is Zref + Mnow - Mref (else Zref)
                if need_refresh_now:
                    # routine refresh and first retry: twist and bending columns; second retry: all.
                    # A routine refresh blends the new columns with the old ones (weight ``blend`` of
                    # the new); a retry takes the new ones as they are
                    wn = blend if attempt == 0 and not fresh else 1.0
                    fresh = False
                    if wn < 1.0:
                        for i in range(n):
                            for j in range(ns):
                                Sold[i, j] = S[i, j]
                    ev(
                        x1,
                        v1,
                        a1,
                        t1,
                        1.0,
                        sa,
                        tangent_request(n_cols if attempt < 2 else n, cx, cv, 1.0, attempt < 2),
                        xscale,
                        S,
                        pw,
                        ws,
                    )
                    if wn < 1.0:
                        for i in range(n):
                            for j in range(ns):
                                S[i, j] = (1.0 - wn) * Sold[i, j] + wn * S[i, j]
                    if not schur_fn(S, ns, Di, BDi, DiC, Zref, attempt == 2 or n_cols > ns):
                        return 1, step, t, i_out, n_refresh, n_iter_total
                    _tangent_derived(Di, BDi, DiC, sa.aero, ns, i_strip, env_Di, beta_s, delta_s, BDiT, DiCT)
                    # the mass at this configuration; a blended tangent carries the same blend of the
                    # two masses, which the step's matrix then moves to this one
                    mass_fn(x1[:ns], sa, Mnow)
                    for i in range(ns + nst):
                        for j in range(ns):
                            Mref[i, j] = (1.0 - wn) * Mref[i, j] + wn * Mnow[i, j] if wn < 1.0 else Mnow[i, j]
                    moved = wn < 1.0
                    n_refresh += 1
                    need_refresh = False
                elif mass_due:
                    # the stored tangent with its mass block moved to the predicted configuration
                    # (mass_after >= max_iter: never moved, the stored tangent as it is)
                    moved = mass_after < max_iter
                    if moved:
                        mass_fn(x1[:ns], sa, Mnow)
                if need_refresh_now or mass_due:
                    # the step's matrix, factored for this step and the next ones
                    _step_matrix(Zref, Mnow, Mref, DiCT, beta_s, delta_s, moved, LU, DiCsT, dG)
                    mass_due = False
                    if not lu_factor_scratch_into(LU, piv, rc_lu):
                        if need_refresh_now:
                            return 1, step, t, i_out, n_refresh, n_iter_total
                        need_refresh = True  # not a failure yet: the retry refreshes the tangent
                        lu_failed = True
                        break
                converged, its, improved = _newton_schur(
                    ev,
                    x1,
                    v1,
                    a1,
                    t1,
                    cx,
                    cv,
                    ns,
                    LU,
                    piv,
                    Di,
                    BDiT,
                    DiCsT,
                    env_Di,
                    atol,
                    rtol,
                    vref,
                    1 if full else max_iter,
                    contraction,
                    kappa,
                    sa,
                    ws,
                    g,
                )
                it_used += its
                n_iter_total += its
                if converged:
                    break
                finite_it = True
                for i in range(n):
                    if not math.isfinite(v1[i]):
                        finite_it = False
                if not finite_it:
                    break
            if lu_failed:
                continue
            if converged:
                break
            need_refresh = True
        # a model with switches (see the docstring): the step again when the loop's iteration
        # failed, and a step with a switching instant in two parts, by dense steps (a kernel of
        # its own, passed in: the loops of models without switches get a stand-in)
        k_sw = 0
        if n_sw > 0:
            k_sw, i_out = switch_fn(
                ev,
                settings,
                state,
                tol,
                out,
                i_out,
                t,
                converged,
                sa,
                ws,
                Se,
                Sie,
                work_e,
                vref,
                g,
                x1,
                v1,
                a1,
                pw,
                Qw,
                armed,
            )
            converged = k_sw >= 0
            if k_sw > 0:
                # a fresh stored tangent at the next step
                need_refresh = True
                fresh = True
        if not converged:
            return 1, step, t, i_out, n_refresh, n_iter_total
        if it_used > refresh_after:
            need_refresh = True
        if it_used > mass_after:
            mass_due = True
        finite = True
        if k_sw == 2:
            # a split step: the state is the second part's (committed by the dense steps)
            for i in range(n):
                a_hist[i] = 0.0 if predictor == 3 else a[i]
                if not math.isfinite(x[i]) or not math.isfinite(v[i]):
                    finite = False
        else:
            for i in range(n):
                at[i] = ((1.0 - af) * a1[i] + af * a[i] - am * at[i]) / (1.0 - am)
                a_hist[i] = a1[i] - a_pred[i] if predictor == 3 else a[i]
                x[i] = x1[i]
                v[i] = v1[i]
                a[i] = a1[i]
                if not math.isfinite(x[i]) or not math.isfinite(v[i]):
                    finite = False
        t = t1
        if not finite:
            return 2, step + 1, t, i_out, n_refresh, n_iter_total
        i_out = _record(
            ev,
            x,
            v,
            a,
            t,
            W,
            wbuf,
            sa,
            out_t,
            out_x,
            out_v,
            out_a,
            out_e,
            i_out,
            (step + 1) % out_every == 0,
            energy,
            ws,
            pw,
            Qw,
        )
    return 0, n_steps, t, i_out, n_refresh, n_iter_total


#: the fixed-step loop's arguments after its four functions (the compiled layer, piezowing.kernels,
#: types and exports it by these names)
MARCH_PARAMETERS = tuple(inspect.signature(_march).parameters)[4:]


@dataclass(frozen=True)
class StepControl:
    """Error control for the time step (optional; a fixed step is the default).

    The local error of each step is estimated from the change of pseudo-acceleration,
    ``e = h^2 |beta - 1/6| (At_{n+1} - At_n)`` (Zienkiewicz & Xie 1991), weighted by
    ``atol + rtol |X|`` per coordinate (RMS); steps with ``e > 1`` are rejected and the step is
    scaled by ``safety * e^(-1/3)`` within [shrink, grow], bounded by [dt_min_s, dt_max_s].
    """

    rtol: float = 1e-4
    atol_strain: float = 1e-7
    atol_other: float = 1e-9
    dt_min_s: float = 1e-7
    dt_max_s: float = 1e-1
    safety: float = 0.9
    shrink: float = 0.3
    grow: float = 2.0

    def __post_init__(self):
        if not (0 < self.dt_min_s <= self.dt_max_s):
            raise ValueError("StepControl needs 0 < dt_min_s <= dt_max_s")
        if not (self.rtol > 0 and self.atol_strain > 0 and self.atol_other > 0):
            raise ValueError("StepControl tolerances must be positive")
        if not (0 < self.shrink < 1 < self.grow and 0 < self.safety <= 1):
            raise ValueError("StepControl needs 0 < shrink < 1 < grow and 0 < safety <= 1")


#: the error-controlled loop keeps its step while the controller's proposed factor lies in
#: [STEP_KEEP_LOW, STEP_KEEP_HIGH] (the error estimate stays below 1 there: a factor of 0.9
#: means an estimate of 0.9^-3 * safety^3 ~ 1.0 at the default safety)
STEP_KEEP_LOW = 0.9
STEP_KEEP_HIGH = 1.5
#: the error-controlled loop's step sizes: first step x 2^(k / STEP_LEVELS_PER_OCTAVE), rounded
#: down (a smaller step is as accurate), within [dt_min, dt_max]
STEP_LEVELS_PER_OCTAVE = 4
#: inverse tangents kept, one per recent step size (reused when a size recurs)
STEP_TANGENTS_KEPT = 4
#: Newton iterations beyond which a kept tangent is rebuilt at its next use
STEP_TANGENT_REFRESH_ITERATIONS = 5


@njit(cache=True, inline="always")
def _step_level(h, h_ref, dt_min, dt_max):
    """``h`` rounded down to a level ``h_ref 2^(k / STEP_LEVELS_PER_OCTAVE)``, within [dt_min, dt_max]."""
    k = math.floor(STEP_LEVELS_PER_OCTAVE * math.log2(h / h_ref) + 1e-9)
    return max(dt_min, min(dt_max, h_ref * 2.0 ** (k / STEP_LEVELS_PER_OCTAVE)))


@njit(cache=True)
def march_adaptive(settings, state, t, h, t_stop, tol, out, i_out, max_steps, sa):
    """Error-controlled steps from ``t`` with first step ``h`` until ``t_stop`` (or until the
    output buffer is full, or ``max_steps``).

    ``settings`` (:class:`AdaptiveSettings`), ``state`` (:class:`MarchState`, advanced in place;
    its ``a_hist`` is not used: the predictor is the last acceleration), ``tol``
    (:class:`Tolerances`), ``out`` (:class:`Output`, filled from row ``i_out``). Every accepted
    step is stored. Returns (status, steps, t, i_out, h_next, n_reject, n_iter). status: 0
    reached t_stop or buffer full, 1 Newton failed at dt_min, 2 non-finite.
    """
    (
        am,
        af,
        beta,
        gamma,
        rtol,
        max_iter,
        contraction,
        kappa,
        broyden,
        e_rtol,
        e_atol,
        dt_min,
        dt_max,
        safety,
        shrink,
        grow,
    ) = settings
    x, v, a, at, _, W, wbuf, _, _, _ = state
    atol, xscale, block_start = tol
    out_t, out_x, out_v, out_a, out_e = out
    n = x.shape[0]
    vref = np.zeros(n)
    steps = 0
    n_rej = 0
    n_iter_total = 0
    # inverse tangents of the last few step sizes (the controller's steps are quantized to
    # STEP_LEVELS_PER_OCTAVE levels per factor 2 from the first step, so the same sizes recur)
    n_cache = STEP_TANGENTS_KEPT
    cache_inv = np.zeros((n_cache, n, n))
    cache_h = np.full(n_cache, -1.0)
    cache_used = np.zeros(n_cache, dtype=np.int64)
    cur = 0
    h_ref = h
    S = np.zeros((n, n))
    work = np.empty((n, n))
    ws = evaluation_workspace(sa.layout.n_elements, x.shape[0])
    pw = np.zeros(7)  # the step's energy terms
    Qw = np.empty((6, n))  # the step's work forces
    _works_start(evaluate_into, x, v, a, t, sa, wbuf, pw, ws, Qw)
    ce = abs(beta - 1.0 / 6.0)
    while t < t_stop - 1e-14 and i_out < out_t.shape[0] and steps < max_steps:
        h = min(h, t_stop - t, dt_max)
        bp = beta * (1.0 - af) / (1.0 - am)
        gp = gamma * (1.0 - af) / (1.0 - am)
        cx = bp * h * h
        cv = gp * h
        _block_reference(v, block_start, vref)
        t1 = t + h
        a1 = a.copy()
        at1 = ((1.0 - af) * a1 + af * a - am * at) / (1.0 - am)
        x1 = x + h * v + h * h * (0.5 - beta) * at + h * h * beta * at1
        v1 = v + h * (1.0 - gamma) * at + h * gamma * at1
        if cache_h[cur] != h:
            hit = -1
            for k in range(n_cache):
                if cache_h[k] == h:
                    hit = k
            if hit < 0:
                # a new step size: its tangent, in the least recently used slot
                hit = 0
                for k in range(n_cache):
                    if cache_used[k] < cache_used[hit]:
                        hit = k
                # n < 0: a run-time False (a literal would compile a second specialization)
                evaluate_into(x1, v1, a1, t1, 1.0, sa, tangent_request(n, cx, cv, 1.0, n < 0), xscale, S, pw, ws)
                if not inverse_into(S, cache_inv[hit], work):
                    return 1, steps, t, i_out, h, n_rej, n_iter_total
                cache_h[hit] = h
            cur = hit
        cache_used[cur] = steps + n_rej + 1
        Sinv = cache_inv[cur]
        converged, its, _ = _newton(
            x1, v1, a1, t1, cx, cv, Sinv, atol, rtol, vref, max_iter, contraction, kappa, broyden, sa, ws
        )
        n_iter_total += its
        if not converged or its > STEP_TANGENT_REFRESH_ITERATIONS:
            cache_h[cur] = -1.0  # stale: rebuilt at its next use
        if not converged:
            n_rej += 1
            if h <= dt_min * (1 + 1e-12):
                return 1, steps, t, i_out, h, n_rej, n_iter_total
            h = _step_level(max(h * shrink, dt_min), h_ref, dt_min, dt_max)
            continue
        at_new = ((1.0 - af) * a1 + af * a - am * at) / (1.0 - am)
        est = 0.0
        for i in range(n):
            tol = e_atol[i] + e_rtol * abs(x1[i])
            e_i = h * h * ce * (at_new[i] - at[i]) / tol
            est += e_i * e_i
        est = math.sqrt(est / n)
        fac = safety * est ** (-1.0 / 3.0) if est > 0 else grow
        fac = min(grow, max(shrink, fac))
        if est > 1.0 and h > dt_min * (1 + 1e-12):
            n_rej += 1
            h = _step_level(max(h * fac, dt_min), h_ref, dt_min, dt_max)
            continue
        at[:] = at_new
        x[:] = x1
        v[:] = v1
        a[:] = a1
        t = t1
        steps += 1
        for i in range(n):
            if not math.isfinite(x[i]) or not math.isfinite(v[i]):
                return 2, steps, t, i_out, h, n_rej, n_iter_total
        # e_rtol > 0 (validated): a run-time True, a literal would compile another specialization
        i_out = _record(
            evaluate_into,
            x,
            v,
            a,
            t,
            W,
            wbuf,
            sa,
            out_t,
            out_x,
            out_v,
            out_a,
            out_e,
            i_out,
            True,
            e_rtol > 0.0,
            ws,
            pw,
            Qw,
        )
        # the step is kept while the proposed change is small: a new step size costs a new
        # tangent and its factorization (dense, n^3), a kept one reuses them
        if fac < STEP_KEEP_LOW or fac > STEP_KEEP_HIGH:
            h = _step_level(h * fac, h_ref, dt_min, dt_max)
    return 0, steps, t, i_out, h, n_rej, n_iter_total
