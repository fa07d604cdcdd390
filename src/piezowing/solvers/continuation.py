"""Static equilibria traced in a parameter: predictor-corrector continuation (issue 28).

The parameter is the flight speed, the air density, the root angle of attack or the load factor
(which scales gravity, the applied loads and the aerodynamic loads together, as in the static
solver's load stepping). From a converged equilibrium the tangent of the equilibrium path
``r(y, p) = 0`` predicts the next point; a Newton corrector brings it back to the path, either at
the predicted parameter (``natural``) or on the hyperplane normal to the tangent through the
prediction (``arclength``: pseudo-arc-length, Keller 1977), which passes turning points (folds)
in the parameter. Step control: the step halves after a failed corrector and grows 1.5x after an
easy one (at most ``easy_iterations`` Newton iterations); the predicted change of shape is limited
as in the static solver. When the step falls below ``min_step`` the trace stops with a message
naming the parameter value of the last equilibrium, and the points computed are kept.

Each point carries its stability (:func:`~piezowing.solvers.static.stiffness_eigenvalues`). A
fold is where the tangent's parameter component ``dp/ds`` changes sign; a stability change is
where the lowest stiffness eigenvalue does (a divergence or a bifurcation on the path). Both are
reported with the parameter value interpolated between the points that bracket them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..model.parameters import SystemArrays, with_flight_condition
from .common import SolverError, single_thread_blas
from .static import (
    STABILITY_TOL,
    StaticProblem,
    StaticSettings,
    _condensed,
    _step_size,
    elastic_scaling,
    solve_static,
    stiffness_eigenvalues,
)

PARAMETERS = ("speed_m_s", "density_kg_m3", "root_aoa_deg", "load_factor")
UNITS = {"speed_m_s": "m/s", "density_kg_m3": "kg/m^3", "root_aoa_deg": "deg", "load_factor": "1"}


def model_at(sa: SystemArrays, parameter: str, value: float) -> tuple[SystemArrays, float, bool]:
    """The model at a parameter value: ``(arrays, load factor, aerodynamic loads ramped with it)``."""
    if parameter == "speed_m_s":
        return with_flight_condition(sa, speed_m_s=max(float(value), 0.0)), 1.0, False
    if parameter == "density_kg_m3":
        return with_flight_condition(sa, density_kg_m3=max(float(value), 1e-300)), 1.0, False
    if parameter == "root_aoa_deg":
        return sa._replace(aero=sa.aero._replace(alpha=math.radians(float(value)))), 1.0, False
    if parameter == "load_factor":
        return sa, float(value), True
    raise ValueError(f"unknown continuation parameter {parameter!r}; one of {', '.join(PARAMETERS)}")


@dataclass(frozen=True)
class ContinuationSettings:
    """Controls of :func:`continue_equilibria` (steps in the parameter's units)."""

    initial_step: float
    min_step: float | None = None  # default initial_step / 1024
    max_step: float | None = None  # default 10 initial_step
    max_points: int = 500
    method: str = "arclength"
    rtol: float = 1e-10
    max_iter: int = 15
    easy_iterations: int = 4
    max_rotation_step: float = 0.5
    max_axial_step: float = 0.05


@dataclass
class ContinuationResult:
    parameter_name: str
    parameter: list = field(default_factory=list)
    states: list = field(default_factory=list)  # y = (strains, port voltages) per point
    stable: list = field(default_factory=list)
    min_stiffness_eigenvalue: list = field(default_factory=list)
    n_unstable: list = field(default_factory=list)
    dp_ds: list = field(default_factory=list)  # the tangent's parameter component (unit tangent, p scaled by the range)
    iterations: list = field(default_factory=list)
    folds: list = field(default_factory=list)  # parameter values of turning points
    stability_changes: list = field(default_factory=list)  # (parameter value, "lost" / "regained")
    complete: bool = False
    status: str = ""


def continue_equilibria(
    sa: SystemArrays,
    parameter: str,
    start: float,
    stop: float,
    settings: ContinuationSettings,
    t: float = 0.0,
    progress=None,
) -> ContinuationResult:
    """Trace the static equilibria of ``sa`` in ``parameter`` from ``start`` to ``stop``.

    The first point is the static equilibrium at ``start`` (the static solver with its load
    stepping); a failure there raises :class:`SolverError`. Later failures end the trace with
    ``complete = False`` and the reason in ``status``.
    """
    if parameter not in PARAMETERS:
        raise ValueError(f"unknown continuation parameter {parameter!r}; one of {', '.join(PARAMETERS)}")
    if parameter != "load_factor" and sa.aero.strip_b.shape[0] == 0:
        raise ValueError(f"continuation in {parameter} needs aerodynamics")
    lay = sa.layout
    ns, npo, n = lay.n_strain, lay.n_port, lay.n
    P = abs(stop - start)
    static_settings = StaticSettings(
        max_rotation_step=settings.max_rotation_step, max_axial_step=settings.max_axial_step
    )
    scaling = elastic_scaling(sa)
    out = ContinuationResult(parameter)

    problems: dict = {}  # the equations at the last parameter values (one model each)

    def problem(p):
        if p not in problems:
            s2, lf, ramp = model_at(sa, parameter, p)
            if len(problems) > 4:
                problems.clear()
            problems[p] = (StaticProblem(s2, t, ramp), lf)
        return problems[p]

    def res(y, p):
        prob, lf = problem(p)
        return prob.residual(y, lf)

    def jac(y, p):
        prob, lf = problem(p)
        return prob.evaluate(y, lf)[1]

    def dr_dp(y, p):
        h = 1e-6 * max(abs(p), P)
        lo = p - h
        if parameter in ("speed_m_s", "load_factor") and lo < 0 or parameter == "density_kg_m3" and lo <= 0:
            return (res(y, p + h) - res(y, p)) / h
        return (res(y, p + h) - res(y, lo)) / (2 * h)

    with single_thread_blas(), np.errstate(over="ignore", invalid="ignore"):
        # the first point
        if parameter == "load_factor":
            y = np.zeros(ns + npo)
            y[:ns] = sa.beam.eps0
            if start != 0.0:
                ld = sa.loads
                f = float(start)
                scaled = sa._replace(
                    loads=ld._replace(gravity=ld.gravity * f, pl_vec=ld.pl_vec * f, dl_vec=ld.dl_vec * f),
                    aero=sa.aero._replace(rho=sa.aero.rho * f),
                )
                st = solve_static(scaled, static_settings, t)
                y = np.r_[st.x[:ns], st.v[lay.port]]
        else:
            st = solve_static(model_at(sa, parameter, start)[0], static_settings, t)
            y = np.r_[st.x[:ns], st.v[lay.port]]
        p = float(start)
        r_ref = max(
            float(np.linalg.norm(res(y, p) - res(y, start + 0.5 * (stop - start)))),
            float(np.linalg.norm(res(np.r_[sa.beam.eps0, np.zeros(npo)], p))),
            1e-12,
        )
        return trace(
            res,
            jac,
            dr_dp,
            y,
            p,
            stop,
            settings,
            settings.rtol * r_ref,
            out,
            stability=lambda K: stiffness_eigenvalues(_condensed(K, ns), sa, scaling),
            shape_size=lambda dy: _step_size(dy, sa, static_settings),
            admissible=lambda y: bool((y[:ns][0::4] > -1.0).all()),
            progress=progress,
        )


def trace(
    res,
    jac,
    dr_dp,
    y,
    p,
    stop,
    settings: ContinuationSettings,
    tol,
    out: ContinuationResult,
    stability,
    shape_size=lambda dy: 0.0,
    admissible=lambda y: True,
    progress=None,
) -> ContinuationResult:
    """The predictor-corrector loop on ``res(y, p) = 0`` (``jac`` its tangent in ``y``, ``dr_dp``
    its parameter derivative) from the equilibrium ``(y, p)`` towards ``stop``; ``stability(K)``
    the stiffness eigenvalues sorted by real part, ``shape_size(dy)`` the predicted change of shape
    relative to its limit (> 1: too large), ``admissible(y)`` whether a state is physical."""
    parameter = out.parameter_name
    start = p
    P = abs(stop - start)
    direction = 1.0 if stop > start else -1.0
    ds = settings.initial_step / P  # steps in the scaled parameter p / P
    ds_min = (settings.min_step if settings.min_step is not None else settings.initial_step / 1024) / P
    ds_max = (settings.max_step if settings.max_step is not None else 10 * settings.initial_step) / P
    with np.errstate(over="ignore", invalid="ignore"):
        y, p, it, K = _correct_natural(res, jac, y, p, tol, settings.max_iter)
        if y is None:
            raise SolverError(f"continuation: no equilibrium at the start, {parameter} = {start:g}")
        tang = None
        while True:
            # tangent at the converged point; its stability
            rp = dr_dp(y, p) * P  # the derivative in the scaled parameter p / P
            if tang is None:
                try:
                    ty = np.linalg.solve(K, -rp)
                except np.linalg.LinAlgError:
                    ty = np.linalg.lstsq(K, -rp, rcond=None)[0]
                w = np.r_[ty, direction]  # (dy, d(p/P)) along the path, towards stop
            else:
                # [K r_q; t_prev] w = [0; 1]: regular through a fold, oriented along the previous tangent
                m = y.shape[0]
                A = np.zeros((m + 1, m + 1))
                A[:m, :m] = K
                A[:m, m] = rp
                A[m] = tang
                try:
                    w = np.linalg.solve(A, np.r_[np.zeros(m), 1.0])
                except np.linalg.LinAlgError:
                    w = tang.copy()
            w = w / np.linalg.norm(w)
            if not np.all(np.isfinite(w)):  # a singular tangent at a fold: keep the previous direction
                w = tang.copy()
            lam = stability(K)
            _record(out, p, y, lam, w[-1] * direction, it)
            if progress is not None:
                progress(p)
            tang = w
            if (p - stop) * direction >= -1e-12 * P:
                out.complete = True
                out.status = f"reached {parameter} = {p:g}"
                break
            if len(out.parameter) >= settings.max_points:
                out.status = (
                    f"continuation stopped at {parameter} = {p:g}: max_points = {settings.max_points} "
                    f"points before reaching {stop:g}"
                )
                break
            # predictor-corrector with step control
            while True:
                size = shape_size(ds * w[:-1])
                h = ds / size if size > 1.0 else ds
                p_pred = p + h * w[-1] * P
                y_pred = y + h * w[:-1]
                last = False
                if (p_pred - stop) * direction > 0 and w[-1] * direction > 0:
                    # the step passes the end of the range: land on it
                    frac = (stop - p) / (p_pred - p)
                    y_pred, p_pred, last = y + frac * h * w[:-1], float(stop), True
                if settings.method == "natural" or last:
                    yn, pn, itn, Kn = _correct_natural(res, jac, y_pred, p_pred, tol, settings.max_iter)
                else:
                    yn, pn, itn, Kn = _correct_arclength(res, jac, dr_dp, y_pred, p_pred, w, P, tol, settings.max_iter)
                if yn is not None and admissible(yn):
                    break
                ds *= 0.5
                if ds < ds_min:
                    out.status = (
                        f"continuation stopped at {parameter} = {p:g} (the last equilibrium): the "
                        f"corrector did not converge towards {p_pred:g} with the step halved to "
                        f"{ds * P:.3g} (min_step {ds_min * P:.3g})"
                    )
                    return _events(out)
            if itn <= settings.easy_iterations:
                ds = min(1.5 * ds, ds_max)
            y, p, K, it = yn, pn, Kn, itn
    return _events(out)


def _record(out, p, y, lam, dpds, it):
    lam_min = float(lam[0].real)
    nu = int(np.count_nonzero(lam.real < -STABILITY_TOL))
    out.parameter.append(float(p))
    out.states.append(y.copy())
    out.stable.append(nu == 0)
    out.min_stiffness_eigenvalue.append(lam_min)
    out.n_unstable.append(nu)
    out.dp_ds.append(float(dpds))
    out.iterations.append(int(it))


def _hermite(p0, p1, m0, m1, h):
    """The cubic Hermite p(t), t in [0, 1], with slopes m0, m1 per unit arc length over ``h``."""

    def f(t):
        return (
            (2 * t**3 - 3 * t**2 + 1) * p0
            + (t**3 - 2 * t**2 + t) * h * m0
            + (-2 * t**3 + 3 * t**2) * p1
            + (t**3 - t**2) * h * m1
        )

    return f


def _events(out: ContinuationResult) -> ContinuationResult:
    """Folds (sign changes of dp/ds) and stability changes (of the lowest stiffness eigenvalue),
    located on the cubic Hermite interpolant of p along the arc length between the two points
    that bracket them (the tangents give its end slopes)."""
    p = np.asarray(out.parameter)
    if p.shape[0] < 2:
        return out
    P = max(abs(p[-1] - p[0]), float(np.ptp(p)), 1e-300)
    direction = 1.0 if p[-1] >= p[0] else -1.0
    g = np.asarray(out.dp_ds)
    lam = np.asarray(out.min_stiffness_eigenvalue)
    for i in range(len(p) - 1):
        h = float(np.sqrt(np.sum((out.states[i + 1] - out.states[i]) ** 2) + ((p[i + 1] - p[i]) / P) ** 2))
        m0, m1 = g[i] * direction * P, g[i + 1] * direction * P
        f = _hermite(p[i], p[i + 1], m0, m1, h)
        if g[i] * g[i + 1] < 0:
            # p'(t) = 0: a quadratic in t
            c2 = 6 * p[i] + 3 * h * m0 - 6 * p[i + 1] + 3 * h * m1
            c1 = -6 * p[i] - 4 * h * m0 + 6 * p[i + 1] - 2 * h * m1
            c0 = h * m0
            roots = [r.real for r in np.roots([c2, c1, c0]) if abs(r.imag) < 1e-12 and 0 <= r.real <= 1]
            out.folds.append(float(f(roots[0])) if roots else float(p[i] if abs(g[i]) < abs(g[i + 1]) else p[i + 1]))
        a, b = lam[i] + STABILITY_TOL, lam[i + 1] + STABILITY_TOL
        if a * b < 0:
            out.stability_changes.append((float(f(a / (a - b))), "lost" if b < 0 else "regained"))
    return out


def _newton_ok(r, tol):
    nr = float(np.linalg.norm(r))
    return np.isfinite(nr) and nr <= tol, nr


def _correct_natural(res, jac, y, p, tol, max_iter):
    """Newton at a fixed parameter: (y, p, iterations, tangent at the last iterate) or Nones."""
    y = y.copy()
    K = None
    for it in range(max_iter + 1):
        r = res(y, p)
        ok, nr = _newton_ok(r, tol)
        if ok and K is not None:
            return y, p, it, K
        K = jac(y, p)
        if ok:
            return y, p, it, K
        if not np.isfinite(nr):
            break
        try:
            dy = np.linalg.solve(K, -r)
        except np.linalg.LinAlgError:
            break
        y = y + dy
        if not np.all(np.isfinite(y)):
            break
    return None, None, None, None


def _correct_arclength(res, jac, dr_dp, y_pred, p_pred, w, P, tol, max_iter):
    """Newton on the path and the hyperplane ``w . ((y, p/P) - prediction) = 0``."""
    y, p = y_pred.copy(), float(p_pred)
    m = y.shape[0]
    K = None
    for it in range(max_iter + 1):
        r = res(y, p)
        g = float(np.dot(w[:-1], y - y_pred) + w[-1] * (p - p_pred) / P)
        ok, nr = _newton_ok(r, tol)
        K = jac(y, p)
        if ok and abs(g) <= 1e-10:
            return y, p, it, K
        if not np.isfinite(nr):
            break
        A = np.zeros((m + 1, m + 1))
        A[:m, :m] = K
        A[:m, m] = dr_dp(y, p)
        A[m, :m] = w[:-1]
        A[m, m] = w[-1] / P
        try:
            d = np.linalg.solve(A, -np.r_[r, g])
        except np.linalg.LinAlgError:
            break
        y = y + d[:m]
        p = p + d[m]
        if not (np.all(np.isfinite(y)) and np.isfinite(p)):
            break
    return None, None, None, None
