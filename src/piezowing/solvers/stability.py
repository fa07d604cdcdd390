"""Linear stability about an equilibrium, with electrical and inflow states in the eigenproblem.

The residual ``r(X, V, A)`` is linearized at ``(X_eq, V_eq, 0)``: ``M dA + C dV + K dX = 0``.
Only the strains have a stiffness; the other coordinates (flux linkages, R-L charges, integrals
of the inflow states) enter through their rates only, so the first-order state is
``z = [dX_strain, dV]`` with

    [I 0; 0 M] zdot = [0 [I 0]; -K[:, strain] -C] z.

Rows without inertia (prescribed-voltage ports) make the pencil singular; their infinite
eigenvalues are discarded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq, linear_sum_assignment

from ..interrupts import Interrupted, stop_requests
from ..model.parameters import SystemArrays
from .common import SolverError, single_thread_blas
from .frequency import linearize


@dataclass
class Eigen:
    eigenvalues: np.ndarray  # (k,) complex, 1/s
    eigenvectors: np.ndarray  # (n_state, k)

    @property
    def frequency_hz(self) -> np.ndarray:
        return np.abs(self.eigenvalues.imag) / (2 * np.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        lam = self.eigenvalues
        return -lam.real / np.maximum(np.abs(lam), 1e-300)


def state_matrices(sa: SystemArrays, x_eq, v_eq=None, t: float = 0.0):
    lay = sa.layout
    ns, npo, nrl, n = lay.n_strain, lay.n_port, lay.n_rl, lay.n
    M, C, K = linearize(sa, x_eq, v_eq, t)
    m = ns + n
    E = np.zeros((m, m))
    A = np.zeros((m, m))
    E[:ns, :ns] = np.eye(ns)
    E[ns:, ns:] = M
    A[:ns, ns : ns + ns] = np.eye(ns)
    A[ns:, :ns] = -K[:, :ns]
    A[ns:, ns:] = -C
    return E, A


def eigen(sa: SystemArrays, x_eq, v_eq=None, t: float = 0.0, max_abs: float = 1e7) -> Eigen:
    """Finite eigenvalues (|lambda| < max_abs) sorted by decreasing real part."""
    E, A = state_matrices(sa, x_eq, v_eq, t)
    with single_thread_blas():
        lam, vec = sla.eig(A, E)
    ok = np.isfinite(lam) & (np.abs(lam) < max_abs)
    lam, vec = lam[ok], vec[:, ok]
    order = np.argsort(-lam.real)
    return Eigen(lam[order], vec[:, order])


def eigenvalues(sa: SystemArrays, x_eq, v_eq=None, t: float = 0.0, max_abs: float = 1e7) -> np.ndarray:
    """The finite eigenvalues of :func:`eigen` (|lambda| < max_abs, sorted by decreasing real
    part) without the eigenvectors, at a third of the cost.

    A row without inertia whose only entry is its own damping (a prescribed-voltage port:
    ``(C_p / tau) dv_p = 0``) fixes its rate at zero: that state is dropped (its eigenvalue is
    the pencil's infinite one). The rest is reduced to the standard problem
    ``[0 [I 0]; -M^-1 K[:, strain] -M^-1 C]``; if another row has no inertia, or ``M`` is
    singular, the pencil's generalized eigenvalues are taken instead."""
    lay = sa.layout
    ns = lay.n_strain
    M, C, K = linearize(sa, x_eq, v_eq, t)
    n = M.shape[0]
    no_mass = np.abs(M).max(axis=1) == 0
    C_off = C - np.diag(np.diag(C))
    fixed = no_mass & (np.abs(C_off).max(axis=1) == 0) & (np.abs(K).max(axis=1) == 0) & (np.diag(C) != 0)
    keep = np.flatnonzero(~fixed)
    with single_thread_blas():
        if not no_mass[keep].any():
            Mk, Ck, Kk = M[np.ix_(keep, keep)], C[np.ix_(keep, keep)], K[np.ix_(keep, np.arange(ns))]
            try:
                MK = sla.lu_solve(sla.lu_factor(Mk, check_finite=False), np.hstack([Kk, Ck]), check_finite=False)
            except (np.linalg.LinAlgError, ValueError):
                MK = None
            if MK is not None and np.all(np.isfinite(MK)):
                m = ns + keep.size
                A = np.zeros((m, m))
                A[:ns, ns : 2 * ns] = np.eye(ns)
                A[ns:, :] = -MK
                lam = sla.eigvals(A, check_finite=False)
                lam = lam[np.isfinite(lam) & (np.abs(lam) < max_abs)]
                return lam[np.argsort(-lam.real)]
        m = ns + n
        E = np.zeros((m, m))
        A = np.zeros((m, m))
        E[:ns, :ns] = np.eye(ns)
        E[ns:, ns:] = M
        A[:ns, ns : 2 * ns] = np.eye(ns)
        A[ns:, :ns] = -K[:, :ns]
        A[ns:, ns:] = -C
        lam = sla.eigvals(A, E, check_finite=False)
    lam = lam[np.isfinite(lam) & (np.abs(lam) < max_abs)]
    return lam[np.argsort(-lam.real)]


@dataclass
class FlutterResult:
    speeds_m_s: np.ndarray
    eigenvalues: list  # per speed: complex array of oscillatory eigenvalues
    max_real: np.ndarray  # largest growth(lambda) among oscillatory eigenvalues per speed
    flutter_speed_m_s: float | None
    flutter_frequency_hz: float | None
    divergence_speed_m_s: float | None
    complete: bool = True  # False: the sweep stopped early (a failed solve or a stop request)
    status: str = "complete"  # why it stopped, and what was kept
    signal: int = 0  # the signal that stopped the sweep or its refinement, 0 otherwise
    #: True when divergence_speed_m_s was refined between two grid speeds; False when it is the
    #: first speed of the sweep or refinement stopped (then it is "at or below" that speed)
    divergence_refined: bool = False
    #: True when flutter_speed_m_s was refined to the tolerance (False: grid bracket midpoint)
    flutter_refined: bool = False
    tolerance_rel: float = 1e-3
    #: per speed: True where the static equilibrium solve failed (eigenvalues empty, i.e. NaN in
    #: the tracked modes, max_real NaN); None: no speed failed
    failed: np.ndarray | None = None
    #: per speed: the SolverError message of a failed solve, "" where it converged
    failure_reasons: list | None = None
    #: the near-neutral threshold: a root is unstable only when its damping ratio is below -zeta_tol
    zeta_tol: float = 1e-4
    #: per speed: the converged strains of the equilibrium (None where it failed)
    states: list | None = None
    #: per speed: Newton iterations and load steps of the equilibrium solve (set by the caller
    #: that knows them, e.g. :func:`piezowing.studies.aeroelastic.flutter_search`; -1 unknown)
    newton_iterations: np.ndarray | None = None
    load_steps: np.ndarray | None = None
    #: per speed: where the solve started ("previous": the last good equilibrium of the sweep,
    #: "undeformed": the undeformed wing)
    starts: list | None = None
    #: Newton iterations of the refinement solves (root finding), -1 unknown
    refinement_iterations: int = -1

    @property
    def failed_speeds_m_s(self) -> list[float]:
        """The speeds whose equilibrium solve failed."""
        if self.failed is None:
            return []
        return [float(u) for u, f in zip(self.speeds_m_s, self.failed) if f]


#: eigenvalues with Re(lambda) <= NEUTRAL_REL |lambda| always count as stable: undamped stiff
#: modes (extension, element-level) sit on the imaginary axis up to linearization round-off. It is
#: the floor of the near-neutral threshold ``zeta_tol`` (a smaller ``zeta_tol`` acts as this).
NEUTRAL_REL = 1e-7

#: default near-neutral threshold of the flutter sweep: a root is unstable only when its damping
#: ratio -Re(lambda)/|lambda| is below -ZETA_TOL (Re(lambda) > ZETA_TOL |lambda|)
ZETA_TOL = 1e-4

#: growth rate (1/s) standing for "no root of that kind" in the root finding (any negative value
#: will do: only its sign is used once the bracket is known)
_NO_ROOT = -1.0


def growth(lam: np.ndarray, zeta_tol: float = 0.0) -> np.ndarray:
    """Real part less the near-neutral allowance ``max(zeta_tol, NEUTRAL_REL) |lambda|``: positive
    exactly when the damping ratio ``-Re(lambda)/|lambda|`` is below ``-max(zeta_tol, NEUTRAL_REL)``."""
    return lam.real - max(float(zeta_tol), NEUTRAL_REL) * np.abs(lam)


def _critical(sa_at, solve_eq, U, min_freq_hz, max_freq_hz=np.inf):
    sa = sa_at(U)
    x, v = solve_eq(sa)
    lam = eigenvalues(sa, x, v)
    w = np.abs(lam.imag)
    osc = lam[(w > 2 * np.pi * min_freq_hz) & (w <= 2 * np.pi * max_freq_hz)]
    real = lam[np.abs(lam.imag) <= 2 * np.pi * min_freq_hz]
    return osc, real, x


def _top(lam: np.ndarray, zeta_tol: float = 0.0) -> float:
    return float(growth(lam, zeta_tol).max()) if lam.size else -np.inf


class _Stopped(Exception):
    pass


def _refine(g, lo: float, hi: float, g_lo: float, g_hi: float, xtol: float, stop):
    """Root of ``g`` (``g_lo = g(lo) < 0 <= g(hi) = g_hi``, known from the grid) by Brent's method
    to ``xtol`` (m/s).

    Returns ``(root, lo, hi, error)``: ``lo``/``hi`` the tightest bracket evaluated (kept when a
    stop request or a failed solve ends the search: ``root`` is then None and ``error`` the
    SolverError or the string ``"stop"``).
    """
    br = [lo, hi]

    def f(U):
        if stop.requested:
            raise _Stopped
        val = g(U)
        if val >= 0:
            br[1] = min(br[1], U)
        else:
            br[0] = max(br[0], U)
        # brentq needs finite values; "no root of this kind" is stable
        return val if np.isfinite(val) else _NO_ROOT

    try:
        if not hi - lo > xtol:
            return 0.5 * (lo + hi), lo, hi, None
        # the end values are known from the grid: no solve again there
        ends = {lo: g_lo if np.isfinite(g_lo) else _NO_ROOT, hi: g_hi}

        def fe(U):
            return ends[U] if U in ends else f(U)

        root = brentq(fe, lo, hi, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=200)
    except _Stopped:
        return None, br[0], br[1], "stop"
    except SolverError as err:
        return None, br[0], br[1], err
    return float(root), br[0], br[1], None


def flutter_sweep(
    sa_at,
    solve_eq,
    speeds_m_s,
    min_freq_hz: float = 0.05,
    refine: bool = True,
    tol_m_s: float | None = None,
    max_freq_hz: float = 200.0,
    tol_rel: float = 1e-3,
    zeta_tol: float = ZETA_TOL,
) -> FlutterResult:
    """Eigenvalues over a speed sweep; flutter where an oscillatory root crosses Re = 0.

    ``sa_at(U)`` returns the system at speed U; ``solve_eq(sa)`` its equilibrium (x, v).
    Flutter: the largest growth rate of the oscillatory roots, ``max growth(lambda, zeta_tol)``,
    changes sign between two grid speeds; divergence: the largest growth rate of the
    non-oscillatory roots (``|Im| <= 2 pi min_freq_hz``) does. A root is unstable only when its
    damping ratio is below ``-zeta_tol`` (near-neutral threshold; at least ``NEUTRAL_REL``), so
    roots hovering at zero damping do not make the onset depend on the grid. Both crossings are
    refined by Brent's method (:func:`scipy.optimize.brentq`) on that growth rate between the
    bracketing grid speeds, to ``tol_rel`` of the speed (Brent's ``xtol`` is a quarter of it, for
    margin) (and ``tol_m_s`` in m/s when given, whichever is tighter). A divergence already
    present at the first speed is reported at that speed (``divergence_refined=False``).
    A failed equilibrium solve at a speed is recorded (``failed``, ``failure_reasons``; no
    eigenvalues there, ``max_real`` NaN) and the sweep goes on; crossings are looked for between
    consecutive speeds that converged. Only when every speed fails is the first SolverError
    raised. A stop request (Ctrl-C; :mod:`piezowing.interrupts`) ends the sweep with the speeds
    computed so far, ``complete=False`` and the reason in ``status`` (during the refinement, or a
    failed solve there: the tightest bracket found). Roots above ``max_freq_hz`` (the
    element-level extension and chordwise modes at kHz, outside the validity of strip theory and
    dominated by linearization round-off) are not considered.
    """
    if not (tol_rel > 0):
        raise ValueError(f"tol_rel must be positive, got {tol_rel!r}")
    if not (zeta_tol >= 0 and np.isfinite(zeta_tol)):
        raise ValueError(f"zeta_tol must be finite and >= 0, got {zeta_tol!r}")
    speeds = np.asarray(speeds_m_s, float)
    eigs = []
    states = []
    failed = np.zeros(speeds.size, bool)
    reasons = [""] * speeds.size
    first_err = None
    maxre = np.full(speeds.size, np.nan)
    divre = np.full(speeds.size, np.nan)
    status = "complete"
    signum = None
    n_done = 0
    with stop_requests() as stop:
        for k, U in enumerate(speeds):
            if stop.requested:
                status = f"{stop.reason} after {k} of {speeds.size} speeds"
                break
            try:
                osc, real, x = _critical(sa_at, solve_eq, U, min_freq_hz, max_freq_hz)
            except SolverError as err:
                # recorded; the next speed starts from the last good equilibrium (the solver's job)
                first_err = first_err or err
                failed[k] = True
                reasons[k] = str(err)
                eigs.append(np.zeros(0, complex))
                states.append(None)
                n_done = k + 1
                continue
            eigs.append(osc)
            states.append(np.array(x, float))
            maxre[k] = _top(osc, zeta_tol)
            divre[k] = _top(real, zeta_tol)
            n_done = k + 1
        signum = stop.signum
    if n_done == 0 and signum is not None:
        raise Interrupted(signum)
    speeds, maxre, divre = speeds[:n_done], maxre[:n_done], divre[:n_done]
    failed, reasons = failed[:n_done], reasons[:n_done]
    if n_done and failed.all():
        if signum is not None:
            raise Interrupted(signum)
        raise first_err
    gi = np.flatnonzero(~failed)  # the speeds that converged: crossings are looked for among them
    sg, mg, dg = speeds[gi], maxre[gi], divre[gi]
    cache: dict = {}  # speed -> (osc, real, x) of the refinement evaluations

    def crit(U):
        if U not in cache:
            cache[U] = _critical(sa_at, solve_eq, U, min_freq_hz, max_freq_hz)
        return cache[U]

    def xtol(lo):
        # a quarter of the tolerance: two results (other grids) then agree to tol_rel with margin
        t = 0.25 * tol_rel * max(lo, 1e-12)
        return t if tol_m_s is None else min(t, tol_m_s)

    # divergence
    div, div_refined = None, False
    jd = np.nonzero(dg > 0)[0]
    if jd.size:
        j = int(jd[0])
        div = float(sg[j])
        if j > 0 and refine:
            lo, hi = float(sg[j - 1]), float(sg[j])
            with stop_requests() as stop:
                root, lo, hi, err = _refine(
                    lambda U: _top(crit(U)[1], zeta_tol), lo, hi, dg[j - 1], dg[j], xtol(lo), stop
                )
                signum = signum or stop.signum
            if root is not None:
                div, div_refined = root, True
            else:
                div = hi
                if status == "complete":
                    what = stop.reason if err == "stop" else f"equilibrium solve failed: {err}"
                    status = (
                        f"{what} while refining the divergence speed; divergence bracketed between "
                        f"{lo:.6g} and {hi:.6g} m/s"
                    )
    # flutter
    fU = None
    ff = None
    fl_refined = False
    idx = np.nonzero((mg[:-1] < 0) & (mg[1:] >= 0))[0]
    if idx.size:
        i0 = int(idx[0])
        lo, hi = float(sg[i0]), float(sg[i0 + 1])
        hi_osc = eigs[gi[i0 + 1]]
        root, err = None, None
        if refine:
            with stop_requests() as stop:
                root, lo, hi, err = _refine(
                    lambda U: _top(crit(U)[0], zeta_tol), lo, hi, mg[i0], mg[i0 + 1], xtol(lo), stop
                )
                signum = signum or stop.signum
            if err is not None and status == "complete":
                what = stop.reason if err == "stop" else f"equilibrium solve failed: {err}"
                status = f"{what} while refining the flutter speed"
        if root is not None:
            fU, fl_refined = root, True
            # the critical root at the refined speed, or at the nearest evaluated unstable speed
            if root in cache:
                hi_osc = cache[root][0]
            elif hi in cache:
                hi_osc = cache[hi][0]
        else:
            fU = 0.5 * (lo + hi)
            if hi in cache:
                hi_osc = cache[hi][0]
        ff = float(np.abs(hi_osc[np.argmax(growth(hi_osc, zeta_tol))].imag) / (2 * np.pi))
        if status != "complete":
            status += f"; flutter bracketed between {lo:.6g} and {hi:.6g} m/s"
    complete = status == "complete"
    if failed.any():
        bad = ", ".join(f"{u:g}" for u in speeds[failed])
        status += (
            f"; equilibrium solve failed at {int(failed.sum())} of {n_done} speeds ({bad} m/s): "
            "no eigenvalues there, the sweep went on from the last good equilibrium"
        )
    return FlutterResult(
        speeds,
        eigs,
        maxre,
        fU,
        ff,
        div,
        complete,
        status,
        int(signum or 0),
        divergence_refined=div_refined,
        flutter_refined=fl_refined,
        tolerance_rel=tol_rel,
        failed=failed,
        failure_reasons=reasons,
        zeta_tol=float(zeta_tol),
        states=states,
    )


#: how roots are followed from one speed to the next (stored in the flutter dataset's attrs)
TRACKING = (
    "minimum distance in the complex plane: the roots with Im > 0 at each speed are assigned "
    "one-to-one (Hungarian assignment, scipy.optimize.linear_sum_assignment) to the modes' "
    "roots predicted by linear extrapolation from the two previous speeds (the previous root "
    "at the second speed); a root left over starts a new mode, a mode without a root is NaN "
    "at that speed and is matched again from its last root"
)


def track_modes(speeds_m_s, eigenvalues) -> np.ndarray:
    """Follow the oscillatory roots across the speeds: ``(n_speed, n_mode)`` complex array of the
    root (Im > 0) of each mode at each speed, NaN where a mode has no root; modes numbered by
    increasing frequency at the speed they first appear. See :data:`TRACKING`."""
    U = np.asarray(speeds_m_s, float)
    cols: list[list] = []  # per mode: list of (speed index, root)
    for k, lam in enumerate(eigenvalues):
        lam = np.asarray(lam, complex)
        up = lam[lam.imag > 0]
        up = up[np.argsort(up.imag)]
        if cols and up.size:
            pred = []
            for c in cols:
                (k1, l1) = c[-1]
                if len(c) >= 2 and c[-2][0] == k1 - 1 and k1 == k - 1:
                    (k0, l0) = c[-2]
                    d = U[k1] - U[k0]
                    l1 = l1 + (l1 - l0) * ((U[k] - U[k1]) / d if d != 0 else 0.0)
                pred.append(l1)
            pred = np.asarray(pred)
            cost = np.abs(pred[:, None] - up[None, :])
            ri, ci = linear_sum_assignment(cost)
            taken = set()
            for r, c in zip(ri, ci):
                cols[r].append((k, up[c]))
                taken.add(c)
            new = [up[c] for c in range(up.size) if c not in taken]
        else:
            new = list(up)
        for l in new:
            cols.append([(k, l)])
    out = np.full((U.size, len(cols)), np.nan + 1j * np.nan)
    for m, c in enumerate(cols):
        for k, l in c:
            out[k, m] = l
    if cols:  # number the modes by the speed they appear, then by frequency there
        first = [(c[0][0], c[0][1].imag) for c in cols]
        out = out[:, sorted(range(len(cols)), key=lambda m: first[m])]
    return out
