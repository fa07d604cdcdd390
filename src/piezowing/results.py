"""Results as :class:`xarray.Dataset` objects with units in attributes, saved as netCDF."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from . import __version__
from .beam.forces import RESULTANT_UNITS, section_resultants
from .build import unique_nodes
from .kernels import evaluation_workspace, forward_into as _forward_into
from .output import write_atomic
from .piezo.circuits import PORT_CIRCUIT, PORT_PRESCRIBED
from .piezo.network import EL_SWITCH
from .strains import add_strain_variables, limit_report, strain_variables

COMPONENTS = ["eps_x", "kappa_x", "kappa_y", "kappa_z"]
_LOADS_ATTRS = {
    "units": RESULTANT_UNITS,
    "long_name": "internal loads per element, K (eps - eps0) + C epsdot: axial "
    "force (component eps_x), torsional, flat- and chordwise-bending moments (kappa_x, kappa_y, kappa_z), "
    "in the element frame; the element's average of the exact resultant",
}
STRAIN_UNITS = "eps_x: 1, kappa_x/kappa_y/kappa_z: 1/m"


def _node_history(X, V, ns, lengths, joints, h_root, idx):
    """Positions, velocities and frames of the nodes ``idx`` for every stored state.

    A Python loop over :func:`~piezowing.beam.kinematics.forward_into`, which the residual has
    compiled already: a compiled loop of its own cost ~1 s of first-run compile time (Numba
    optimizes the kinematics again in every kernel that calls them) to save ~5 us per stored state.
    """
    nt = X.shape[0]
    ne = lengths.shape[0]
    pos = np.empty((nt, idx.shape[0], 3))
    vel = np.empty((nt, idx.shape[0], 3))
    frames = np.empty((nt, idx.shape[0], 3, 3))
    Xs = np.ascontiguousarray(X[:, :ns], dtype=float)
    Vs = np.ascontiguousarray(V[:, :ns], dtype=float)
    z = np.zeros(ns)
    _, _, Hdd, Es, Ap = evaluation_workspace(ne, ns)[:5]
    # the nodes of a chunk of states straight into arrays of the chunk (the root rates stay
    # zero), then the wanted nodes picked out of the whole chunk at once: per state only the call
    chunk = 256
    Hc = np.zeros((chunk, 3 * ne, 4, 3))
    Hdc = np.zeros((chunk, 3 * ne, 4, 3))
    # the compiled entry (or the JIT kernel) chosen once: every call has the first one's types
    forward_into = _forward_into.pick(0, Xs[0], Vs[0], z, lengths, joints, h_root, Hc[0], Hdc[0], Hdd, Es, Ap)
    for k0 in range(0, nt, chunk):
        m = min(chunk, nt - k0)
        for k in range(m):
            forward_into(0, Xs[k0 + k], Vs[k0 + k], z, lengths, joints, h_root, Hc[k], Hdc[k], Hdd, Es, Ap)
        pos[k0 : k0 + m] = Hc[:m, idx, 0]
        vel[k0 : k0 + m] = Hdc[:m, idx, 0]
        frames[k0 : k0 + m] = Hc[:m, idx, 1:]
    return pos, vel, frames


def _common_attrs(case, extra=None):
    from .case import case_to_yaml

    attrs = {"piezowing_version": __version__, "case_name": case.name, "case_yaml": case_to_yaml(case), "units": "SI"}
    if extra:
        attrs.update(extra)
    return attrs


def _coords(model):
    ne = model.n_elements
    idx = unique_nodes(ne)
    return {
        "node": np.arange(idx.size),
        "element": np.arange(ne),
        "component": COMPONENTS,
        "xyz": ["x", "y", "z"],
        "port": [p.name for p in model.ports],
    }, idx


def _node_s(model, idx):
    return xr.DataArray(model.node_s_m[idx], dims="node", attrs={"units": "m", "long_name": "arc length of node"})


def _node_s_variable(model, idx):
    return ("node",), model.node_s_m[idx], {"units": "m", "long_name": "arc length of node"}


#: where positions and velocities are resolved (attrs ``frame`` of the variables that carry them)
ROOT_FRAME = (
    "root frame B: fixed to the clamped root (origin at the root, x along the undeformed reference "
    "line), the frame the case's gravity, load and base-excitation vectors are given in; under base "
    "excitation B translates with the root, and positions and velocities are relative to the moving root "
    "(not inertial: the base motion enters as the inertial load -m a_base)"
)


def _frame_attrs(units: str) -> dict:
    return {"units": units, "frame": "B", "frame_note": ROOT_FRAME}


def port_variables(model) -> dict:
    """Each port's capacitance C_p (F) and coupling vector B (C for eps_x, C m for curvatures), as
    data variables (``{name: (dims, values, attrs)}``)."""
    c = model.arrays.circuit
    return {
        "port_capacitance": (
            ("port",),
            np.asarray(c.port_Cp, float).copy(),
            {"units": "F", "long_name": "capacitance C_p of the port's harvester(s)"},
        ),
        "port_coupling": (
            ("port", "element", "component"),
            np.asarray(c.port_B, float).reshape(model.n_ports, model.n_elements, 4),
            {
                "units": "C (eps_x), C m (curvatures)",
                "long_name": "electromechanical coupling vector B: charge per unit strain",
            },
        ),
    }


def _port_vars(ds: xr.Dataset, model) -> None:
    """Add :func:`port_variables` to ``ds``."""
    ds.update(port_variables(model))


def static_dataset(case, model, x, v, info: dict) -> xr.Dataset:
    """The result of a static analysis: the equilibrium state ``x`` (rates ``v``) of ``model`` as a dataset."""
    sa = model.arrays
    ns = model.n_strain
    coords, idx = _coords(model)
    pos, _, frames = _node_history(x[None, :], v[None, :], ns, sa.beam.lengths, sa.beam.joints, sa.beam.h_root, idx)
    strain_coords, strain_vars = strain_variables(case, model, x, v)
    # the variables gathered and the dataset made once (each assignment would align and merge anew)
    data = {
        "node_s": _node_s_variable(model, idx),
        "node_position": (("node", "xyz"), pos[0], _frame_attrs("m")),
        "node_frame": (("node", "axis", "xyz"), frames[0], {**_frame_attrs("1"), "long_name": "rows w_x, w_y, w_z"}),
        "tip_position": (("xyz",), pos[0, -1], _frame_attrs("m")),
        "strain": (("element", "component"), x[:ns].reshape(-1, 4), {"units": STRAIN_UNITS}),
        "section_loads": (("element", "component"), section_resultants(x[:ns], v[:ns], sa.beam), _LOADS_ATTRS),
        "voltage": (("port",), v[model.layout.port], {"units": "V"}),
        **port_variables(model),
        **strain_vars,
    }
    ds = xr.Dataset(data, coords={**coords, **strain_coords})
    if case.limits is not None:
        ds.attrs.update(limit_report(ds, case.limits))
    ds.attrs.update(_common_attrs(case, {"analysis": "static", **{k: json.dumps(val) for k, val in info.items()}}))
    return ds


def continuation_dataset(case, model, res) -> xr.Dataset:
    """The result of a continuation (:class:`~piezowing.solvers.continuation.ContinuationResult`):
    one ``point`` per equilibrium traced, with the parameter, the tip position and displacement
    (from the undeformed tip), the strains and the stability of each."""
    from .solvers.continuation import UNITS

    sa = model.arrays
    ns = model.n_strain
    lay = model.layout
    npt = len(res.parameter)
    X = np.zeros((max(npt, 1), lay.n))
    V = np.zeros((max(npt, 1), lay.n))
    X[:, :ns] = sa.beam.eps0
    for k, y in enumerate(res.states):
        X[k, :ns] = y[:ns]
        V[k, lay.port] = y[ns:]
    x0 = np.zeros((1, lay.n))
    x0[0, :ns] = sa.beam.eps0
    tip = np.array([model.tip_node])
    pos, _, _ = _node_history(X, V, ns, sa.beam.lengths, sa.beam.joints, sa.beam.h_root, tip)
    pos0, _, _ = _node_history(x0, np.zeros_like(x0), ns, sa.beam.lengths, sa.beam.joints, sa.beam.h_root, tip)
    pos = pos[:npt, -1]
    name = res.parameter_name
    coords = {k: v for k, v in _coords(model)[0].items() if k != "node"}
    ds = xr.Dataset(coords={"point": np.arange(npt), **coords})
    ds[name] = (
        ("point",),
        np.asarray(res.parameter, float),
        {"units": UNITS[name], "long_name": "continuation parameter"},
    )
    ds["tip_position"] = (("point", "xyz"), pos, _frame_attrs("m"))
    ds["tip_displacement"] = (("point", "xyz"), pos - pos0[0, -1], _frame_attrs("m"))
    ds["strain"] = (("point", "element", "component"), X[:npt, :ns].reshape(npt, -1, 4), {"units": STRAIN_UNITS})
    ds["voltage"] = (("point", "port"), V[:npt, lay.port], {"units": "V"})
    ds["stable"] = (("point",), np.asarray(res.stable, bool))
    ds["min_stiffness_eigenvalue"] = (
        ("point",),
        np.asarray(res.min_stiffness_eigenvalue, float),
        {"units": "1", "long_name": "lowest eigenvalue of K phi = lambda K_el phi"},
    )
    ds["n_unstable"] = (("point",), np.asarray(res.n_unstable, int))
    ds["dp_ds"] = (
        ("point",),
        np.asarray(res.dp_ds, float),
        {"long_name": "parameter component of the unit path tangent (sign change: a fold)"},
    )
    ds["iterations"] = (("point",), np.asarray(res.iterations, int))
    ds.attrs.update(
        _common_attrs(
            case,
            {
                "analysis": "continuation",
                "parameter": name,
                "folds": json.dumps(res.folds),
                "stability_changes": json.dumps(res.stability_changes),
                "complete": int(res.complete),
                "status": res.status,
            },
        )
    )
    return ds


def modal_dataset(case, model, res, info: dict) -> xr.Dataset:
    """Frequencies, shapes, labels (strain-energy fractions) and coupling coefficients of the
    modes of ``res`` (:func:`~piezowing.solvers.modal.solve_modal`, ports ``info['circuit']``).

    The ``mode`` dimension counts from 0 (``ds.isel(mode=0)`` is the first mode); the
    ``mode_number`` coordinate counts from 1, as the command line prints them."""
    from .solvers.modal import coupling_k2, energy_fractions, mode_labels

    coords, idx = _coords(model)
    nm = res.frequency_hz.size
    frac = (
        res.energy_fraction if res.energy_fraction is not None else energy_fractions(res.strain_shapes, res.stiffness)
    )
    sa = model.arrays
    data = {
        "node_s": _node_s_variable(model, idx),
        "frequency": (("mode",), res.frequency_hz, {"units": "Hz"}),
        "omega": (("mode",), res.omega_rad_s, {"units": "rad/s"}),
        "mode_shape": (
            ("mode", "node", "xyz"),
            res.node_shapes[:, idx, :],
            {"units": "m (mass-normalized: modal mass 1 kg m^2 in strain coordinates)"},
        ),
        "strain_shape": (
            ("mode", "element", "component"),
            res.strain_shapes.reshape(nm, -1, 4),
            {"units": STRAIN_UNITS},
        ),
        "energy_fraction": (
            ("mode", "component"),
            frac,
            {
                "units": "1",
                "long_name": "fraction of the mode's strain energy in each strain component (phi_c^T K_cc phi_c)",
            },
        ),
        "mode_label": (
            ("mode",),
            np.array(list(res.labels) if res.labels else list(mode_labels(frac)), dtype=str),
            {
                "long_name": "component with the largest strain-energy fraction: eps_x extension, kappa_x "
                "torsion, kappa_y flat bending, kappa_z chordwise bending"
            },
        ),
        "coupling_k2": (
            ("mode",),
            coupling_k2(res, sa.circuit.port_B, sa.circuit.port_Cp, info.get("circuit", "short")),
            {
                "units": "1",
                "long_name": "electromechanical coupling coefficient k^2 = (omega_oc^2 - omega_sc^2) / omega_sc^2",
            },
        ),
        **port_variables(model),
    }
    mode_coords = {
        "mode": np.arange(nm),
        "mode_number": ("mode", np.arange(1, nm + 1), {"long_name": "mode number, from 1"}),
    }
    ds = xr.Dataset(data, coords={**coords, **mode_coords})
    ds.attrs.update(_common_attrs(case, {"analysis": "modal", **{k: json.dumps(val) for k, val in info.items()}}))
    return ds


def dynamic_dataset(case, model, res) -> xr.Dataset:
    """The result of a dynamic run: the stored states of ``res`` as time histories, with the energy accounting."""
    sa = model.arrays
    lay = model.layout
    ns = model.n_strain
    npo = model.n_ports
    coords, idx = _coords(model)
    pos, vel, _ = _node_history(res.x, res.v, ns, sa.beam.lengths, sa.beam.joints, sa.beam.h_root, idx)
    ds = xr.Dataset(coords={**coords, "time": ("time", res.t, {"units": "s"})})
    ds["node_s"] = _node_s(model, idx)
    ds["node_position"] = (("time", "node", "xyz"), pos, _frame_attrs("m"))
    ds["node_velocity"] = (("time", "node", "xyz"), vel, _frame_attrs("m/s"))
    ds["tip_position"] = (("time", "xyz"), pos[:, -1, :], _frame_attrs("m"))
    ds["strain"] = (("time", "element", "component"), res.x[:, :ns].reshape(res.t.size, -1, 4), {"units": STRAIN_UNITS})
    ds["strain_rate"] = (
        ("time", "element", "component"),
        res.v[:, :ns].reshape(res.t.size, -1, 4),
        {"units": "1/s (eps_x), 1/(m s) (curvatures)"},
    )
    ds["section_loads"] = (
        ("time", "element", "component"),
        section_resultants(res.x[:, :ns], res.v[:, :ns], sa.beam),
        _LOADS_ATTRS,
    )
    volt = res.v[:, lay.port]
    ds["voltage"] = (("time", "port"), volt, {"units": "V"})
    _port_vars(ds, model)
    add_strain_variables(ds, case, model, res.x, res.v)
    # current delivered to the external circuit and power dissipated in it
    cur = volt @ sa.circuit.port_G.T if npo else np.zeros((res.t.size, 0))
    for k in range(sa.circuit.rl_R.shape[0]):
        cur[:, sa.circuit.rl_port[k]] += res.v[:, lay.rl_start + k]
    for p in range(npo):
        if sa.circuit.port_kind[p] in (PORT_PRESCRIBED, PORT_CIRCUIT):  # from the source / into the network
            cur[:, p] = -(res.v[:, :ns] @ sa.circuit.port_B[p] + sa.circuit.port_Cp[p] * res.a[:, lay.port_start + p])
    ds["current"] = (
        ("time", "port"),
        cur,
        {"units": "A", "long_name": "current out of the harvester into its circuit"},
    )
    ds["power"] = (
        ("time", "port"),
        volt * cur,
        {"units": "W", "long_name": "instantaneous electrical power out of the harvester"},
    )
    pw_ = volt * cur
    if res.t.size > 1:
        from scipy.integrate import cumulative_trapezoid

        harvested = cumulative_trapezoid(pw_, res.t, axis=0, initial=0.0)
    else:
        harvested = np.zeros_like(pw_)
    ds["harvested_energy"] = (
        ("time", "port"),
        harvested,
        {
            "units": "J",
            "long_name": "cumulative electrical energy delivered by the harvester to its circuit (output samples, trapezoidal)",
        },
    )
    if "networks" in model.meta:
        ds = _network_vars(ds, model, res)
    e = res.energy
    names = [
        "kinetic_energy",
        "strain_energy",
        "electric_energy",
        "work_external",
        "work_damping",
        "energy_to_loads",
        "work_sources",
    ]
    for k, nm in enumerate(names):
        ds[nm] = (("time",), e[:, k], {"units": "J"})
    stored = e[:, 0] + e[:, 1] + e[:, 2]
    # the work of the forces of the stored energies (and of the coupling, which nets to zero in
    # the continuous equations), summed consistently with the integrator's discrete update
    dissipation = e[:, 7] - (stored - stored[0])
    ds["numerical_dissipation"] = (
        ("time",),
        dissipation,
        {
            "units": "J",
            "long_name": "energy the time integration removed: work of the forces of T, U, E_el and of the "
            "coupling over the discrete steps minus the change of T + U + E_el",
        },
    )
    balance = (stored - stored[0]) + dissipation - (e[:, 3] - e[:, 4] - e[:, 5] + e[:, 6])
    ds["energy_balance_residual"] = (
        ("time",),
        balance,
        {
            "units": "J",
            "long_name": "(T + U + E_el)(t) - (T + U + E_el)(0) + D_num - (W_ext - W_damp - E_loads + W_src)",
        },
    )
    ok = res.energy.size and not np.all(np.isnan(e))
    # dampers and loads only take energy: a negative cumulative W_damp or E_loads (beyond the
    # O(h^2) of the discrete works) is a failed balance too, e.g. rounding noise of an absurd
    # stiffness that the consistent works would otherwise carry through
    created = np.maximum(0.0, -np.minimum(e[:, 4], e[:, 5])) if ok else np.zeros(1)
    rel = energy_balance_relative(e, np.maximum(np.abs(balance), created)) if ok else np.nan
    rel_num = energy_balance_relative(e, dissipation) if ok else np.nan
    if "gust_t_s" in model.meta:
        ds = ds.assign_coords(gust_time=("gust_time", np.asarray(model.meta["gust_t_s"]), {"units": "s"}))
        ds["gust_velocity"] = (
            ("gust_time",),
            np.asarray(model.meta["gust_w_m_s"]),
            {"units": "m/s", "long_name": "vertical gust velocity at the reference strip (realization)"},
        )
        # the gust history on the result's own time axis (held at its ends), for plots and statistics
        ds["gust_velocity_at_time"] = (
            ("time",),
            np.interp(res.t, ds["gust_time"].values, ds["gust_velocity"].values),
            {"units": "m/s", "long_name": "vertical gust velocity at the reference strip, interpolated onto time"},
        )
        for k, val in model.meta.items():
            if k.startswith("gust_") and k not in ("gust_t_s", "gust_w_m_s"):
                ds.attrs[k] = _attr_value(val)
    for k, val in model.meta.items():
        if k.startswith("damping_"):
            ds.attrs[k] = _attr_value(val)
    if res.steady is not None:
        st = res.steady
        ds.attrs.update(
            {
                "settled": int(st.settled),
                "settling_time_s": float(st.settling_time_s),
                "cycles": int(st.cycles),
                "steady_state_period_s": float(st.period_s),
                "steady_state_tolerance": float(st.tolerance),
                "steady_tip_amplitude_m": float(st.tip_amplitude_m[-1]) if st.cycles else float("nan"),
            }
        )
        if st.cycles:
            ds.attrs["steady_voltage_rms_V"] = np.asarray(st.voltage_rms_V[-1], float)
        ds = ds.assign_coords(cycle=("cycle", np.arange(st.cycles)))
        ds["cycle_tip_amplitude"] = (
            ("cycle",),
            st.tip_amplitude_m,
            {
                "units": "m",
                "long_name": "tip-displacement amplitude of each cycle (half peak-to-peak, largest component)",
            },
        )
        ds["cycle_voltage_rms"] = (
            ("cycle", "port"),
            st.voltage_rms_V,
            {"units": "V", "long_name": "port-voltage RMS of each cycle"},
        )
    ds.attrs.update(
        _common_attrs(
            case,
            {
                "analysis": "dynamic",
                "status": res.message,
                "complete": int(res.complete),
                "stop_signal": int(res.signal),
                "wall_time_s": res.wall_s,
                "steps": res.steps,
                "tangent_refreshes": res.tangent_refreshes,
                "newton_iterations": res.newton_iterations,
                "energy_balance_relative": float(rel),
                "energy_balance_rtol": ENERGY_BALANCE_RTOL,
                "numerical_dissipation_relative": float(rel_num),
                "energy_balance_ok": int(not rel > ENERGY_BALANCE_RTOL),
            },
        )
    )
    return ds


def _network_vars(ds: xr.Dataset, model, res) -> xr.Dataset:
    """The circuit networks' node voltages, element voltages, currents and powers, the storage
    voltages and the cumulative energies (output samples, trapezoidal): delivered to the DC loads
    (resistors named ``load`` and constant-power loads), lost in diodes and in the other
    resistors, stored in the capacitors and inductors."""
    from scipy.integrate import cumulative_trapezoid

    from .kernels import network_element_currents

    sa = model.arrays
    lay = model.layout
    nets = model.meta["networks"]
    node_names = [f"{nw['name']}.{n}" for nw in nets for n, _ in nw["nodes"]]
    el = [(f"{nw['name']}.{e[0]}", e[1]) for nw in nets for e in nw["elements"]]
    el_names = [e[0] for e in el]
    kinds = np.array([e[1] for e in el])
    nv = res.v[:, lay.node]
    ds = ds.assign_coords(network_node=("network_node", node_names), network_element=("network_element", el_names))
    ds["network_element_kind"] = (("network_element",), kinds.astype(str))
    ds["network_node_voltage"] = (
        ("time", "network_node"),
        nv,
        {"units": "V", "long_name": "circuit-network node voltage to ground"},
    )
    ev = np.zeros((res.t.size, len(el)))
    ground = np.zeros((res.t.size, 1))
    nvg = np.concatenate([nv, ground], axis=1)  # index -1: ground
    ev[:] = nvg[:, sa.circuit.el_a] - nvg[:, sa.circuit.el_b]
    cur = network_element_currents(res.t, res.x, res.v, res.a, sa)
    sw = np.flatnonzero(sa.circuit.el_kind == EL_SWITCH)
    if sw.size:
        # the switches' currents in each stored state's switch states (from the run's event log)
        state = switch_states(sa, res.switch_events, res.t)
        par = sa.circuit.el_par
        G = np.where(state[:, sw] > 0.5, 1.0 / par[sw, 0], par[sw, 1])
        cur[:, sw] = G * ev[:, sw]
        ds["network_switch_state"] = (
            ("time", "network_element"),
            state,
            {"units": "1", "long_name": "switch state, 1 closed, 0 open (switches; 0 for the other elements)"},
        )
    ds["network_element_voltage"] = (("time", "network_element"), ev, {"units": "V", "long_name": "v_a - v_b"})
    ds["network_element_current"] = (
        ("time", "network_element"),
        cur,
        {"units": "A", "long_name": "current from node a through the element to node b"},
    )
    pw_ = ev * cur
    ds["network_element_power"] = (
        ("time", "network_element"),
        pw_,
        {"units": "W", "long_name": "power absorbed by the element, (v_a - v_b) i"},
    )
    E = cumulative_trapezoid(pw_, res.t, axis=0, initial=0.0) if res.t.size > 1 else np.zeros_like(pw_)
    ds["network_element_energy"] = (
        ("time", "network_element"),
        E,
        {"units": "J", "long_name": "cumulative energy absorbed by the element (output samples, trapezoidal)"},
    )
    short = np.array([n.split(".", 1)[1] for n in el_names])
    load = ((kinds == "resistor") & (short == "load")) | (kinds == "constant_power_load")
    lost_r = (kinds == "resistor") & ~load
    for nm, mask, what in (
        ("energy_to_dc_loads", load, "delivered to the DC loads (resistors named load, constant-power loads)"),
        ("energy_lost_in_diodes", kinds == "diode", "dissipated in the diodes"),
        ("energy_lost_in_switches", kinds == "switch", "dissipated in the switches"),
        ("energy_lost_in_resistors", lost_r, "dissipated in the networks' other resistors"),
    ):
        ds[nm] = (("time",), E[:, mask].sum(axis=1), {"units": "J", "long_name": f"cumulative energy {what}"})
    caps = kinds == "capacitor"
    ds = ds.assign_coords(storage=("storage", [n for n, c in zip(el_names, caps) if c]))
    ds["storage_voltage"] = (
        ("time", "storage"),
        ev[:, caps],
        {"units": "V", "long_name": "voltage of each network capacitor"},
    )
    par = sa.circuit.el_par
    stored = 0.5 * par[caps, 0] * ev[:, caps] ** 2
    ind = kinds == "inductor"
    stored_l = 0.5 * par[ind, 0] * cur[:, ind] ** 2
    ds["network_stored_energy"] = (
        ("time",),
        stored.sum(axis=1) + stored_l.sum(axis=1),
        {"units": "J", "long_name": "energy in the networks' capacitors (1/2 C v^2) and inductors (1/2 L i^2)"},
    )
    return ds


def switch_states(sa, events, t) -> np.ndarray:
    """The state of every network element's switch (1 closed, 0 open; 0 for the other elements)
    at the times ``t`` of a run, from the model's initial states and the run's switching events
    (``DynamicResult.switch_events``; :mod:`piezowing.piezo.network`, "Switch"): an event at
    ``t_e`` holds from ``t_e`` on."""
    t = np.asarray(t, float)
    out = np.repeat(np.asarray(sa.circuit.sw_state, float)[None, :], t.size, axis=0)
    for te, k, s in np.asarray(events, float).reshape(-1, 3):
        out[t >= te * (1 - 1e-12), int(k)] = s
    return out


def _attr_value(val):
    """A metadata value as a netCDF attribute: numbers as numbers, strings as strings, sequences as
    1-D arrays; None and anything else as its JSON text."""
    if isinstance(val, np.ndarray) and val.ndim == 0:
        val = val.item()
    if isinstance(val, (bool, np.bool_)):
        return int(val)
    if isinstance(val, (int, float, np.integer, np.floating, str)):
        return val
    if isinstance(val, (list, tuple, np.ndarray)):
        arr = np.asarray(val)
        if arr.ndim == 1 and arr.size and arr.dtype.kind in "iuf":
            return arr
    return json.dumps(val)


#: the energy balance residual, relative to the energy exchanged, above which a run is flagged
#: (``attrs['energy_balance_ok'] = 0`` and an :class:`EnergyBalanceWarning`). Converged runs of
#: the built-in cases close to 1e-7 - 7e-3 (the 100 s limit cycle at its default step: 3.2e-3).
ENERGY_BALANCE_RTOL = 0.05
#: above this the residual is a large part of the energy exchanged: the command line exits 1.
#: The measure saturates at 1/2 when a damper's work is all created energy (that work counts
#: both in the residual and in the scale, with the conservative work that balances it), so the
#: limit sits well below it.
ENERGY_BALANCE_FAIL = 0.25


class EnergyBalanceWarning(UserWarning):
    """A dynamic run whose energy balance does not close to :data:`ENERGY_BALANCE_RTOL`."""


def energy_balance_relative(energy: np.ndarray, residual: np.ndarray) -> float:
    """max_t |residual| / (the largest energy the run exchanged).

    ``energy`` holds the columns of the energy output (T, U, E_el, W_ext, W_damp, E_loads, W_src,
    W_conservative): the scale is max_t of |W_ext| + |W_damp| + |E_loads| + |W_src| +
    |W_conservative|, the works of all the forces (the stored energies change by what these
    exchange, so a stored energy far above every work is itself a failed balance), bounded below
    by 1e-12 of the largest stored energy. The measure is ~1 when the balance is all residual (an
    absurd input) and ~0 when it closes; non-finite energies give inf."""
    if not (np.all(np.isfinite(energy)) and np.all(np.isfinite(residual))):
        return float("inf")
    stored = float(np.abs(energy[:, :3]).sum(axis=1).max())
    works = float(np.abs(energy[:, 3:]).sum(axis=1).max())
    scale = max(works, 1e-12 * stored)
    r = float(np.abs(residual).max())
    return r / scale if scale > 0 else (0.0 if r == 0 else float("inf"))


def check_energy_balance(ds: xr.Dataset, stacklevel: int = 2) -> bool:
    """Warn (:class:`EnergyBalanceWarning`) when a dynamic result's balance is flagged; True if it closes."""
    rel = float(ds.attrs.get("energy_balance_relative", np.nan))
    if rel > ENERGY_BALANCE_RTOL:
        warnings.warn(
            f"the energy balance does not close: its residual ({float(np.abs(ds['energy_balance_residual']).max()):.3g} J) "
            f"is {rel:.3g} of the energy exchanged (tolerance {ENERGY_BALANCE_RTOL}); a smaller time step "
            "or a check of the inputs is advised",
            EnergyBalanceWarning,
            stacklevel=stacklevel + 1,
        )
        return False
    return True


def rms_of(da: xr.DataArray, t_start_s: float | None = None, t_end_s: float | None = None) -> xr.DataArray:
    """Root mean square of a time series DataArray over [t_start_s, t_end_s] (trapezoidal in time)."""
    w = da.sel(time=slice(t_start_s, t_end_s))
    if w.sizes["time"] < 2:
        raise ValueError(f"the window [{t_start_s}, {t_end_s}] holds fewer than two samples of {da.name!r}")
    t = w["time"].values
    out = np.sqrt((w**2).integrate("time") / (t[-1] - t[0]))
    out.attrs["units"] = da.attrs.get("units", "")
    return out


def rms(ds: xr.Dataset, var: str = "voltage", t_start_s: float | None = None, t_end_s: float | None = None):
    """Root mean square of the variable ``var`` over [t_start_s, t_end_s] (trapezoidal in time)."""
    warn_if_incomplete(ds)
    return rms_of(ds[var], t_start_s, t_end_s)


def mean_power(ds: xr.Dataset, t_start_s: float | None = None, t_end_s: float | None = None) -> xr.DataArray:
    """Mean electrical power each port delivers to its circuit over [t_start_s, t_end_s] (W):
    the time average of ``v i`` (the ``power`` variable of a dynamic result), trapezoidal in time,
    ``int p dt / (t_end - t_start)`` over the output samples in the window.

    This is the harvested power papers report (for a resistor ``R``, ``V_rms^2 / R``), not the
    RMS of the instantaneous power. The total over ports is ``mean_power(ds).sum("port")``.
    Raises ``ValueError`` naming the reason when ``ds`` has no power time series or the window
    holds fewer than two samples."""
    warn_if_incomplete(ds)
    if "power" not in ds or "time" not in ds["power"].dims:
        raise ValueError("the result has no 'power' time series (mean power needs a dynamic result)")
    w = ds["power"].sel(time=slice(t_start_s, t_end_s))
    if w.sizes["time"] < 2:
        raise ValueError(f"the window [{t_start_s}, {t_end_s}] holds fewer than two samples of 'power'")
    t = w["time"].values
    out = w.integrate("time") / (t[-1] - t[0])
    out.name = "mean_power"
    out.attrs.update(
        {
            "units": "W",
            "long_name": f"mean electrical power over t = {t[0]:.6g} to {t[-1]:.6g} s "
            "(trapezoidal time average of v i)",
            "t_start_s": float(t[0]),
            "t_end_s": float(t[-1]),
        }
    )
    return out


class IncompleteResultWarning(UserWarning):
    """A result that a run, a sweep or a write did not finish (``attrs['complete'] == 0``)."""


def is_complete(ds: xr.Dataset) -> bool:
    """False when the dataset is marked incomplete (a stopped run or sweep)."""
    return bool(int(ds.attrs.get("complete", 1)))


def warn_if_incomplete(ds: xr.Dataset, stacklevel: int = 2) -> None:
    """Warn (:class:`IncompleteResultWarning`) when ``ds`` is an incomplete result."""
    if not is_complete(ds):
        warnings.warn(
            f"this result is incomplete ({ds.attrs.get('status', 'no reason recorded')}); "
            "it holds what was computed before the stop",
            IncompleteResultWarning,
            stacklevel=stacklevel + 1,
        )


def save(ds: xr.Dataset, path) -> Path:
    """Write ``ds`` to the netCDF file ``path`` atomically: a failed or interrupted write leaves
    any previous file of that name intact and no temporary file behind (:mod:`piezowing.output`)."""
    return write_atomic(path, ds.to_netcdf(engine="h5netcdf"))


def load(path) -> xr.Dataset:
    """Read a result written by :func:`save`; warns when it is marked incomplete."""
    ds = xr.load_dataset(path, engine="h5netcdf", phony_dims="access")
    warn_if_incomplete(ds)
    return ds
