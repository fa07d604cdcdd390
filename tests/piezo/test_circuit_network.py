"""Circuit networks (issue 29): the diode model, the full-bridge rectifier against the closed form
of the standard interface and against an independent SciPy integration of the same network,
the energy accounting, bad input, and the linear analyses that refuse nonlinear elements.

The bridge checks drive the network by a prescribed piezoelectric current ``I_0 sin(w t)`` (a
current source across the port capacitance ``C_p``): no beam is needed, the model's one beam
element carries no harvester. Closed form (Shu & Lien 2006, Smart Mater. Struct. 15, 1499, Eq. 13
with the weak-coupling current source; Guyomar et al. 2005, IEEE TUFFC 52, 584): with the DC
voltage ``V`` constant (a large storage capacitor), each half period the port voltage swings from
``-(V + 2 V_F)`` to ``V + 2 V_F`` (charge ``2 C_p (V + 2 V_F)``) before two diodes conduct, so of the
``2 I_0 / w`` the source delivers, ``2 I_0 / w - 2 C_p (V + 2 V_F)`` reaches the storage each
half period ``pi / w``:

    I_DC(V) = (2 / pi) (I_0 - w C_p (V + 2 V_F)),
    V_DC = R I_DC  =>  V_DC = R (2 I_0 - 4 w C_p V_F) / (pi + 2 w C_p R),
    P = V_DC^2 / R, maximal at R_opt = pi / (2 w C_p) (V_F = 0: P_max = I_0^2 / (2 pi w C_p)).

Run with ``-s`` for the measured numbers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import piezowing as pw
from piezowing.build import build_model
from piezowing.beam.section import sectional_mass_matrix
from piezowing.case import CaseError
from piezowing.kernels import network_element_currents
from piezowing.loads.signals import Sine
from piezowing.model import ModelBuilder
from piezowing.model.builder import NetElement
from piezowing.piezo.network import NetworkError, constant_power_current, diode_current
from piezowing.solvers.dynamic import simulate
from piezowing.solvers.genalpha import GeneralizedAlpha
from piezowing.solvers.settings import NewtonSettings

F_HZ = 50.0
W = 2 * math.pi * F_HZ
I0 = 1e-4  # A, piezoelectric current amplitude
CP = 50e-9  # F, port capacitance
DIODE = (0.3, 1.0, 1e-9, 1e-6)  # V_f, R_on, G_off, V_s (the case file's defaults)


def i_dc(V, vf=DIODE[0]):
    return 2.0 / math.pi * (I0 - W * CP * (V + 2 * vf))


def bridge(Cs, RL, v0=0.0, diode=DIODE):
    mb = ModelBuilder()
    mb.add_segment(1, 0.1, np.diag([1e6, 1.0, 1.0, 1.0]), sectional_mass_matrix(0.1, 0, 0, 1e-6, 1e-6, 1e-6))
    els = [
        NetElement("I", "current_source", ("p", "n"), signal=Sine(I0, F_HZ)),
        NetElement("Cp", "capacitor", ("p", "n"), (CP, 0.0)),
        NetElement("D1", "diode", ("p", "dc"), diode),
        NetElement("D2", "diode", ("n", "dc"), diode),
        NetElement("D3", "diode", ("ground", "p"), diode),
        NetElement("D4", "diode", ("ground", "n"), diode),
        NetElement("Cs", "capacitor", ("dc", "ground"), (Cs, v0)),
        NetElement("RL", "resistor", ("dc", "ground"), (RL,)),
    ]
    mb.add_network("bridge", ["p", "n", "dc"], els)
    return mb.build().arrays


DEFAULT_NEWTON = NewtonSettings()


def run(sa, t_end, steps_per_period=200, newton=DEFAULT_NEWTON):
    lay = sa.layout
    v0 = lay.zeros()
    v0[lay.node] = sa.circuit.node_v0
    res = simulate(sa, lay.zeros(), v0, t_end, GeneralizedAlpha(1.0 / F_HZ / steps_per_period, 0.9), newton)
    assert res.complete, res.message
    return res


def test_diode_and_constant_power_load_models():
    vf, ron, goff, vs = 0.3, 2.0, 1e-8, 0.01
    u = np.linspace(-1.0, 1.0, 2001)
    i = np.array([diode_current(x, vf, ron, goff, vs)[0] for x in u])
    g = np.array([diode_current(x, vf, ron, goff, vs)[1] for x in u])
    assert diode_current(0.0, vf, ron, goff, vs)[0] == 0.0  # exact: V_f >= V_s puts 0 V below the corner
    assert np.all(u * i >= 0.0)  # passive everywhere (exact sign)
    assert np.all(np.diff(i) > 0)  # increasing (exact)
    far = u > vf + vs
    assert np.allclose(
        i[far], goff * u[far] + (u[far] - vf) / ron, rtol=1e-12, atol=0
    )  # linear above the corner (round-off)
    fd = np.gradient(i, u)
    assert (
        np.abs(g[1:-1] - fd[1:-1]).max() < 0.03 / ron
    )  # slope: central differences on a 1 mV grid err by <= h / (4 V_s R_on) at the corner's ends
    # constant-power load: P/u above the cut-off, nothing below, a smooth join
    P, vc, vw = 1e-3, 2.0, 0.1
    assert constant_power_current(1.5, P, vc, vw)[0] == 0.0  # off below V_cut - V_w (exact)
    assert constant_power_current(3.0, P, vc, vw)[0] == pytest.approx(P / 3.0, rel=1e-15)  # P / u above (round-off)
    uu = np.linspace(1.8, 2.2, 4001)
    ii = np.array([constant_power_current(x, P, vc, vw)[0] for x in uu])
    gg = np.array([constant_power_current(x, P, vc, vw)[1] for x in uu])
    assert np.allclose(gg[1:-1], np.gradient(ii, uu)[1:-1], atol=2e-5)  # slope consistent (0.1 mV grid)


@pytest.mark.parametrize("V", [1.0, 2.5])
def test_bridge_dc_current_at_a_held_voltage_matches_the_closed_form(V):
    """A storage capacitor so large that its voltage stays at V: the average current it and the
    load receive is I_DC(V) of the standard interface."""
    Cs, RL = 1e-3, 1e5
    sa = bridge(Cs, RL, v0=V)
    T = 1.0 / F_HZ
    res = run(sa, 6 * T)
    lay = sa.layout
    vdc = res.v[:, lay.node_start + 2]
    k0 = np.searchsorted(res.t, 2 * T - 1e-12)  # after the first two periods (start-up of the port voltage)
    t, v = res.t[k0:], vdc[k0:]
    I_meas = Cs * (v[-1] - v[0]) / (t[-1] - t[0]) + np.trapezoid(v, t) / (t[-1] - t[0]) / RL
    I_th = i_dc(V)
    print(
        f"V = {V} V: I_DC measured {I_meas * 1e6:.4f} uA, closed form {I_th * 1e6:.4f} uA, "
        f"ratio {I_meas / I_th:.5f}, iterations/step {res.newton_iterations / res.steps:.2f}"
    )
    assert (
        abs(vdc.max() - vdc.min()) < 1e-2 * V
    )  # the storage voltage is held within 1 % (net charge over 6 periods / 1 mF)
    assert I_meas == pytest.approx(
        I_th, rel=0.01
    )  # 1 %: time step T/200 resolves the conduction onset to ~0.5 % of a half period


def _bridge_reference(Cs, RL, t_end, diode):
    """The same network integrated by SciPy (Radau, small steps): the port voltage u = e_p - e_n
    and e_dc are the states, the common mode of p and n (held by the diodes' leakage alone while
    none conducts) is solved from the sum of the two nodes' current balances."""
    vf, ron, goff, vs = diode

    def idio(x):
        z = x - vf
        if z <= -vs:
            return goff * x
        if z >= vs:
            return goff * x + z / ron
        return goff * x + (z + vs) ** 2 / (4 * vs * ron)

    def cm_of(u, edc):
        f = lambda c: idio(c + u / 2 - edc) + idio(c - u / 2 - edc) - idio(-(c + u / 2)) - idio(-(c - u / 2))  # noqa: E731
        return brentq(f, -100.0, 100.0, xtol=1e-14)

    def rhs(t, y):
        u, edc = y
        c = cm_of(u, edc)
        ep, en = c + u / 2, c - u / 2
        i1, i2 = idio(ep - edc), idio(en - edc)
        du = (I0 * math.sin(W * t) - i1 + idio(-ep)) / CP
        de = (i1 + i2 - edc / RL) / Cs
        return [du, de]

    T = 1.0 / F_HZ
    return solve_ivp(
        rhs, (0.0, t_end), [0.0, 0.0], method="Radau", max_step=T / 2000, rtol=1e-9, atol=1e-12, dense_output=True
    )


def test_bridge_charging_matches_an_independent_scipy_integration():
    diode = (0.3, 1.0, 1e-9, 1e-3)  # a corner the SciPy integrator can step through
    Cs, RL = 2e-6, 1e5
    T = 1.0 / F_HZ
    t_end = 5 * T
    ref = _bridge_reference(Cs, RL, t_end, diode)
    assert ref.success
    sa = bridge(Cs, RL, diode=diode)
    res = run(sa, t_end, steps_per_period=400)
    lay = sa.layout
    vdc = res.v[:, lay.node_start + 2]
    v_ref = ref.sol(res.t)[1]
    err = np.abs(vdc - v_ref).max() / np.abs(v_ref).max()
    u = res.v[:, lay.node_start] - res.v[:, lay.node_start + 1]
    err_u = np.abs(u - ref.sol(res.t)[0]).max() / np.abs(ref.sol(res.t)[0]).max()
    print(
        f"storage voltage after 5 periods {vdc[-1]:.5f} V (SciPy {v_ref[-1]:.5f} V); max relative difference "
        f"{err:.2e} (storage), {err_u:.2e} (port); iterations/step {res.newton_iterations / res.steps:.2f}, "
        f"refreshes {res.tangent_refreshes}"
    )
    assert err < 0.01  # 1 %: T/400 steps place each conduction onset within half a step (measured ~0.3 %)
    assert err_u < 0.02  # 2 %: the port voltage's corners at the onsets carry the largest timing error


def test_bridge_energy_balance_closes_with_the_network_terms():
    sa = bridge(2e-6, 1e5)
    res = run(sa, 0.2)
    e = res.energy
    stored = e[:, 0] + e[:, 1] + e[:, 2]
    bal = (stored - stored[0]) - (e[:, 3] - e[:, 4] - e[:, 5] + e[:, 6])
    print(
        f"source work {e[-1, 6]:.4e} J, dissipated {e[-1, 5]:.4e} J, stored {e[-1, 2]:.4e} J, "
        f"residual {np.abs(bal).max():.2e} J"
    )
    assert e[-1, 6] > 0
    assert (
        np.abs(bal).max() < 5e-3 * e[-1, 6]
    )  # 0.5 % of the harvested energy (issue 29): trapezoidal quadrature of the powers
    # the element currents add up at each node (Kirchhoff)
    cur = network_element_currents(res.t, res.x, res.v, res.a, sa)
    dc = cur[:, 2] + cur[:, 3] - cur[:, 6] - cur[:, 7]  # D1 + D2 into dc, storage and load out of it
    assert (
        np.abs(dc).max() < 2e-3 * I0
    )  # Newton's tolerance on the node voltages (1e-7 V) times the diodes' 1 S: ~1e-7 A


def test_smoothing_voltage_effect_on_the_dc_voltage():
    """The regularization's parameter: V_DC at a held-start steady state for corner half-widths
    1e-2 ... 1e-6 V (docs/validation.md)."""
    Cs, RL = 2e-6, 1e5
    V_th = RL * (2 * I0 - 4 * W * CP * DIODE[0]) / (math.pi + 2 * W * CP * RL)
    out = {}
    for vs in (1e-2, 1e-4, 1e-6):
        sa = bridge(Cs, RL, v0=V_th, diode=(0.3, 1.0, 1e-9, vs))
        res = run(sa, 0.3)
        vdc = res.v[:, sa.layout.node_start + 2]
        out[vs] = (vdc[-200:].mean(), res.newton_iterations / res.steps)
    for vs, (v, it) in out.items():
        print(
            f"V_s = {vs:g} V: V_DC {v:.5f} V ({v / V_th - 1:+.3%} from the ideal-diode closed form), {it:.2f} iterations/step"
        )
    assert out[1e-4][0] == pytest.approx(out[1e-6][0], rel=1e-3)  # below 1e-4 V the corner no longer matters
    assert out[1e-6][0] == pytest.approx(
        V_th, rel=0.02
    )  # 2 %: ripple (I_DC T / 2 Cs ~ 2 % of V) and the start transient


# ------------------------------------------------------------------------------------------
# bad input
# ------------------------------------------------------------------------------------------
def _builder():
    mb = ModelBuilder()
    mb.add_segment(1, 0.1, np.diag([1e6, 1.0, 1.0, 1.0]), sectional_mass_matrix(0.1, 0, 0, 1e-6, 1e-6, 1e-6))
    return mb


@pytest.mark.parametrize(
    "els, match",
    [
        ([NetElement("C1", "capacitor", ("a", "ground"), (1e-6, 0.0))], "node 'a' has no DC path to ground"),
        (
            [NetElement("R1", "resistor", ("a", "ground"), (1e3,)), NetElement("R2", "resistor", ("b", "c"), (1e3,))],
            "floating sub-network",
        ),
        ([NetElement("R1", "resistor", ("a", "x"), (1e3,))], "element 'R1': node 'x' is not a node"),
        (
            [NetElement("D1", "diode", ("a", "ground"), (0.3, -1.0, 1e-9, 1e-6))],
            "element 'D1': on_resistance_ohm must be",
        ),
        ([NetElement("D1", "diode", ("a", "ground"), (0.3, 1.0, 1e-9, 0.5))], "element 'D1': forward_voltage_V"),
    ],
)
def test_bad_networks_name_the_element_and_the_reason(els, match):
    mb = _builder()
    nodes = sorted({n for e in els for n in e.nodes if n not in ("ground", "x")})
    with pytest.raises(NetworkError, match=match):
        mb.add_network("net", nodes, els)


def _shaker_case(**circuit):
    base = pw.load_case("qp40n_shaker_50hz_100kohm").model_dump(mode="json", exclude_none=True)
    base["circuits"] = [circuit]
    return base


BRIDGE = dict(kind="full_bridge", storage_capacitance_F=1e-6, load_resistance_ohm=1e5)


def test_case_errors_name_the_element():
    d = _shaker_case(
        kind="network",
        nodes=["a"],
        elements=[
            dict(name="h", kind="harvester", harvesters=["qp40n"], nodes=["a", "ground"]),
            dict(name="C1", kind="capacitor", capacitance_F=1e-6, nodes=["a", "ground"]),
        ],
    )
    with pytest.raises(CaseError, match="node 'a' has no DC path to ground"):
        build_model(pw.load_case(d))
    d = _shaker_case(**{**BRIDGE, "diode": {"on_resistance_ohm": -1.0}})
    with pytest.raises(CaseError, match="on_resistance_ohm"):
        pw.load_case(d)
    d = _shaker_case(
        kind="network", nodes=["a"], elements=[dict(name="R", kind="resistor", resistance_ohm=1.0, nodes=["a", "b"])]
    )
    with pytest.raises(CaseError, match="node 'b', which is not a node of the network"):
        pw.load_case(d)


@pytest.mark.parametrize(
    "analysis",
    [
        dict(kind="modal", n_modes=2),
        dict(
            kind="frequency_response",
            frequency_hz=[10.0, 20.0],
            input=dict(kind="base_acceleration", direction=[0, 0, 1]),
        ),
    ],
)
def test_linear_analyses_refuse_nonlinear_circuit_elements(analysis):
    d = _shaker_case(**BRIDGE)
    d["analysis"] = analysis
    with pytest.raises(CaseError, match=r"circuits\[0\] \(a full_bridge: its diode 'D1'\).*not linear"):
        pw.load_case(d)


def test_full_bridge_case_runs_and_reports_the_network():
    d = _shaker_case(**BRIDGE)
    d["analysis"] = {**d["analysis"], "t_end_s": 0.1}
    d["analysis"].pop("steady_state", None)
    ds = pw.run(pw.load_case(d))
    assert ds.attrs["complete"] == 1
    for nm in (
        "network_node_voltage",
        "storage_voltage",
        "energy_to_dc_loads",
        "energy_lost_in_diodes",
        "network_element_current",
        "network_stored_energy",
    ):
        assert nm in ds, nm
    assert list(ds["network_node"].values) == ["bridge.p", "bridge.n", "bridge.dc"]
    assert ds["storage_voltage"].attrs["units"] == "V"
    h = float(ds["harvested_energy"].isel(time=-1).sum())
    parts = float(ds["energy_to_dc_loads"][-1] + ds["energy_lost_in_diodes"][-1] + ds["network_stored_energy"][-1])
    print(
        f"harvested {h:.4e} J = load {float(ds['energy_to_dc_loads'][-1]):.4e} + diodes "
        f"{float(ds['energy_lost_in_diodes'][-1]):.4e} + stored {float(ds['network_stored_energy'][-1]):.4e} "
        f"(sum {parts:.4e}); energy_balance_relative {ds.attrs['energy_balance_relative']:.2e}"
    )
    assert parts == pytest.approx(
        h, rel=0.02
    )  # 2 %: both from output samples by the trapezoidal rule; the port's own 1/2 C_p v^2 is not in parts
    assert ds.attrs["energy_balance_relative"] < 5e-3  # the whole model's balance closes with the network terms


@pytest.mark.parametrize(
    "case_edit, match",
    [
        (
            dict(
                kind="network",
                nodes=["a"],
                elements=[dict(name="h", kind="harvester", harvesters=["qp40n"], nodes=["a", "ground"])],
            ),
            "no DC path to ground",
        ),
        ({**BRIDGE, "diode": {"forward_voltage_V": -0.3}}, "forward_voltage_V"),
    ],
)
def test_cli_exits_2_on_a_bad_network(tmp_path, case_edit, match):
    import yaml
    from typer.testing import CliRunner

    from piezowing import cli

    d = _shaker_case(**case_edit)
    d["analysis"]["t_end_s"] = 0.001
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(d))
    r = CliRunner().invoke(cli.app, ["run", str(path), "-o", str(tmp_path / "out.nc")])
    assert r.exit_code == 2, r.output
    assert match in r.output


@pytest.mark.parametrize("steps_per_period", [4000, 16000])
def test_bridge_with_the_default_corner_converges_at_small_steps(steps_per_period):
    """The default 1 uV corner at steps of 5 and 1.25 us (it failed Newton at the diodes' onsets:
    the node-voltage difference steps of the tangent, ~2e-10 V s / dt, spanned the corner, and
    an update from one side of it overshot across it; docs/theory.md, "Newton at a diode's
    corner"). Two half periods: both pairs of diodes start and stop conducting."""
    sa = bridge(2e-6, 1e5)
    res = run(sa, 1.0 / F_HZ, steps_per_period=steps_per_period)
    e = res.energy
    stored = e[:, 0] + e[:, 1] + e[:, 2]
    bal = (stored - stored[0]) - (e[:, 3] - e[:, 4] - e[:, 5] + e[:, 6])
    print(f"{steps_per_period} steps/period: {res.newton_iterations / res.steps:.2f} iterations/step")
    assert res.complete  # the whole period (run() asserts it too)
    assert np.abs(bal).max() < 5e-3 * e[-1, 6]  # 0.5 % of the harvested energy (issue 29), as above
    assert res.newton_iterations < 4 * res.steps  # the corners cost a few iterations, not a retry per step
