"""High-level entry points: ``run(case)`` dispatches on the case's analysis."""

from __future__ import annotations

import warnings
from pathlib import Path

import xarray as xr

from .build import _build_model
from .case import Case, CaseError, FlutterMapAnalysis, load_case, revalidate, steady_state_period_s  # noqa: F401  (load_case re-exported)
from .results import check_energy_balance, dynamic_dataset, modal_dataset, static_dataset
from .solvers.common import SolverError
from .solvers.dynamic import SteadyState, resample, simulate
from .solvers.genalpha import GeneralizedAlpha, StepControl
from .solvers.modal import solve_modal
from .solvers.static import StaticSettings, solve_static
from .strains import check_limits


def _static_settings(case: Case) -> StaticSettings:
    an = case.analysis
    if an.kind == "static":
        return StaticSettings(rtol=an.rtol, max_iter=an.max_iter, load_steps=an.load_steps)
    return StaticSettings()


class UnstableEquilibriumWarning(UserWarning):
    """A static equilibrium (or the state a modal analysis linearizes about) that is unstable."""


def _stability_attrs(ds: xr.Dataset, stable: bool, lam_min: float, n_unstable: int, note: str) -> None:
    ds.attrs.update(
        {
            "stable": int(bool(stable)),
            "min_stiffness_eigenvalue": float(lam_min),
            "n_unstable": int(n_unstable),
            "stability_note": note,
        }
    )


def as_case(case: Case | str | Path | dict) -> Case:
    """A validated :class:`Case` from a Case, a built-in case name, a YAML path (str or Path) or a dict.

    A :class:`Case` is validated again (:func:`~piezowing.case.revalidate`): ``model_copy(update=...)``
    skips validation. Raises :class:`~piezowing.case.CaseError` for an invalid case and
    ``TypeError`` for any other kind of object.
    """
    if isinstance(case, Case):
        return revalidate(case)
    if isinstance(case, (str, Path, dict)):
        return load_case(case)
    raise TypeError(
        f"run() expects a Case, a built-in case name, a path to a YAML case file (str or Path) or a dict "
        f"of case fields, got {type(case).__name__}"
    )


def run(
    case: Case | str | Path | dict,
    progress=None,
    checkpoint=None,
    checkpoint_every_s: float = 10.0,
    resume: dict | None = None,
) -> xr.Dataset:
    """Run the case's analysis and return its results as an ``xarray.Dataset``.

    A dynamic analysis at a fixed step may be checkpointed and resumed:
    ``checkpoint(snapshot)`` is called every ``checkpoint_every_s`` seconds of wall time with
    the run's whole state, and ``resume=snapshot`` goes on from one (see
    :func:`piezowing.solvers.dynamic.simulate`; the command line's ``run --resume``).

    ``case``: a :class:`Case`, a built-in case name, a path to a YAML case file or a dict of case
    fields (see :func:`as_case`; a Case is validated again before it runs). Raises
    :class:`~piezowing.case.CaseError` for an invalid case, :class:`SolverError` when a static
    solve fails; a dynamic run that fails part-way returns what it computed, with
    ``attrs['complete'] == 0`` and the reason in ``attrs['status']``.
    """
    case = as_case(case)
    if resume is not None and case.analysis.kind != "dynamic":
        raise ValueError(f"resume: only a dynamic analysis can be resumed, this case's is {case.analysis.kind}")
    if case.analysis.kind == "frequency_response":
        return _run_frequency_response(case)
    model = _build_model(case)
    an = case.analysis
    sa = model.arrays
    if an.kind == "static":
        st = solve_static(sa, _static_settings(case))
        ds = static_dataset(
            case,
            model,
            st.x,
            st.v,
            {"iterations": st.iterations, "residual_norm": st.residual_norm, "load_steps": st.load_steps},
        )
        _stability_attrs(ds, st.stable, st.min_stiffness_eigenvalue, st.n_unstable, st.note)
        if not st.stable:
            warnings.warn(f"static equilibrium: {st.note}", UnstableEquilibriumWarning, stacklevel=2)
        check_limits(ds)
        return ds
    if isinstance(an, FlutterMapAnalysis):  # (a flutter analysis with a parameter: tested first)
        return _run_flutter_map(case)
    if an.kind == "flutter":
        return _run_flutter(case)
    if an.kind == "continuation":
        return _run_continuation(case, model, progress)
    lay = model.layout
    if an.kind == "modal":
        info = {"about": an.about, "circuit": an.circuit}
        if an.about == "static":
            st = solve_static(sa, StaticSettings())
            x, v = st.x, st.v
            info["equilibrium_stable"] = bool(st.stable)
        else:
            x, v = lay.zeros(), lay.zeros()
            x[lay.strain] = sa.beam.eps0
        if case.aerodynamics is not None:
            info["aerodynamics"] = _invacuo_note(case)
        res = solve_modal(sa, x, v, an.n_modes, an.circuit)
        ds = modal_dataset(case, model, res, info)
        _stability_attrs(ds, res.n_unstable == 0, res.min_stiffness_eigenvalue, res.n_unstable, res.note)
        if res.n_unstable:
            warnings.warn(res.note, UnstableEquilibriumWarning, stacklevel=2)
        return ds
    # dynamic: from rest at the initial strains (or a given strain, or the static equilibrium)
    x0 = lay.zeros()
    v0 = lay.zeros()
    x0[lay.strain] = sa.beam.eps0
    if an.initial_strain is not None:
        x0[lay.strain] = an.initial_strain  # length checked by the case schema
    elif an.start_from_static:
        st = solve_static(sa, StaticSettings())
        x0 = st.x.copy()
        v0 = st.v.copy()
    if an.initial_strain_rate is not None:
        v0[lay.strain] = an.initial_strain_rate
    v0[lay.node] = sa.circuit.node_v0  # circuit networks: the capacitors' initial voltages
    steady = None
    if an.steady_state is not None:
        steady = SteadyState(steady_state_period_s(case), an.steady_state.tolerance, an.steady_state.min_cycles)
    try:
        res = simulate(
            sa,
            x0,
            v0,
            an.t_end_s,
            GeneralizedAlpha(an.dt_s, an.rho_inf),
            an.newton,
            output_every=an.output_every,
            progress=progress,
            step_control=None
            if an.step_control is None
            else StepControl(
                rtol=an.step_control.rtol,
                atol_strain=an.step_control.atol_strain,
                dt_min_s=an.step_control.dt_min_s,
                dt_max_s=an.step_control.dt_max_s,
            ),
            steady_state=steady,
            checkpoint=checkpoint,
            checkpoint_every_s=checkpoint_every_s,
            resume=resume,
        )
    except ValueError as err:
        if steady is not None and str(err).startswith("steady state:"):
            raise CaseError(f"analysis.steady_state: {str(err).removeprefix('steady state: ')}") from None
        raise
    if an.step_control is not None and an.step_control.output_interval_s is not None:
        res = resample(res, an.step_control.output_interval_s)
    ds = dynamic_dataset(case, model, res)
    check_energy_balance(ds)
    check_limits(ds)
    return ds


def _run_continuation(case: Case, model, progress=None) -> xr.Dataset:
    """The continuation analysis kind (:mod:`piezowing.solvers.continuation`); a trace that stops
    early returns its points with ``attrs['complete'] == 0`` and the reason in ``status``."""
    from .results import continuation_dataset
    from .solvers.continuation import ContinuationSettings, continue_equilibria

    an = case.analysis
    if an.parameter != "load_factor" and case.aerodynamics is None:
        raise CaseError(f"analysis.parameter: continuation in {an.parameter} needs an aerodynamics section")
    settings = ContinuationSettings(
        initial_step=an.initial_step,
        min_step=an.min_step,
        max_step=an.max_step,
        max_points=an.max_points,
        method=an.method,
        rtol=an.rtol,
    )
    res = continue_equilibria(model.arrays, an.parameter, an.range[0], an.range[1], settings, progress=progress)
    ds = continuation_dataset(case, model, res)
    if not res.complete:
        warnings.warn(f"continuation incomplete: {res.status}", RuntimeWarning, stacklevel=3)
    return ds


def _invacuo_note(case: Case) -> str:
    """What the modes of a case with aerodynamics are: structural, in vacuo."""
    an = case.analysis
    about = (
        f" about the static equilibrium, which includes the aerodynamic loads at {case.aerodynamics.speed_m_s:g} m/s"
        if an.about == "static"
        else " about the undeformed state"
    )
    return (
        "in vacuo modes" + about + ": the aerodynamic stiffness and damping are not in the eigenproblem; "
        "the aeroelastic roots are those of analysis kind 'flutter' (or 'piezowing flutter')"
    )


def _run_frequency_response(case: Case) -> xr.Dataset:
    """The frequency-response analysis (:mod:`piezowing.frf`); warns about an unstable equilibrium."""
    from .frf import run_frequency_response

    ds = run_frequency_response(case)
    if ds.attrs.get("equilibrium_stable", 1) == 0:
        warnings.warn(
            "frequency response about an unstable static equilibrium", UnstableEquilibriumWarning, stacklevel=3
        )
    return ds


def _run_flutter(case: Case) -> xr.Dataset:
    """The flutter analysis kind: an eigenvalue sweep with refined flutter and divergence speeds
    (:func:`piezowing.studies.aeroelastic.flutter_analysis`), the equilibria continued from speed
    to speed; a speed whose static solve fails is recorded (``equilibrium_failed``, attrs
    ``failed_speeds_m_s``) and the sweep goes on; a sweep that stops early returns what it computed
    with ``attrs['complete'] == 0``."""
    from .studies.aeroelastic import flutter_analysis

    return flutter_analysis(case)


def _run_flutter_map(case: Case) -> xr.Dataset:
    """The flutter_map analysis kind: one flutter sweep per parameter value
    (:func:`piezowing.studies.aeroelastic.flutter_map_analysis`); a value whose sweep fails is
    recorded (``sweep_failed``) and the map goes on; warns when the map is incomplete."""
    from .studies.aeroelastic import flutter_map_analysis

    ds = flutter_map_analysis(case)
    if not ds.attrs["complete"]:
        warnings.warn(f"flutter map incomplete: {ds.attrs['status']}", RuntimeWarning, stacklevel=3)
    return ds


__all__ = ["run", "as_case", "load_case", "SolverError"]
