"""Static equilibrium: Newton's method with adaptive load stepping.

Unknowns are the element strains and the port voltages. At equilibrium no current flows, so a
port connected to a load network is discharged (v = 0), an open port keeps its charge
(``B . (eps - eps0) + C_p v = 0``) and a prescribed port holds its voltage. The tangent is the
central-difference derivative of the O(ne) residual (it contains the geometric stiffness of
dead and follower loads).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..kernels import residual
from ..model.parameters import SystemArrays
from ..piezo.circuits import PORT_PRESCRIBED
from .common import SolverError, block_scales, single_thread_blas


@dataclass(frozen=True)
class StaticSettings:
    """Static solver controls: residual tolerance relative to the load scale, iterations, steps."""

    rtol: float = 1e-10
    max_iter: int = 30
    load_steps: int = 1
    max_halvings: int = 12

    def __post_init__(self):
        if not self.rtol > 0:
            raise ValueError("StaticSettings.rtol must be positive")
        if self.max_iter < 1 or self.load_steps < 1:
            raise ValueError("StaticSettings.max_iter and load_steps must be >= 1")


@dataclass
class StaticResult:
    x: np.ndarray  # full coordinate vector (strains, port flux placeholders, rl)
    v: np.ndarray  # rates: zero strain rate, port voltages
    iterations: int
    residual_norm: float
    load_steps: int
    history: list = field(default_factory=list)


def _static_residual(y, lf, t, sa, open_mask, prescribed_mask, ns, npo, n):
    x = np.zeros(n)
    v = np.zeros(n)
    x[:ns] = y[:ns]
    v[ns : ns + npo] = y[ns:]
    r_full = residual(x, v, np.zeros(n), t, lf, sa)
    r = np.empty(ns + npo)
    r[:ns] = r_full[:ns]
    for p in range(npo):
        vp = y[ns + p]
        if prescribed_mask[p]:
            r[ns + p] = r_full[ns + p]
        elif open_mask[p]:
            r[ns + p] = sa.circuit.port_B[p] @ (y[:ns] - sa.beam.eps0) + sa.circuit.port_Cp[p] * vp
        else:
            r[ns + p] = sa.circuit.port_Cp[p] * vp
    return r


def solve_static(sa: SystemArrays, settings: StaticSettings = StaticSettings(), t: float = 0.0,
                 y0: np.ndarray | None = None) -> StaticResult:
    """Solve the static equilibrium at time ``t`` (time signals evaluated at ``t``)."""
    lay = sa.layout
    ns, npo, nrl, n = lay.n_strain, lay.n_port, lay.n_rl, lay.n
    open_mask = np.array(
        [sa.circuit.port_kind[p] != PORT_PRESCRIBED and not np.any(sa.circuit.port_G[p] != 0) and sa.circuit.port_rl[p] < 0
         for p in range(npo)], dtype=bool)
    prescribed_mask = np.array([sa.circuit.port_kind[p] == PORT_PRESCRIBED for p in range(npo)], dtype=bool)
    m = ns + npo
    y = np.zeros(m) if y0 is None else np.asarray(y0, float).copy()
    if y0 is None:
        y[:ns] = sa.beam.eps0
    xs = np.concatenate([block_scales(sa)[:ns], np.ones(npo)])
    args = (t, sa, open_mask, prescribed_mask, ns, npo, n)
    # reference scale of the residual: the load vector at full load on the initial state
    r_ref = np.linalg.norm(_static_residual(y, 1.0, *args) - _static_residual(y, 0.0, *args))
    r_ref = max(r_ref, np.linalg.norm(_static_residual(y, 1.0, *args)), 1e-12)
    lf = 0.0
    dlf = 1.0 / settings.load_steps
    total_iter = 0
    halvings = 0
    steps = 0
    history = []
    with single_thread_blas():
        while lf < 1.0 - 1e-14:
            target = min(1.0, lf + dlf)
            y_try = y.copy()
            ok = False
            res = np.inf
            for it in range(settings.max_iter):
                r = _static_residual(y_try, target, *args)
                res = np.linalg.norm(r)
                if res <= settings.rtol * r_ref:
                    ok = True
                    break
                K = np.empty((m, m))
                for j in range(m):
                    hstep = 1e-6 * max(abs(y_try[j]), xs[j])
                    yp = y_try.copy()
                    ym = y_try.copy()
                    yp[j] += hstep
                    ym[j] -= hstep
                    K[:, j] = (_static_residual(yp, target, *args) - _static_residual(ym, target, *args)) / (2 * hstep)
                try:
                    dy = np.linalg.solve(K, -r)
                except np.linalg.LinAlgError:
                    break
                # limit the strain update to keep Newton inside the basin on large rotations
                y_try = y_try + dy
                total_iter += 1
                if not np.all(np.isfinite(y_try)):
                    break
            if ok:
                y = y_try
                lf = target
                steps += 1
                history.append((lf, it, res))
                dlf = min(dlf * 1.5, 1.0)
            else:
                halvings += 1
                dlf *= 0.5
                if halvings > settings.max_halvings:
                    raise SolverError(
                        f"static solve failed: Newton did not converge at load factor {target:.4g} "
                        f"(residual {res:.3e}, reference {r_ref:.3e}) after {halvings} load-step halvings",
                        partial=StaticResult(_x_of(y, n, ns), _v_of(y, n, ns, npo), total_iter, res, steps, history))
    r = _static_residual(y, 1.0, *args)
    return StaticResult(_x_of(y, n, ns), _v_of(y, n, ns, npo), total_iter, float(np.linalg.norm(r)), steps, history)


def _x_of(y, n, ns):
    x = np.zeros(n)
    x[:ns] = y[:ns]
    return x


def _v_of(y, n, ns, npo):
    v = np.zeros(n)
    v[ns : ns + npo] = y[ns:]
    return v
