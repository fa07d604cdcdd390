"""Aeroelastic studies on a case: flutter search by eigenvalues, limit-cycle detection."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

from ..build import build_model
from ..case import Case
from ..model.parameters import with_flight_condition
from ..solvers.stability import (
    TRACKING,
    TRACKING_EIGENVALUES,
    ZETA_TOL,
    FlutterResult,
    eigen,
    flutter_sweep,
    track_modes,
)
from ..solvers.common import SolverError
from ..solvers.static import StaticSettings, solve_static


def flutter_search(
    case: Case,
    speeds_m_s,
    tol_m_s: float | None = None,
    tol_rel: float = 1e-3,
    density_kg_m3: float | None = None,
    min_freq_hz: float = 0.05,
    zeta_tol: float = ZETA_TOL,
    continuation: bool = True,
    start_state: tuple | None = None,
) -> FlutterResult:
    """Sweep the freestream speed of ``case`` (its aerodynamics section) and locate flutter.

    At every speed the nonlinear static aeroelastic equilibrium (gravity, root angle of attack)
    is solved and the full system (structure, inflow states, circuits) is linearized about it.
    With ``continuation`` (default) each solve starts from the converged equilibrium of the
    nearest speed solved so far (in the sweep: the previous good speed), by Newton at full load
    (:func:`~piezowing.solvers.static.solve_static` with ``y0`` and one load step); when that
    fails, or without continuation, it starts from the undeformed wing with load stepping (and,
    without continuation, a failure there is retried from the nearest solved equilibrium). A speed
    where both fail is recorded as failed and the sweep goes on (:func:`flutter_sweep`).
    Flutter and divergence speeds are refined by Brent's method to ``tol_rel`` of the speed (and
    ``tol_m_s`` when given); ``density_kg_m3`` overrides the aerodynamics section's density;
    ``zeta_tol`` is the near-neutral threshold on the damping ratio. The result carries the Newton
    iterations and load steps of each speed's solve (``newton_iterations``, ``load_steps``,
    ``starts``) and the total of the refinement solves (``refinement_iterations``). ``start_state``,
    an equilibrium ``(x, v)`` of the same model layout (e.g. of a neighbouring parameter value in
    :func:`flutter_map`), is where the first speed's solve starts (Newton at full load, start
    ``"given"``), before the undeformed wing.
    """
    if case.aerodynamics is None:
        raise ValueError("flutter_search: the case has no aerodynamics section")
    model = build_model(case)
    sa = model.arrays
    lay = sa.layout
    solved: dict = {}  # speed -> converged equilibrium (x, v), for continuation
    log: list = []  # (speed, iterations, load steps, start) of every solve, failed ones included

    def _y(x, v):
        return np.r_[x[lay.strain], v[lay.port]]

    def _cold(s):
        return solve_static(s), "undeformed"

    def _warm(s):
        near = min(solved, key=lambda u: abs(u - s.aero.U))
        x, v = solved[near]
        return solve_static(s, StaticSettings(load_steps=1), y0=_y(x, v)), "previous"

    def _given(s):
        return solve_static(s, StaticSettings(load_steps=1), y0=_y(*start_state)), "given"

    def solve_eq(s):
        U = float(s.aero.U)
        order = [_warm, _cold] if continuation else [_cold, _warm]
        if not solved:
            order = [_cold] if start_state is None else [_given, _cold]
        its = steps = 0
        errors = []
        for attempt in order:
            try:
                st, start = attempt(s)
            except SolverError as err:
                p = getattr(err, "partial", None)
                if p is not None:
                    its += int(p.iterations)
                    steps += int(p.load_steps)
                errors.append(str(err))
                continue
            its += int(st.iterations)
            steps += int(st.load_steps)
            log.append((U, its, steps, start))
            solved[U] = (st.x, st.v)
            return st.x, st.v
        log.append((U, its, steps, "failed"))
        raise SolverError(" ; then ".join(errors) if len(errors) > 1 else errors[0])

    rho = None if density_kg_m3 is None else float(density_kg_m3)
    res = flutter_sweep(
        lambda U: with_flight_condition(sa, speed_m_s=float(U), density_kg_m3=rho),
        solve_eq,
        speeds_m_s,
        min_freq_hz=min_freq_hz,
        tol_m_s=tol_m_s,
        tol_rel=tol_rel,
        zeta_tol=zeta_tol,
    )
    n = res.speeds_m_s.size
    sweep, rest = log[:n], log[n:]  # the sweep's solves come first, one per speed, in order
    res.newton_iterations = np.array([e[1] for e in sweep], int)
    res.load_steps = np.array([e[2] for e in sweep], int)
    res.starts = [e[3] for e in sweep]
    res.refinement_iterations = int(sum(e[1] for e in rest))
    return res


def flutter_dataset(res: FlutterResult) -> xr.Dataset:
    """The V-g-f data of a sweep: per speed and tracked mode (:func:`~piezowing.solvers.stability.track_modes`,
    roots with Im > 0) the eigenvalue, frequency and damping ratio; the flutter and divergence
    speeds in the attrs (NaN: none in the range). A sweep that tracked its modes by eigenvector
    correlation adds the MAC of each step (``tracking_mac``), the flutter mode (attrs
    ``flutter_mode``, its own onset ``flutter_mode_speed_m_s`` and frequency
    ``flutter_mode_frequency_hz``) and its strain shape at the onset (``flutter_mode_shape_real``,
    ``_imag`` over ``element`` x ``component``, largest component 1)."""
    tracked = res.modes is not None
    lam = res.modes if tracked else track_modes(res.speeds_m_s, res.eigenvalues)
    nm = lam.shape[1]
    ds = xr.Dataset(coords={"speed": ("speed", res.speeds_m_s, {"units": "m/s"}), "mode": np.arange(nm)})
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = -lam.real / np.abs(lam)
    ds["eigenvalue_real"] = (
        ("speed", "mode"),
        lam.real,
        {"units": "1/s", "long_name": "growth rate Re(lambda) of the tracked root"},
    )
    ds["eigenvalue_imag"] = (
        ("speed", "mode"),
        lam.imag,
        {"units": "rad/s", "long_name": "Im(lambda) > 0 of the tracked root"},
    )
    ds["frequency"] = (("speed", "mode"), np.abs(lam.imag) / (2 * np.pi), {"units": "Hz"})
    ds["damping_ratio"] = (("speed", "mode"), zeta, {"units": "1", "long_name": "-Re(lambda) / |lambda|"})
    ds["max_real"] = (
        ("speed",),
        res.max_real,
        {"units": "1/s", "long_name": "largest Re(lambda) - zeta_tol |lambda| of the oscillatory roots (NaN: failed)"},
    )
    n = res.speeds_m_s.size
    failed = np.zeros(n, bool) if res.failed is None else np.asarray(res.failed, bool)
    ds["equilibrium_failed"] = (
        ("speed",),
        failed.astype(np.int8),
        {"long_name": "1 where the static equilibrium solve failed (eigenvalues NaN there)"},
    )
    if res.newton_iterations is not None and len(res.newton_iterations) == n:
        ds["newton_iterations"] = (
            ("speed",),
            np.asarray(res.newton_iterations, int),
            {"long_name": "Newton iterations of the equilibrium solve at the speed (failed attempts included)"},
        )
        ds["load_steps"] = (
            ("speed",),
            np.asarray(res.load_steps, int),
            {"long_name": "load steps of the equilibrium solve at the speed"},
        )
        ds.attrs["equilibrium_starts"] = ", ".join(res.starts)
        ds.attrs["refinement_newton_iterations"] = int(res.refinement_iterations)
    reasons = res.failure_reasons or [""] * n
    ds.attrs["failed_speeds_m_s"] = [float(u) for u in res.speeds_m_s[failed]]
    ds.attrs["failure_reasons"] = " | ".join(f"{u:g} m/s: {r}" for u, r, f in zip(res.speeds_m_s, reasons, failed) if f)
    ds.attrs["zeta_tol"] = float(res.zeta_tol)
    tracking = TRACKING if tracked else TRACKING_EIGENVALUES
    ds["mode"].attrs["tracking"] = tracking
    if tracked:
        ds["tracking_mac"] = (
            ("speed", "mode"),
            np.asarray(res.mode_mac, float),
            {"units": "1", "long_name": "MAC of the mode's strain shape with its shape at its previous speed"},
        )
    fm = -1 if res.flutter_mode is None else int(res.flutter_mode)
    ds.attrs["flutter_mode"] = fm
    ds.attrs["flutter_mode_speed_m_s"] = np.nan if res.mode_flutter_speed_m_s is None else res.mode_flutter_speed_m_s
    ds.attrs["flutter_mode_frequency_hz"] = (
        np.nan if res.mode_flutter_frequency_hz is None else res.mode_flutter_frequency_hz
    )
    ds.attrs["flutter_mode_refined"] = int(res.mode_flutter_refined)
    if res.flutter_mode_shape is not None:
        from ..results import COMPONENTS

        shape = np.asarray(res.flutter_mode_shape, complex).reshape(-1, 4)
        ds = ds.assign_coords(component=COMPONENTS)
        for part, val in (("real", shape.real), ("imag", shape.imag)):
            ds[f"flutter_mode_shape_{part}"] = (
                ("element", "component"),
                val,
                {
                    "units": "1",
                    "long_name": f"{part} part of the flutter mode's strain eigenvector at its onset "
                    "(per element: eps_x, kappa_x, kappa_y, kappa_z; largest component 1)",
                },
            )
    ds.attrs["flutter_speed_m_s"] = np.nan if res.flutter_speed_m_s is None else res.flutter_speed_m_s
    ds.attrs["flutter_frequency_hz"] = np.nan if res.flutter_frequency_hz is None else res.flutter_frequency_hz
    ds.attrs["divergence_speed_m_s"] = np.nan if res.divergence_speed_m_s is None else res.divergence_speed_m_s
    ds.attrs["flutter_refined"] = int(res.flutter_refined)
    ds.attrs["divergence_refined"] = int(res.divergence_refined)
    ds.attrs["tolerance_rel"] = float(res.tolerance_rel)
    ds.attrs["mode_tracking"] = tracking
    ds.attrs["complete"] = int(res.complete)
    ds.attrs["status"] = res.status
    ds.attrs["stop_signal"] = int(res.signal)
    return ds


def flutter_analysis(case: Case) -> xr.Dataset:
    """Run a case whose ``analysis.kind`` is ``flutter``: the sweep of ``analysis.speeds_m_s`` at
    the analysis's density (or altitude; default the aerodynamics section's), refined to
    ``analysis.tolerance_rel``; the dataset of :func:`flutter_dataset` with the case attrs."""
    an = case.analysis
    res = flutter_search(
        case,
        an.speeds(),
        tol_rel=an.tolerance_rel,
        density_kg_m3=an.density(),
        min_freq_hz=an.min_frequency_hz,
        zeta_tol=an.zeta_tol,
        continuation=an.continuation,
    )
    ds = flutter_dataset(res)
    rho = an.density()
    from ..results import _common_attrs

    ds.attrs.update(_common_attrs(case, {"analysis": "flutter"}))
    ds.attrs.update(
        {
            "density_kg_m3": float(case.aerodynamics.density() if rho is None else rho),
            "min_frequency_hz": float(an.min_frequency_hz),
        }
    )
    return ds


UNITS = {"root_aoa_deg": "deg", "tip_load_N": "N", "density_kg_m3": "kg/m^3"}


def case_at(case: Case, parameter: str, value: float) -> Case:
    """The case at a flutter-map parameter value: ``root_aoa_deg`` replaces the aerodynamics
    section's root angle of attack, ``tip_load_N`` adds a vertical dead force ``(0, 0, value)`` N
    at the tip to the point loads; ``density_kg_m3`` leaves the case as it is (the sweep sets it)."""
    from ..case import PointLoad, revalidate

    if parameter == "root_aoa_deg":
        aero = case.aerodynamics.model_copy(update={"root_aoa_deg": float(value)})
        return revalidate(case.model_copy(update={"aerodynamics": aero}))
    if parameter == "tip_load_N":
        tip = PointLoad(node="tip", force_N=(0.0, 0.0, float(value)))
        loads = case.loads.model_copy(update={"point": [*case.loads.point, tip]})
        return revalidate(case.model_copy(update={"loads": loads}))
    if parameter == "density_kg_m3":
        return case
    raise ValueError(f"unknown flutter map parameter {parameter!r}; one of {', '.join(UNITS)}")


@dataclass
class FlutterMap:
    """One flutter sweep per parameter value (:func:`flutter_map`)."""

    parameter: str
    values: np.ndarray
    speeds_m_s: np.ndarray
    sweeps: list  # per value: the FlutterResult, None where every speed failed or it was not run
    reasons: list  # per value: why the sweep failed ("" where it ran)
    complete: bool
    status: str
    signal: int = 0


def flutter_map(
    case: Case,
    parameter: str,
    values,
    speeds_m_s,
    tol_rel: float = 1e-3,
    density_kg_m3: float | None = None,
    min_freq_hz: float = 0.05,
    zeta_tol: float = ZETA_TOL,
    continuation: bool = True,
) -> FlutterMap:
    """Flutter sweeps of ``case`` over ``speeds_m_s``, one per value of ``parameter``
    (:func:`case_at`; ``density_kg_m3`` as the parameter sets the sweep's density, else
    ``density_kg_m3`` overrides the aerodynamics section's). With ``continuation`` the first speed
    of each sweep starts from the equilibrium at the first converged speed of the previous value's
    sweep (:func:`flutter_search` ``start_state``; the undeformed wing when that fails). A value
    whose sweep raises :class:`SolverError` (every speed failed) is recorded and the map goes on;
    a stop request ends it with the values computed (``complete`` False)."""
    from ..interrupts import Interrupted

    vals = np.asarray(values, float)
    speeds = np.asarray(speeds_m_s, float)
    sweeps: list = []
    reasons: list = []
    status, signum = "complete", 0
    start = None
    for val in vals:
        c = case_at(case, parameter, float(val))
        rho = float(val) if parameter == "density_kg_m3" else density_kg_m3
        try:
            res = flutter_search(
                c,
                speeds,
                tol_rel=tol_rel,
                density_kg_m3=rho,
                min_freq_hz=min_freq_hz,
                zeta_tol=zeta_tol,
                continuation=continuation,
                start_state=start,
            )
        except SolverError as err:
            sweeps.append(None)
            reasons.append(str(err))
            continue
        except Interrupted as err:
            if not sweeps:
                raise
            status, signum = f"stopped by signal {err.signum} before {parameter} = {val:g}", err.signum
            break
        except KeyboardInterrupt:
            if not sweeps:
                raise
            status, signum = f"interrupted before {parameter} = {val:g}", 2
            break
        sweeps.append(res)
        reasons.append("")
        good = [k for k, x in enumerate(res.states or []) if x is not None]
        if continuation and good:
            start = (res.states[good[0]], res.state_rates[good[0]])
        if res.signal:
            status, signum = f"{res.status} (at {parameter} = {val:g})", res.signal
            break
    if all(r is None for r in sweeps) and sweeps:
        raise SolverError(f"flutter map: every sweep failed; at {parameter} = {vals[0]:g}: {reasons[0]}")
    bad = [f"{v:g}" for v, r in zip(vals, sweeps) if r is None]
    if status == "complete" and len(sweeps) < vals.size:
        status = f"stopped after {len(sweeps)} of {vals.size} values"
    if bad:
        status += f"; the sweep failed at {len(bad)} of {len(sweeps)} values ({parameter} = {', '.join(bad)})"
    incomplete = [f"{v:g}" for v, r in zip(vals, sweeps) if r is not None and not r.complete]
    if incomplete:
        status += f"; sweeps incomplete at {parameter} = {', '.join(incomplete)}"
    complete = len(sweeps) == vals.size and not bad and not incomplete
    return FlutterMap(parameter, vals[: len(sweeps)], speeds, sweeps, reasons, complete, status, int(signum))


def flutter_map_dataset(fm: FlutterMap) -> xr.Dataset:
    """The flutter map as a dataset over the parameter (dimension named by it) and ``speed``:
    ``flutter_speed``, ``flutter_frequency``, ``flutter_mode_speed`` (the tracked flutter mode's
    own onset), ``flutter_mode_frequency``, ``divergence_speed`` (NaN: none in the range or the
    sweep failed), their ``*_refined`` flags, ``sweep_failed``; over speed x parameter the growth
    rate ``max_real`` (largest ``Re(lambda) - zeta_tol |lambda|`` of the oscillatory roots; NaN
    where the solve failed or the sweep stopped) and ``equilibrium_failed``."""
    p = fm.parameter
    nv, ns = fm.values.size, fm.speeds_m_s.size
    grid = np.full((ns, nv), np.nan)
    eq_failed = np.ones((ns, nv), np.int8)
    scalars = {
        k: np.full(nv, np.nan)
        for k in ("flutter_speed", "flutter_frequency", "flutter_mode_speed", "flutter_mode_frequency", "divergence")
    }
    flags = {k: np.zeros(nv, np.int8) for k in ("flutter_refined", "divergence_refined", "sweep_failed", "complete")}
    for j, r in enumerate(fm.sweeps):
        if r is None:
            flags["sweep_failed"][j] = 1
            continue
        n = r.speeds_m_s.size
        grid[:n, j] = r.max_real
        eq_failed[:n, j] = 0 if r.failed is None else np.asarray(r.failed, np.int8)
        for k, val in (
            ("flutter_speed", r.flutter_speed_m_s),
            ("flutter_frequency", r.flutter_frequency_hz),
            ("flutter_mode_speed", r.mode_flutter_speed_m_s),
            ("flutter_mode_frequency", r.mode_flutter_frequency_hz),
            ("divergence", r.divergence_speed_m_s),
        ):
            scalars[k][j] = np.nan if val is None else val
        flags["flutter_refined"][j] = int(r.flutter_refined)
        flags["divergence_refined"][j] = int(r.divergence_refined)
        flags["complete"][j] = int(r.complete)
    ds = xr.Dataset(
        coords={
            p: (p, fm.values, {"units": UNITS[p]}),
            "speed": ("speed", fm.speeds_m_s, {"units": "m/s"}),
        }
    )
    ds["flutter_speed"] = (p, scalars["flutter_speed"], {"units": "m/s", "long_name": "flutter speed (NaN: none)"})
    ds["flutter_frequency"] = (p, scalars["flutter_frequency"], {"units": "Hz"})
    ds["flutter_mode_speed"] = (
        p,
        scalars["flutter_mode_speed"],
        {"units": "m/s", "long_name": "onset of the tracked flutter mode (root of its own damping)"},
    )
    ds["flutter_mode_frequency"] = (p, scalars["flutter_mode_frequency"], {"units": "Hz"})
    ds["divergence_speed"] = (p, scalars["divergence"], {"units": "m/s", "long_name": "divergence speed (NaN: none)"})
    ds["flutter_refined"] = (p, flags["flutter_refined"])
    ds["divergence_refined"] = (p, flags["divergence_refined"])
    ds["sweep_failed"] = (p, flags["sweep_failed"], {"long_name": "1 where the sweep failed at every speed"})
    ds["sweep_complete"] = (p, flags["complete"])
    ds["max_real"] = (
        ("speed", p),
        grid,
        {
            "units": "1/s",
            "long_name": "largest Re(lambda) - zeta_tol |lambda| of the oscillatory roots (NaN: failed or not run)",
        },
    )
    ds["equilibrium_failed"] = (("speed", p), eq_failed, {"long_name": "1 where the static equilibrium solve failed"})
    first = next(r for r in fm.sweeps if r is not None)
    ds.attrs.update(
        {
            "parameter": p,
            "failure_reasons": " | ".join(f"{p} = {v:g}: {r}" for v, r in zip(fm.values, fm.reasons) if r),
            "zeta_tol": float(first.zeta_tol),
            "tolerance_rel": float(first.tolerance_rel),
            "mode_tracking": TRACKING,
            "complete": int(fm.complete),
            "status": fm.status,
            "stop_signal": int(fm.signal),
        }
    )
    return ds


def flutter_map_analysis(case: Case) -> xr.Dataset:
    """Run a case whose ``analysis.kind`` is ``flutter_map`` (:func:`flutter_map` over
    ``analysis.values`` of ``analysis.parameter``); the dataset of :func:`flutter_map_dataset`
    with the case attrs."""
    an = case.analysis
    fm = flutter_map(
        case,
        an.parameter,
        an.values,
        an.speeds(),
        tol_rel=an.tolerance_rel,
        density_kg_m3=an.density(),
        min_freq_hz=an.min_frequency_hz,
        zeta_tol=an.zeta_tol,
        continuation=an.continuation,
    )
    ds = flutter_map_dataset(fm)
    from ..results import _common_attrs

    ds.attrs.update(_common_attrs(case, {"analysis": "flutter_map"}))
    ds.attrs["min_frequency_hz"] = float(an.min_frequency_hz)
    if an.parameter != "density_kg_m3":
        rho = an.density()
        ds.attrs["density_kg_m3"] = float(case.aerodynamics.density() if rho is None else rho)
    return ds


@dataclass
class LimitCycle:
    amplitude_m: float  # half peak-to-peak of the tip vertical displacement over the window
    frequency_hz: float  # dominant frequency (FFT peak) over the window
    mean_m: float
    settled: bool  # amplitude of the first and second halves of the window within 5 %


def detect_limit_cycle(ds: xr.Dataset, window_s: float = 10.0, component: str = "z") -> LimitCycle:
    """Amplitude and frequency of the settled tip oscillation over the last ``window_s`` seconds."""
    t = ds["time"].values
    if t[-1] - t[0] < window_s:
        raise ValueError(f"the run ({t[-1] - t[0]:.3g} s) is shorter than the window ({window_s} s)")
    sel = t >= t[-1] - window_s
    z = ds["tip_position"].sel(xyz=component).values[sel]
    ts = t[sel]
    half = ts.size // 2
    a1 = 0.5 * (z[:half].max() - z[:half].min())
    a2 = 0.5 * (z[half:].max() - z[half:].min())
    zz = z - z.mean()
    spec = np.abs(np.fft.rfft(zz * np.hanning(zz.size)))
    f = np.fft.rfftfreq(zz.size, ts[1] - ts[0])
    k = np.argmax(spec[1:]) + 1
    settled = abs(a1 - a2) <= 0.05 * max(a1, a2, 1e-300)
    return LimitCycle(float(0.5 * (z.max() - z.min())), float(f[k]), float(z.mean()), bool(settled))


__all__ = [
    "flutter_search",
    "flutter_dataset",
    "flutter_analysis",
    "flutter_map",
    "flutter_map_dataset",
    "flutter_map_analysis",
    "case_at",
    "detect_limit_cycle",
    "eigen",
]
