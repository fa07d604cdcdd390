"""The compiled layer: every kernel Python calls, JIT-compiled or ahead of time.

The physics domains, :mod:`piezowing.system` and the solvers' loops define Numba kernels and
know nothing of how they are compiled or called; this module sits on top of them. It declares
the entry points Python calls (:class:`piezowing.aot.Entry`: the ahead-of-time module where it
is built and the arguments have its types, else the JIT kernel), their exported signatures
(:func:`exports`, for ``piezowing compile``), and the Python-side conveniences the solvers use
(:func:`residual`, :func:`powers`, :func:`tangent_fd`, ...).

The fixed-step loop (:func:`piezowing.solvers.genalpha._march`) is compiled here too: under the
JIT it receives :func:`~piezowing.system.evaluate_into`, the analytic mass columns and the Schur
blocks as first-class functions and calls their compiled code through pointers (its own code
then holds no copy of the kinematics, which would cost seconds of compile time), and so the
switching part of a step of a model with switches (event location, dense steps: a stand-in
without code for the other models, whose first run then compiles none of it); ahead of time
the four are bound directly.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import types

from . import aot
from . import system
from ._jit import njit
from .beam import kinematics
from .loads import signals as _signals
from .piezo import network as _network
from .model.parameters import SystemArrays
from .solvers import genalpha, linalg

# ---------------------------------------------------------------------------------------------
# Numba types of the composition's interfaces

#: Numba type of :func:`~piezowing.system.evaluation_workspace`'s tuple
WORKSPACE_TYPE = types.Tuple(
    (types.float64[:, :, ::1],) * 3
    + (types.float64[:, :, :, ::1],) * 2
    + (
        types.float64[:, ::1],
        types.float64[:, :, :, ::1],
        types.float64[:, :, ::1],
        types.float64[:, :, :, ::1],
        types.float64[:, ::1],
        types.float64[:, :, ::1],
        types.float64[:, ::1],
        types.float64[::1],
    )
)


def request(
    n_columns: int = 0,
    cx: float = 0.0,
    cv: float = 0.0,
    ca: float = 0.0,
    skip_extension: bool = False,
    energies: bool = False,
    kinetic: bool = True,
    forces: bool = True,
) -> system.EvalRequest:
    """An :class:`~piezowing.system.EvalRequest` with its fields' types fixed (the default: the
    residual alone)."""
    return system.EvalRequest(
        int(n_columns),
        float(cx),
        float(cv),
        float(ca),
        bool(skip_extension),
        bool(energies),
        bool(kinetic),
        bool(forces),
    )


#: the requests of the Python-side residual and energies (one object each: typed once)
RESIDUAL = request()
ENERGIES = request(energies=True, forces=False)
#: Numba type of :class:`~piezowing.system.EvalRequest`
REQUEST_TYPE = numba.typeof(RESIDUAL)


def evaluate_into_signature(sa_type):
    """The Numba signature of :func:`~piezowing.system.evaluate_into` for a model whose
    :class:`~piezowing.model.parameters.SystemArrays` have the Numba type ``sa_type``."""
    f8 = types.float64
    v1 = types.float64[::1]
    return types.none(v1, v1, v1, f8, f8, sa_type, REQUEST_TYPE, v1, types.float64[:, ::1], v1, WORKSPACE_TYPE)


def evaluate_signature(sa_type):
    """The Numba signature of :func:`~piezowing.system.evaluate` (returns the residual)."""
    return types.float64[::1](*evaluate_into_signature(sa_type).args)


# ---------------------------------------------------------------------------------------------
# the fixed-step loop under the JIT

#: compiled fixed-step loops by argument types (one in practice: the types follow from the model)
_MARCH_KERNELS: dict = {}


def _march_function_types(key):
    """First-class function types of the kernels the loop calls through pointers, for the loop's
    argument types ``key``."""
    arg = dict(zip(genalpha.MARCH_PARAMETERS, key))
    sa_type = arg["sa"]
    m2 = arg["tangent"].types[0]  # the tangent: float64, 2-D, C order, as all the matrices the loop passes on
    v1 = arg["state"].types[0]
    mass = types.FunctionType(types.none(v1, sa_type, m2))
    schur = types.FunctionType(types.boolean(m2, types.int64, m2, m2, m2, m2, types.boolean))
    ev = types.FunctionType(evaluate_into_signature(sa_type))
    i8 = types.int64
    switching = types.UniTuple(i8, 2)(
        ev,
        arg["settings"],
        arg["state"],
        arg["tol"],
        arg["out"],
        i8,
        types.float64,
        types.boolean,
        sa_type,
        WORKSPACE_TYPE,
        *(m2,) * 3,
        *(v1,) * 6,
        m2,
        types.int64[::1],
    )
    return ev, mass, schur, types.FunctionType(switching)


#: the switching-step kernels by their signature and kind (the real one, the stand-in)
_SWITCHING_KERNELS: dict = {}


def _switching_kernel(sig, switching: bool):
    """The switching part of the fixed step compiled for ``sig``:
    :func:`~piezowing.solvers.genalpha.switching_step` for a model with switches, else its
    stand-in :func:`~piezowing.solvers.genalpha.no_switching_step` (a model without switches
    compiles none of the event location and dense steps). With its C wrapper: the loop gets its
    address."""
    key = (sig, switching)
    kernel = _SWITCHING_KERNELS.get(key)
    if kernel is None:
        fn = genalpha.switching_step if switching else genalpha.no_switching_step
        kernel = njit(sig, cache=True)(fn)
        _SWITCHING_KERNELS[key] = kernel
    return kernel


def _march_jit(*args):
    """The JIT-compiled fixed-step loop on ``args`` (its arguments after the four functions),
    compiled once per argument types with an explicit signature (a dispatcher that types its
    arguments itself would link the functions in) and cached on disk like the other kernels."""
    if len(args) != len(genalpha.MARCH_PARAMETERS):
        raise TypeError(
            f"march takes {len(genalpha.MARCH_PARAMETERS)} arguments "
            f"({', '.join(genalpha.MARCH_PARAMETERS)}), got {len(args)}"
        )
    key = tuple(numba.typeof(arg) for arg in args)
    fn_types = _march_function_types(key)
    kernel = _MARCH_KERNELS.get(key)
    if kernel is None:
        kernel = njit(fn_types + key, cache=True, no_cfunc_wrapper=True)(genalpha._march)
        _MARCH_KERNELS[key] = kernel
    sa = args[genalpha.MARCH_PARAMETERS.index("sa")]
    switching = bool(np.any(sa.circuit.el_kind == _network.EL_SWITCH))
    step = _switching_kernel(fn_types[3].signature, switching)
    return kernel(system.evaluate_into, system.step_mass_into, linalg.schur_parts, step, *args)


# ---------------------------------------------------------------------------------------------
# the entries Python calls

evaluate = aot.entry("evaluate", system.evaluate)
tangent_central = aot.entry("tangent_central", system.tangent_central)
nodal_states = aot.entry("nodal_states", system.nodal_states)
#: the static equilibrium's residual and analytic tangent (:func:`~piezowing.system.static_system_into`)
static_system = aot.entry("static_system", system.static_system_into)
evaluation_workspace = aot.entry("evaluation_workspace", system.evaluation_workspace)
signal = aot.entry("signal", _signals.signal)
forward_into = aot.entry("forward_into", kinematics.forward_into)
jacobian = aot.entry("jacobian", kinematics.jacobian)
mass_matrix = aot.entry("mass_matrix", kinematics.mass_matrix)
#: the fixed-step loop (:func:`piezowing.solvers.genalpha._march`)
march = aot.entry("march", _march_jit)
#: the error-controlled loop (:func:`piezowing.solvers.genalpha.march_adaptive`)
march_adaptive = aot.entry("march_adaptive", genalpha.march_adaptive)


def workspace(sa: SystemArrays, n=None):
    """A fresh evaluation workspace for the model ``sa`` (``n`` unknowns: by default the model's)."""
    return evaluation_workspace(sa.layout.n_elements, sa.layout.n if n is None else int(n))


def residual(x, v, a, t, lf, sa: SystemArrays) -> np.ndarray:
    """Full residual r(X, V, A, t) with external loads (and prescribed voltages) scaled by ``lf``."""
    e = np.empty(0)
    return evaluate(x, v, a, float(t), float(lf), sa, RESIDUAL, e, np.empty((0, 0)), e, workspace(sa, x.shape[0]))


def powers(x, v, a, t, sa: SystemArrays) -> tuple:
    """Instantaneous energies and powers for the energy balance:
    (kinetic, strain, electric_stored, p_ext, p_damp, p_load, p_source)."""
    pw = np.zeros(7)
    x = np.ascontiguousarray(x, dtype=float)
    evaluate(
        x,
        np.ascontiguousarray(v, dtype=float),
        np.ascontiguousarray(a, dtype=float),
        float(t),
        1.0,
        sa,
        ENERGIES,
        np.empty(0),
        np.empty((0, 0)),
        pw,
        workspace(sa, x.shape[0]),
    )
    return tuple(float(p) for p in pw)


def tangent_fd_into(S, j1, x, v, a, t, lf, cx, cv, ca, xscale, sa: SystemArrays, skip_ext) -> None:
    """Columns ``0:j1`` of the tangent ``cx dr/dX + cv dr/dV + ca dr/dA`` into ``S`` (in place),
    by one-sided differences of the residual (see :func:`~piezowing.system.evaluate_into`)."""
    evaluate(
        x,
        v,
        a,
        float(t),
        float(lf),
        sa,
        request(j1, cx, cv, ca, skip_ext),
        xscale,
        S,
        np.empty(0),
        workspace(sa, np.shape(x)[0]),
    )


def tangent_fd(x, v, a, t, lf, cx, cv, ca, xscale, sa: SystemArrays) -> np.ndarray:
    """The whole tangent ``cx dr/dX + cv dr/dV + ca dr/dA``."""
    n = x.shape[0]
    S = np.zeros((n, n))
    tangent_fd_into(S, n, x, v, a, t, lf, cx, cv, ca, xscale, sa, False)
    return S


def mass_columns(x, v, t, sa: SystemArrays) -> np.ndarray:
    """dr/dA exactly: the residual is linear in A, so unit steps difference it without error."""
    x = np.asarray(x, float)
    return tangent_fd(x, np.asarray(v, float), np.zeros_like(x), t, 1.0, 0.0, 0.0, 1.0, np.ones_like(x), sa)


# ---------------------------------------------------------------------------------------------
# ahead-of-time build


def typing_arrays() -> SystemArrays:
    """A small model whose arrays type the exported signatures (every model has the same array
    types: the kernels are typed by the model's structure, not its sizes)."""
    from .model.builder import ModelBuilder

    mb = ModelBuilder()
    mb.add_segment(1, 1.0, np.eye(4), np.eye(4))
    return mb.build().arrays


def exports() -> dict:
    """``{name: (python_function, signature)}`` of every entry compiled ahead of time."""
    typing = typing_arrays()
    sa_type = numba.typeof(typing)
    f8, i8 = types.float64, types.int64
    v1, m2 = types.float64[::1], types.float64[:, ::1]
    a3, a4 = types.float64[:, :, ::1], types.float64[:, :, :, ::1]
    # the step loop's arguments (genalpha._march), typed from instances of their structures
    params = genalpha.MARCH_PARAMETERS
    vec, mat, ivec = np.zeros(1), np.zeros((1, 1)), np.zeros(1, dtype=np.int64)
    example = dict(
        settings=genalpha.MarchSettings(0.1, 1, 0.1, 0.1, 0.1, 0.1, 0.1, 1, 0.1, 0.1, 1, 1, 1, 0.1, 0.1, True),
        state=genalpha.MarchState(*(vec,) * 8, mat, ivec),
        t=0.0,
        n_steps=1,
        tangent=genalpha.StoredTangent(*(mat,) * 6, ivec),
        tol=genalpha.Tolerances(vec, vec, ivec),
        out=genalpha.Output(vec, mat, mat, mat, mat),
        i_out=1,
    )
    march_sig = types.Tuple((i8, i8, f8, i8, i8, i8))(
        *(sa_type if p == "sa" else numba.typeof(example[p]) for p in params)
    )
    adaptive = genalpha.AdaptiveSettings(0.1, 0.1, 0.1, 0.1, 0.1, 1, 0.1, 0.1, True, 0.1, vec, 0.1, 0.1, 0.1, 0.1, 0.1)
    adaptive_sig = types.Tuple((i8, i8, f8, i8, f8, i8, i8))(
        numba.typeof(adaptive),
        numba.typeof(example["state"]),
        f8,
        f8,
        f8,
        numba.typeof(example["tol"]),
        numba.typeof(example["out"]),
        i8,
        i8,
        sa_type,
    )
    # the step loop with its four callees bound directly (pycc exports fixed parameter lists;
    # ahead of time every model gets the real switching step)
    direct = numba.njit(genalpha._march)
    src = (
        f"def march({', '.join(params)}):\n"
        f"    return _direct(evaluate_into, step_mass_into, schur_parts, switching_step, {', '.join(params)})\n"
    )
    scope = {
        "_direct": direct,
        "evaluate_into": system.evaluate_into,
        "step_mass_into": system.step_mass_into,
        "schur_parts": linalg.schur_parts,
        "switching_step": numba.njit(genalpha.switching_step),
    }
    exec(src, scope)
    return {
        "evaluate": (system.evaluate.py_func, evaluate_signature(sa_type)),
        "march": (scope["march"], march_sig),
        "march_adaptive": (genalpha.march_adaptive.py_func, adaptive_sig),
        "tangent_central": (system.tangent_central.py_func, m2(v1, v1, v1, f8, f8, i8, v1, sa_type)),
        "nodal_states": (system.nodal_states.py_func, types.UniTuple(a3, 2)(v1, v1, sa_type)),
        "static_system": (
            system.static_system_into.py_func,
            types.none(v1, f8, f8, f8, types.int64[::1], sa_type, v1, m2, WORKSPACE_TYPE),
        ),
        "evaluation_workspace": (system.evaluation_workspace.py_func, WORKSPACE_TYPE(i8, i8)),
        "signal": (_signals.signal.py_func, f8(i8, f8, numba.typeof(typing.signals))),
        "forward_into": (kinematics.forward_into.py_func, types.none(i8, v1, v1, v1, v1, a3, m2, a3, a3, a3, a4, a4)),
        "jacobian": (kinematics.jacobian.py_func, a4(v1, v1, a3, m2)),
        "mass_matrix": (kinematics.mass_matrix.py_func, m2(a4, v1, a3)),
    }


def build(force: bool = False, verbose: bool = False):
    """Compile the entries ahead of time (``piezowing compile``); see :func:`piezowing.aot.build`."""
    return aot.build(exports, force=force, verbose=verbose)


@njit(cache=True)
def _network_element_currents(t, x, v, a, sa, out):
    from_layout = sa.layout
    for k in range(t.shape[0]):
        for m in range(sa.circuit.el_kind.shape[0]):
            out[k, m] = _network.element_current(m, t[k], 1.0, v[k], a[k], sa.circuit, sa.signals, from_layout)


def network_element_currents(t, x, v, a, sa) -> np.ndarray:
    """The circuit-network element currents (A, from node a to node b) at every stored state
    (``t``: times, ``x``, ``v``, ``a``: states by rows)."""
    out = np.zeros((len(t), sa.circuit.el_kind.shape[0]))
    if out.shape[1]:
        _network_element_currents(
            np.ascontiguousarray(t, float),
            np.ascontiguousarray(x, float),
            np.ascontiguousarray(v, float),
            np.ascontiguousarray(a, float),
            sa,
            out,
        )
    return out
