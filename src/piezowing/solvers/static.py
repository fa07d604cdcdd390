"""Static equilibrium: Newton's method with adaptive load stepping, checked for physical sense
and stability.

Unknowns are the element strains and the port voltages. At equilibrium no current flows, so a
port connected to a load network is discharged (v = 0), an open port keeps its charge
(``B . (eps - eps0) + C_p v = 0``) and a prescribed port holds its voltage. The tangent is analytic
(:class:`StaticProblem`: the elastic stiffness, the geometric stiffness of the loads and the
loads' own dependence on the configuration), formed in O(ne^2) by one compiled call with the
residual.

What the solver refuses to call converged:

* a non-finite load vector or residual (an absurd input: a load, mass or stiffness near the
  floating-point range);
* an element shortened to zero length or beyond (axial strain ``eps_x <= -1``): a Newton step
  that would cross it is shortened first (the iterate goes at most 90 % of the way to the
  limit); if the equilibrium itself lies beyond, the solve fails naming the element.

What it reports: the stability of the equilibrium, from the lowest eigenvalues ``lambda`` of the
symmetric part of the strain-block tangent (ports condensed as at equilibrium) relative to the
elastic stiffness, ``K phi = lambda K_el phi`` (:func:`stiffness_eigenvalues`). ``lambda`` is
dimensionless: 1 is the elastic stiffness alone, 0 neutral (buckling), negative unstable.

The load factor is continued so that the predicted change of shape per step stays moderate
(``max_rotation_step``, ``max_axial_step``), and a step whose equilibrium loses stability is
retried with smaller increments (a large step can land on an unstable branch, e.g. an S-curled
wing under a heavy weight); a loss of stability that persists is accepted and reported.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..kernels import static_system, workspace
from ..model.parameters import SystemArrays
from ..piezo.circuits import static_port_modes
from .common import SolverError, single_thread_blas

#: a negative stiffness eigenvalue (relative to the elastic stiffness) counts as unstable below
#: this: the central-difference tangent is accurate to ~1e-8 of the elastic stiffness
STABILITY_TOL = 1e-6
#: an iterate goes at most this fraction of the way to an axial strain of -1 (zero length)
_TO_BOUNDARY = 0.9


@dataclass(frozen=True)
class StaticSettings:
    """Static solver controls.

    ``rtol``: residual tolerance relative to the load scale. ``load_steps``: initial number of
    load increments (the first increment is further limited by ``max_rotation_step`` and
    ``max_axial_step``). ``max_halvings``: increment halvings after Newton failures.
    ``max_rotation_step`` (rad): largest predicted change, per load step, of the summed element
    rotations ``sum_e l_e |d kappa_e|`` (a bound on the tip rotation change).
    ``max_axial_step``: largest predicted change of an axial strain per load step.
    ``stability_retries``: halvings of an increment whose equilibrium is unstable, from a stable
    one, before the loss of stability is accepted (and reported).
    """

    rtol: float = 1e-10
    max_iter: int = 30
    load_steps: int = 1
    max_halvings: int = 12
    max_rotation_step: float = 0.5
    max_axial_step: float = 0.05
    stability_retries: int = 4
    #: ramp the aerodynamic loads with the load factor (the density scaled by it: the steady strip
    #: loads are proportional to it), unless the initial state is already unstable with the full
    #: aerodynamic loads (beyond a divergence speed, where a ramp would have to cross it)
    ramp_aerodynamics: bool = True

    def __post_init__(self):
        if not self.rtol > 0:
            raise ValueError("StaticSettings.rtol must be positive")
        if self.max_iter < 1 or self.load_steps < 1:
            raise ValueError("StaticSettings.max_iter and load_steps must be >= 1")
        if not (self.max_rotation_step > 0 and self.max_axial_step > 0):
            raise ValueError("StaticSettings.max_rotation_step and max_axial_step must be positive")
        if self.stability_retries < 0:
            raise ValueError("StaticSettings.stability_retries must be >= 0")


@dataclass
class StaticResult:
    x: np.ndarray  # full coordinate vector (strains, port flux placeholders, rl)
    v: np.ndarray  # rates: zero strain rate, port voltages
    iterations: int
    residual_norm: float
    load_steps: int
    history: list = field(default_factory=list)  # (load factor, Newton iterations, residual) per step
    #: no stiffness eigenvalue below -STABILITY_TOL (False also when not assessed: partial results)
    stable: bool = False
    #: lowest eigenvalue of K phi = lambda K_el phi (dimensionless; 1 = elastic stiffness alone)
    min_stiffness_eigenvalue: float = float("nan")
    #: number of stiffness eigenvalues below -STABILITY_TOL (unstable directions)
    n_unstable: int = 0
    note: str = ""  # why the equilibrium is unstable (empty when stable)


def at_load_factor(sa: SystemArrays, lf: float) -> SystemArrays:
    """The model with its aerodynamic loads scaled by ``lf`` (the air density times ``lf``; the
    steady strip loads are proportional to it). ``lf = 1`` returns ``sa`` itself."""
    if lf == 1.0 or sa.aero.strip_b.shape[0] == 0:
        return sa
    return sa._replace(aero=sa.aero._replace(rho=sa.aero.rho * float(lf)))


_NO_TANGENT = np.empty((0, 0))


class StaticProblem:
    """The equations of a static equilibrium of the model ``sa`` at time ``t``: unknowns ``y``, the
    strains then the port voltages; residual and tangent from one compiled call
    (:func:`piezowing.system.static_system_into`: analytic tangent, the geometric stiffness of the
    loads included). With ``ramp`` the steady aerodynamic loads are scaled by the load factor as
    the external loads are (:func:`at_load_factor`); otherwise they act in full."""

    __slots__ = ("sa", "t", "ramp", "modes", "m", "_ws")

    def __init__(self, sa: SystemArrays, t: float = 0.0, ramp: bool = False):
        self.sa = sa
        self.t = float(t)
        self.ramp = bool(ramp)
        self.modes = static_port_modes(sa.circuit)
        self.m = sa.layout.n_strain + sa.layout.n_port
        self._ws = workspace(sa)

    def evaluate(self, y: np.ndarray, lf: float, aero_scale: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Residual and tangent at ``y`` and load factor ``lf`` (new arrays); ``aero_scale``
        overrides the scale of the aerodynamic loads."""
        r = np.empty(self.m)
        K = np.empty((self.m, self.m))
        if aero_scale is None:
            aero_scale = lf if self.ramp else 1.0
        y = np.ascontiguousarray(y, dtype=float)
        static_system(y, self.t, float(lf), float(aero_scale), self.modes, self.sa, r, K, self._ws)
        return r, K

    def residual(self, y: np.ndarray, lf: float) -> np.ndarray:
        """The residual alone at ``y`` and load factor ``lf`` (a new array)."""
        r = np.empty(self.m)
        y = np.ascontiguousarray(y, dtype=float)
        static_system(y, self.t, float(lf), lf if self.ramp else 1.0, self.modes, self.sa, r, _NO_TANGENT, self._ws)
        return r


def elastic_scaling(sa: SystemArrays) -> np.ndarray:
    """``L^-1`` with ``L L^T = K_el``, the elastic stiffness ``blockdiag(l_e K_e)`` of the strains
    (per element; an element whose sectional stiffness is not positive definite is scaled by
    its diagonal)."""
    b = sa.beam
    ne = b.lengths.shape[0]
    Ke = b.lengths[:, None, None] * b.stiffness
    Ke = 0.5 * (Ke + np.swapaxes(Ke, 1, 2))
    try:
        inv_l = np.linalg.inv(np.linalg.cholesky(Ke))
    except np.linalg.LinAlgError:
        inv_l = np.empty_like(Ke)
        for e in range(ne):
            try:
                inv_l[e] = np.linalg.inv(np.linalg.cholesky(Ke[e]))
            except np.linalg.LinAlgError:
                inv_l[e] = np.diag(1.0 / np.sqrt(np.maximum(np.abs(np.diag(Ke[e])), 1e-300)))
    S = np.zeros((4 * ne, 4 * ne))
    for e in range(ne):
        S[4 * e : 4 * e + 4, 4 * e : 4 * e + 4] = inv_l[e]
    return S


def stiffness_eigenvalues(K_strain: np.ndarray, sa: SystemArrays, scaling: np.ndarray | None = None) -> np.ndarray:
    """Eigenvalues of ``K phi = lambda K_el phi`` sorted by real part, ``K`` the strain-block
    stiffness ``K_strain`` (N m per unit strain and N m^2 per 1/m: the tangent of the residual's
    strain rows, ports condensed) and ``K_el`` the elastic stiffness ``blockdiag(l_e K_e)``.

    Relative to ``K_el`` (positive definite, block diagonal) the eigenvalues are dimensionless and
    well scaled: 1 for the elastic stiffness alone, 0 at neutral stability. For conservative loads
    (dead loads, gravity) ``K`` is symmetric (the Hessian of the potential energy; it is
    symmetrized here when its asymmetry is at differencing level) and, by Sylvester's law of
    inertia, has as many negative eigenvalues as these. With follower or aerodynamic loads ``K`` is
    not symmetric: an eigenvalue with a negative real part is a static instability (divergence);
    flutter needs the dynamic eigenproblem (:mod:`piezowing.solvers.stability`).
    """
    S = elastic_scaling(sa) if scaling is None else scaling
    A = S @ K_strain @ S.T
    asym = np.abs(A - A.T).max() if A.size else 0.0
    if asym <= 1e-6 * max(np.abs(A).max() if A.size else 0.0, 1e-300):
        return np.linalg.eigvalsh(0.5 * (A + A.T))
    lam = np.linalg.eigvals(A)
    return lam[np.argsort(lam.real)]


def elastic_stiffness(sa: SystemArrays) -> np.ndarray:
    """``K_el = blockdiag(l_e K_e)``, the elastic stiffness of the strains (symmetrized)."""
    b = sa.beam
    ne = b.lengths.shape[0]
    K = np.zeros((4 * ne, 4 * ne))
    for e in range(ne):
        Ke = b.lengths[e] * b.stiffness[e]
        K[4 * e : 4 * e + 4, 4 * e : 4 * e + 4] = 0.5 * (Ke + Ke.T)
    return K


def is_stable(K_strain: np.ndarray, sa: SystemArrays, K_el: np.ndarray, scaling: np.ndarray | None = None) -> bool:
    """Whether no eigenvalue of ``K phi = lambda K_el phi`` (:func:`stiffness_eigenvalues`) lies
    below ``-STABILITY_TOL``. A symmetric ``K`` (conservative loads) is tested by a Cholesky
    factorization of ``K + STABILITY_TOL K_el``, which exists exactly when that holds (a fraction
    of the eigenvalues' cost); otherwise the eigenvalues decide."""
    scale = np.abs(K_strain).max() if K_strain.size else 0.0
    if K_strain.size == 0:
        return True
    if np.abs(K_strain - K_strain.T).max() <= 1e-6 * max(scale, 1e-300):
        try:
            np.linalg.cholesky(0.5 * (K_strain + K_strain.T) + STABILITY_TOL * K_el)
            return True
        except np.linalg.LinAlgError:
            return False
    return bool(stiffness_eigenvalues(K_strain, sa, scaling)[0].real >= -STABILITY_TOL)


def instability_note(n_unstable: int, what: str = "equilibrium") -> str:
    """The explanation that goes with ``n_unstable`` negative stiffness eigenvalues."""
    if n_unstable <= 0:
        return ""
    return (
        f"unstable {what}: {n_unstable} negative stiffness eigenvalue{'s' if n_unstable > 1 else ''} "
        f"(the tangent is not positive definite: beyond buckling, divergence or a snap-through; "
        f"a neighbouring stable equilibrium may exist)"
    )


def _condensed(K, ns):
    """Strain-block stiffness with the port unknowns condensed (Schur complement)."""
    if K.shape[0] == ns:
        return K[:ns, :ns]
    Kpp = K[ns:, ns:]
    try:
        return K[:ns, :ns] - K[:ns, ns:] @ np.linalg.solve(Kpp, K[ns:, :ns])
    except np.linalg.LinAlgError:
        return K[:ns, :ns]


def _axial_violation(y, ns):
    """(element, axial strain) of the most shortened element with eps_x <= -1, or None."""
    ex = y[0:ns:4]
    e = int(np.argmin(ex))
    return (e, float(ex[e])) if ex[e] <= -1.0 else None


def _axial_message(e, ex, ne, where):
    return (
        f"static solve failed: element {e + 1} of {ne} (index {e}) is shortened to zero length or "
        f"beyond {where}: axial strain eps_x = {ex:.6g} <= -1 is not a physical state "
        f"(compressive load beyond what the section can carry: check the loads and the "
        f"extensional stiffness K11)"
    )


def _to_boundary(y, dy, ns):
    """Largest step fraction in (0, 1] that keeps every eps_x above -1 (at most
    ``_TO_BOUNDARY`` of the way), or 1 when the current iterate itself is beyond."""
    ex, dex = y[0:ns:4], dy[0:ns:4]
    if np.any(ex <= -1.0):
        return 1.0, None
    new = ex + dex
    bad = new <= -1.0 + (1.0 - _TO_BOUNDARY) * (1.0 + ex)
    if not np.any(bad):
        return 1.0, None
    frac = _TO_BOUNDARY * (1.0 + ex[bad]) / (-dex[bad])
    k = int(np.argmin(frac))
    elem = int(np.flatnonzero(bad)[k])
    return float(frac[k]), (elem, float(new[elem]))


def _step_size(dy, sa, settings):
    """Predicted change of shape of a strain update relative to the per-step limits."""
    ns = 4 * sa.beam.lengths.shape[0]
    d = dy[:ns].reshape(-1, 4)
    rot = float(np.sum(sa.beam.lengths * np.sqrt(np.sum(d[:, 1:] ** 2, axis=1))))
    ax = float(np.max(np.abs(d[:, 0]))) if d.shape[0] else 0.0
    return max(rot / settings.max_rotation_step, ax / settings.max_axial_step)


def solve_static(
    sa: SystemArrays, settings: StaticSettings = StaticSettings(), t: float = 0.0, y0: np.ndarray | None = None
) -> StaticResult:
    """Solve the static equilibrium at time ``t`` (time signals evaluated at ``t``).

    Raises :class:`SolverError` when Newton does not converge, when the load vector or the
    residual is not finite, or when an element would be shortened to zero length or beyond.
    The result says whether the equilibrium is stable (``stable``, ``min_stiffness_eigenvalue``,
    ``n_unstable``, ``note``).
    """
    lay = sa.layout
    ns, npo, n = lay.n_strain, lay.n_port, lay.n
    ne = ns // 4
    m = ns + npo
    problem = StaticProblem(sa, t)
    y = np.zeros(m) if y0 is None else np.asarray(y0, float).copy()
    if y0 is None:
        y[:ns] = sa.beam.eps0
    scaling = elastic_scaling(sa)
    K_el = elastic_stiffness(sa)
    ramp = False
    if settings.ramp_aerodynamics and sa.aero.strip_b.shape[0] and sa.aero.rho * sa.aero.U > 0:
        # ramp the aerodynamic loads unless the initial state is unstable under them in full
        with np.errstate(over="ignore", invalid="ignore"):
            K0 = problem.evaluate(y, 1.0)[1]
        ramp = bool(
            np.all(np.isfinite(K0)) and stiffness_eigenvalues(_condensed(K0, ns), sa, scaling)[0].real >= -STABILITY_TOL
        )
    problem.ramp = ramp
    # reference scale of the residual: the load vector at full load on the initial state
    with np.errstate(over="ignore", invalid="ignore"):
        r0 = problem.residual(y, 0.0)
        r1 = problem.residual(y, 1.0)
        r_ref = max(float(np.linalg.norm(r1 - r0)), float(np.linalg.norm(r1)))
    if not np.isfinite(r_ref):
        bad = int(np.count_nonzero(~np.isfinite(np.r_[r0, r1])))
        raise SolverError(
            f"static solve failed: the load vector on the initial state is not finite (norm {r_ref}, "
            f"{bad} non-finite residual entries): a load, mass or stiffness of the case is beyond the "
            f"floating-point range"
        )
    r_ref = max(r_ref, 1e-12)
    lf = 0.0
    dlf = 1.0 / settings.load_steps
    total_iter = halvings = stab_halvings = steps = 0
    history = []
    prev_stable = True  # the unloaded initial state
    K_accepted = r_accepted = None  # the last accepted state's condensed tangent and residual
    reason = ""

    def partial(res):
        return StaticResult(_x_of(y, n, ns), _v_of(y, n, ns, npo), total_iter, res, steps, history)

    with single_thread_blas(), np.errstate(over="ignore", invalid="ignore"):
        while lf < 1.0 - 1e-14:
            target = min(1.0, lf + dlf)
            y_try = y.copy()
            ok = False
            res = np.inf
            reason = ""
            K = None
            clipped = 0  # consecutive Newton steps shortened at the zero-length limit
            for it in range(settings.max_iter):
                # the residual and the tangent at the iterate: at convergence the tangent is the
                # equilibrium's own, whose eigenvalues say whether it is stable
                r, K = problem.evaluate(y_try, target)
                res = float(np.linalg.norm(r))
                if not np.isfinite(res):
                    reason = "the residual is not finite"
                    break
                if res <= settings.rtol * r_ref:
                    ok = True
                    break
                try:
                    dy = np.linalg.solve(K, -r)
                except np.linalg.LinAlgError:
                    reason = "singular tangent"
                    break
                if it == 0 and target - lf > 1e-6:
                    # limit the increment so that the predicted change of shape stays moderate (a
                    # large step can jump to another, unstable, branch); kept only if the
                    # prediction is due to the load increment (not to a start off equilibrium)
                    size = _step_size(dy, sa, settings)
                    if size > 1.0:
                        t2 = lf + (target - lf) / (1.1 * size)
                        r2 = problem.residual(y_try, t2)
                        dy2 = np.linalg.solve(K, -r2)
                        if _step_size(dy2, sa, settings) <= 1.0:
                            target, r, dy, dlf = t2, r2, dy2, t2 - lf
                # shorten a step that would shorten an element to zero length or beyond
                frac, hit = _to_boundary(y_try, dy, ns)
                y_try = y_try + frac * dy
                total_iter += 1
                clipped = clipped + 1 if hit is not None else 0
                if hit is not None:
                    reason = _axial_message(hit[0], hit[1], ne, f"by a Newton step at load factor {target:.4g}")
                    if clipped >= 4:
                        break  # the equilibrium lies beyond the limit: fail this increment early
                if not np.all(np.isfinite(y_try)):
                    reason = "the Newton update is not finite"
                    break
            if ok:
                viol = _axial_violation(y_try, ns)
                if viol is not None:
                    raise SolverError(
                        _axial_message(viol[0], viol[1], ne, f"at the equilibrium at load factor {target:.4g}"),
                        partial=partial(res),
                    )
                Kc = _condensed(K, ns)
                stable_try = is_stable(Kc, sa, K_el, scaling)
                if not stable_try and steps == 0 and prev_stable:
                    # is the initial state itself stable (at zero load)? If not (e.g. beyond an
                    # aerodynamic divergence speed), smaller increments cannot help
                    prev_stable = is_stable(_condensed(problem.evaluate(y, lf)[1], ns), sa, K_el, scaling)
                if not stable_try and prev_stable and stab_halvings < settings.stability_retries and target - lf > 1e-6:
                    # this equilibrium is unstable, the previous one was not: retry smaller
                    stab_halvings += 1
                    dlf = 0.5 * (target - lf)
                    continue
                prev_stable = stable_try
                y = y_try
                lf = target
                steps += 1
                history.append((lf, it, res))
                K_accepted, r_accepted = Kc, r
                dlf = min(dlf * 1.5, 1.0)
            else:
                halvings += 1
                dlf *= 0.5
                if halvings > settings.max_halvings:
                    if reason.startswith("static solve failed: element"):
                        raise SolverError(reason + f" (after {halvings} load-step halvings)", partial=partial(res))
                    raise SolverError(
                        f"static solve failed: Newton did not converge at load factor {target:.4g} "
                        f"(last converged {lf:.4g}; residual {res:.3e}, reference {r_ref:.3e}"
                        f"{'; ' + reason if reason else ''}) after {halvings} load-step halvings"
                        f"{_aero_note(sa, ramp)}",
                        partial=partial(res),
                    )
        # the final state's residual and stiffness eigenvalues: those of the last step's
        # converged iterate (the equilibrium itself)
        r = r_accepted
        lam = stiffness_eigenvalues(K_accepted, sa, scaling)
    n_unstable = int(np.count_nonzero(lam.real < -STABILITY_TOL))
    return StaticResult(
        _x_of(y, n, ns),
        _v_of(y, n, ns, npo),
        total_iter,
        float(np.linalg.norm(r)),
        steps,
        history,
        stable=n_unstable == 0,
        min_stiffness_eigenvalue=float(lam[0].real),
        n_unstable=n_unstable,
        note=instability_note(n_unstable),
    )


def _aero_note(sa, ramp):
    if sa.aero.strip_b.shape[0] == 0 or sa.aero.rho * sa.aero.U == 0:
        return ""
    if ramp:
        return " (the aerodynamic loads ramped with the load factor)"
    return (
        " (the aerodynamic loads at full strength at every load factor: the initial state is unstable under "
        "them, beyond a divergence speed)"
    )


def _x_of(y, n, ns):
    x = np.zeros(n)
    x[:ns] = y[:ns]
    return x


def _v_of(y, n, ns, npo):
    v = np.zeros(n)
    v[ns : ns + npo] = y[ns:]
    return v
