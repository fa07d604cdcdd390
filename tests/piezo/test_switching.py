"""Switching interfaces (issue 29): the switch element, the location of switching instants within
a step, parallel SSHI against an independent SciPy integration and against the closed form of the
literature, the energy balance with the switch losses, and bad input.

The network is driven by a prescribed piezoelectric current ``I_0 sin(w t + phi)`` (a current
source across the port capacitance ``C_p``; no beam harvester), as in test_circuit_network.py.
Parallel SSHI (Guyomar et al. 2005, IEEE TUFFC 52, 584; Lefeuvre et al. 2006, J. Intell. Mater.
Syst. Struct. 17, 1185 (weak coupling, current-source model)): a switch and an inductor ``L``
across the port close at each extremum of the charge (the source current's zero) and open after
half an electrical oscillation, when the loop current is back to zero; the voltage is then
inverted, ``V -> -gamma V`` with ``gamma = exp(-pi / (2 Q))``, ``Q = sqrt(L / C_p) / R``, for
``Q >> 1`` (exactly ``exp(-pi zeta / sqrt(1 - zeta^2))``, ``zeta = 1 / (2 Q)``, for the R-L-C loop
alone). With a full bridge holding the DC voltage ``V`` (drop ``V_F`` per diode), each half period
the port swings from ``-gamma (V + 2 V_F)`` to ``-(V + 2 V_F)`` before two diodes conduct, so

    I_DC(V) = (2 I_0 - w C_p (1 - gamma) (V + 2 V_F)) / pi,

(Guyomar 2005 Eq. 19-21 with V_F = 0: P_max = I_0^2 / (pi w C_p (1 - gamma)) at
R_opt = pi / (w C_p (1 - gamma)), a gain 2 / (1 - gamma) over the standard interface's
I_0^2 / (2 pi w C_p)). Run with ``-s`` for the measured numbers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from piezowing.beam.section import sectional_mass_matrix
from piezowing.loads.signals import Sine
from piezowing.model import ModelBuilder
from piezowing.model.builder import NetElement
from piezowing.piezo.network import NetworkError
from piezowing.solvers.dynamic import simulate
from piezowing.solvers.genalpha import GeneralizedAlpha

F_HZ = 50.0
W = 2 * math.pi * F_HZ
I0 = 1e-4  # A
CP = 50e-9  # F
PHI = 0.3  # rad: the source's zeros fall between the step grids' points
L_H = 1.0  # H: half an L-C oscillation pi sqrt(L C_p) = 0.70 ms, 1/28 of the mechanical period
RON = 100.0  # ohm: Q = sqrt(L / C_p) / R_on = 44.7
GOFF = 1e-9
RL = 1e5
# V_f, R_on, G_off, V_s: a 1 mV corner (the case file's 1 uV corner makes Newton fail at the
# diodes' onset at these steps of 5 us and below, with or without a switch: see test_circuit_network's
# bridge, which fails the same way at 1.25 us)
DIODE = (0.3, 1.0, 1e-9, 1e-3)


def _builder():
    mb = ModelBuilder()
    mb.add_segment(1, 0.1, np.diag([1e6, 1.0, 1.0, 1.0]), sectional_mass_matrix(0.1, 0, 0, 1e-6, 1e-6, 1e-6))
    return mb


def sshi_ac(ron=RON, L=L_H, rl=RL):
    """Parallel SSHI on a resistive (AC) load: source, C_p, R_L and the switch + inductor across p."""
    mb = _builder()
    els = [
        NetElement("I", "current_source", ("p", "ground"), signal=Sine(I0, F_HZ, PHI)),
        NetElement("Cp", "capacitor", ("p", "ground"), (CP, 0.0)),
        NetElement("RL", "resistor", ("p", "ground"), (rl,)),
        NetElement("S", "switch", ("p", "m"), (ron, GOFF), control="I"),
        NetElement("L", "inductor", ("m", "ground"), (L,)),
    ]
    mb.add_network("sshi", ["p", "m"], els)
    return mb.build().arrays


def sshi_bridge(Cs, v0, ron=RON, L=L_H, diode=DIODE, goff=GOFF):
    """Parallel SSHI with a full bridge into a storage capacitor and a resistive DC load."""
    mb = _builder()
    els = [
        NetElement("I", "current_source", ("p", "n"), signal=Sine(I0, F_HZ, PHI)),
        NetElement("Cp", "capacitor", ("p", "n"), (CP, 0.0)),
        NetElement("S", "switch", ("p", "m"), (ron, goff), control="I"),
        NetElement("L", "inductor", ("m", "n"), (L,)),
        NetElement("D1", "diode", ("p", "dc"), diode),
        NetElement("D2", "diode", ("n", "dc"), diode),
        NetElement("D3", "diode", ("ground", "p"), diode),
        NetElement("D4", "diode", ("ground", "n"), diode),
        NetElement("Cs", "capacitor", ("dc", "ground"), (Cs, v0)),
        NetElement("RL", "resistor", ("dc", "ground"), (RL,)),
    ]
    mb.add_network("sshi", ["p", "n", "m", "dc"], els)
    return mb.build().arrays


def run(sa, t_end, steps_per_period, rho=0.9):
    lay = sa.layout
    v0 = lay.zeros()
    v0[lay.node] = sa.circuit.node_v0
    res = simulate(sa, lay.zeros(), v0, t_end, GeneralizedAlpha(1.0 / F_HZ / steps_per_period, rho))
    assert res.complete, res.message
    return res, res.switch_events


def _reference_ac(t_end):
    """solve_ivp (Radau, rtol 1e-10) of the same network with its own event detection: open, the
    state is v_p (the open switch's G_off leak kept, the inductor's current G_off v_p neglected:
    ~5e-9 A); closed, (v_p, i_L) with L di/dt = v_p - R_on i_L. Returns the switching times and
    the energy dissipated in R_L."""

    def src(t):
        return I0 * math.sin(W * t + PHI)

    def f_open(t, y):
        return [(src(t) - y[0] / RL - GOFF * y[0]) / CP, y[0] ** 2 / RL]

    def f_closed(t, y):
        return [(src(t) - y[0] / RL - y[1]) / CP, (y[0] - RON * y[1]) / L_H, y[0] ** 2 / RL]

    def ev_close(t, y):
        return src(t)

    ev_close.terminal = True

    def ev_open(t, y):
        return y[1]

    ev_open.terminal = True
    ev_open.direction = 0
    t, v, E = 0.0, 0.0, 0.0
    times = []
    opts = dict(method="Radau", rtol=1e-10, atol=1e-14, max_step=2e-5)
    while t < t_end:
        s = solve_ivp(f_open, (t, t_end), [v, E], events=ev_close, **opts)
        if s.status != 1:
            E = s.y[1, -1]
            break
        t = s.t_events[0][0] + 1e-12
        v, E = s.y_events[0][0]
        times.append(t)
        # the current starts at zero: the open event is the next zero, after a quarter of the oscillation
        q = 0.25 * math.pi * math.sqrt(L_H * CP)
        s1 = solve_ivp(f_closed, (t, t + q), [v, 0.0, E], **opts)
        s2 = solve_ivp(f_closed, (s1.t[-1], t_end), s1.y[:, -1], events=ev_open, **opts)
        if s2.status != 1:
            E = s2.y[2, -1]
            break
        t = s2.t_events[0][0]
        v, _, E = s2.y_events[0][0]
        times.append(t)
    return np.array(times), E


def _dissipated_in(res, sa, name_index):
    """Energy (J) dissipated in a resistor element over the run (trapezoid of the stored states)."""
    lay = sa.layout
    a = sa.circuit.el_a[name_index]
    u = res.v[:, lay.node_start + a]
    p = u**2 / sa.circuit.el_par[name_index, 0]
    return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(res.t)))


T_END = 0.025  # s: two inversions (closings at the source's zeros 8.0 ms and 18.0 ms after phi)


def test_parallel_sshi_matches_an_independent_scipy_integration_and_converges():
    """The switching times and the energy dissipated in R_L (the harvested energy) against
    solve_ivp's, as the step halves from 10 us to 0.625 us, and the orders of their errors."""
    t_ref, E_ref = _reference_ac(T_END)
    errs_t, errs_e = [], []
    for spp in (2000, 4000, 8000, 16000, 32000):
        sa = sshi_ac()
        res, log = run(sa, T_END, spp)
        assert log.shape[0] == t_ref.shape[0]  # the same events: close, open, close, open
        assert np.array_equal(log[:, 2], [1.0, 0.0] * (log.shape[0] // 2))
        E = _dissipated_in(res, sa, 2)
        errs_t.append(np.abs(log[:, 0] - t_ref).max())
        errs_e.append(abs(E - E_ref) / E_ref)
        print(f"spp {spp}: switching-time error {errs_t[-1]:.3e} s, energy error {errs_e[-1]:.3e} ({res.wall_s:.2f} s)")
    # switching time: 2000-16000 steps per period (at 32000 the error, ~1e-12 s, is the reference's)
    ot = np.log2(np.array(errs_t[:3]) / np.array(errs_t[1:4]))
    # energy: 4000-32000 (at 2000, 70 steps per inversion, it is not yet asymptotic)
    oe = np.log2(np.array(errs_e[1:4]) / np.array(errs_e[2:5]))
    print("orders: switching time", ot.round(2), "energy", oe.round(2))
    # the secant location (O(h^2)), the generalized-alpha parts (second order) and the
    # backward-Euler restart after each instant (one step, O(h^2) locally): second order
    # (measured 1.93, 2.15, 2.79); 1.7 leaves room for the reference's own error
    assert ot.min() > 1.7
    # the energy (the trapezoid of the stored powers, second order too; measured 2.05-2.2)
    assert oe.min() > 1.8
    # at 4000 steps per period (h = 5 us, 140 steps per inversion): the instants within 0.1 us
    # (measured 3.2e-8 s), the energy within 3e-4 (measured 1.5e-4)
    assert errs_t[1] < 1e-7
    assert errs_e[1] < 3e-4


def test_inversion_factor_matches_the_closed_form():
    """gamma = -V_after / V_before at each inversion (parallel SSHI on the AC load) against
    exp(-pi / (2 Q)) of Guyomar et al. 2005 (Eq. 9) and the exact R-L-C value."""
    for ron in (100.0, 1000.0):
        sa = sshi_ac(ron=ron, rl=1e9)  # the R-L-C loop alone: R_L C_p = 50 s >> the inversion
        res, log = run(sa, T_END, 8000)
        lay = sa.layout
        vp = res.v[:, lay.node_start]
        g = []
        for tc, to in zip(log[0::2, 0], log[1::2, 0]):
            vb = np.interp(tc, res.t, vp)
            va = np.interp(to, res.t, vp)
            g.append(-va / vb)
        Q = math.sqrt(L_H / CP) / ron
        zeta = 1 / (2 * Q)
        exact = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
        print(
            f"R_on {ron}: Q {Q:.2f}, gamma {np.round(g, 5)}, exp(-pi/2Q) {math.exp(-math.pi / (2 * Q)):.5f}, exact {exact:.5f}"
        )
        # the source and R_L act during the 0.7 ms inversion too (the closed form neglects them):
        # within 0.01 of the R-L-C value
        assert np.allclose(g, exact, atol=0.01)
        # and of exp(-pi / (2 Q)) (its departure from the exact value is ~zeta^2 pi / 2)
        assert np.allclose(g, math.exp(-math.pi / (2 * Q)), atol=0.012)


@pytest.mark.parametrize("V", [4.0, 8.0])
def test_sshi_bridge_dc_current_at_a_held_voltage_matches_the_closed_form(V):
    """The DC current into a storage held at V (a large capacitor, 1 mF: it moves < 1 %) against
    (2 I_0 - w C_p (1 - gamma) (V + 2 V_F)) / pi with the measured gamma (Guyomar 2005)."""
    sa = sshi_bridge(1e-3, V)
    n_per = 4
    res, log = run(sa, n_per / F_HZ, 4000)
    lay = sa.layout
    vdc = res.v[:, lay.node_start + 3]
    t = res.t
    keep = t >= 1 / F_HZ  # after the first inversion
    Cs = 1e-3
    # DC current delivered = C_s dV/dt + V / R_L, averaged over whole periods
    i_avg = Cs * (vdc[-1] - vdc[keep][0]) / (t[-1] - t[keep][0]) + np.mean(vdc[keep]) / RL
    Q = math.sqrt(L_H / CP) / RON
    gamma = math.exp(-math.pi / (2 * Q) / math.sqrt(1 - 1 / (4 * Q * Q)))
    Vm = float(np.mean(vdc[keep]))
    closed = (2 * I0 - W * CP * (1 - gamma) * (Vm + 2 * DIODE[0])) / math.pi
    std = 2 / math.pi * (I0 - W * CP * (Vm + 2 * DIODE[0]))
    print(f"V {Vm:.3f}: I_DC {i_avg:.4e} A, closed form {closed:.4e} A (standard interface {std:.4e} A)")
    # the inversion loses (1 - gamma) of the swing; the bridge's diodes conduct through their
    # 1 ohm and the rounded corner (a few mV), and the source acts during the inversion: 2 %
    assert i_avg == pytest.approx(closed, rel=0.02)
    assert i_avg > 1.5 * std  # the SSHI gain over the standard interface at the same voltage


def test_energy_balance_closes_with_the_switch_losses():
    """The run's energy balance (the energy output's columns) with the switch's dissipation in
    it: stored energy + absorbed = source work, to 0.5 % of the energy exchanged (issue 29)."""
    sa = sshi_ac()
    res, log = run(sa, T_END, 4000)
    e = res.energy
    stored = e[:, 2]
    resid = stored - stored[0] + e[:, 5] - e[:, 6]
    rel = np.abs(resid).max() / np.abs(e[:, 6]).max()
    print(f"energy balance residual {rel:.2e} of the source work")
    assert rel < 5e-3


def test_bad_switches_name_the_element_and_the_reason():
    def net(**kw):
        mb = _builder()
        sw = dict(name="S", kind="switch", nodes=("p", "m"), par=(RON, GOFF), control="I")
        sw.update(kw)
        els = [
            NetElement("I", "current_source", ("p", "ground"), signal=Sine(I0, F_HZ)),
            NetElement("Cp", "capacitor", ("p", "ground"), (CP, 0.0)),
            NetElement("RL", "resistor", ("p", "ground"), (RL,)),
            NetElement(**sw),
            NetElement("L", "inductor", ("m", "ground"), (L_H,)),
        ]
        mb.add_network("sshi", ["p", "m"], els)

    with pytest.raises(NetworkError, match=r"element 'S'.*on_resistance_ohm must be finite and > 0"):
        net(par=(0.0, GOFF))
    with pytest.raises(NetworkError, match=r"element 'S'.*off_conductance_S must be > 0"):
        net(par=(RON, 0.0))
    with pytest.raises(NetworkError, match=r"element 'S'.*control 'X' is not an element"):
        net(control="X")
    with pytest.raises(NetworkError, match=r"element 'S'.*control 'RL' is a resistor"):
        net(control="RL")
    with pytest.raises(NetworkError, match=r"element 'S'.*opens_on 'Q' is not an element"):
        net(opens_on="Q")
    with pytest.raises(NetworkError, match=r"element 'S'.*needs its control"):
        net(control=None)


# ---------------------------------------------------------------------------------------------
# the case file: the SSHI interfaces on the shaker case (its harvester on a beam)


def _shaker_case(**circuit):
    import piezowing as pw

    base = pw.load_case("qp40n_shaker_50hz_100kohm").model_dump(mode="json", exclude_none=True)
    base["circuits"] = [circuit]
    return base


SSHI = dict(
    kind="parallel_sshi",
    storage_capacitance_F=1e-6,
    load_resistance_ohm=1e5,
    inductance_H=1.0,  # half an oscillation with the harvester's capacitance: ~1 ms, 50 steps of 20 us
    switch_on_resistance_ohm=10.0,
    diode=dict(smoothing_V=1e-3),  # a 1 mV corner (see DIODE)
)


NET = dict(
    kind="network",
    name="sshi",
    nodes=["p", "m"],
    elements=[
        dict(name="h", kind="harvester", harvesters=["qp40n"], nodes=["p", "ground"]),
        dict(name="R", kind="resistor", resistance_ohm=1e5, nodes=["p", "ground"]),
        dict(name="S", kind="switch", on_resistance_ohm=10.0, control="h", nodes=["p", "m"]),
        dict(name="L", kind="inductor", inductance_H=1.0, nodes=["m", "ground"]),
    ],
)


def test_switch_network_case_runs_and_reports_the_switch():
    """The shaker case (its harvester on the beam) with parallel SSHI on its 100 kOhm load: the
    switch closes at the harvester's current zeros (twice per 50 Hz period) and its losses join
    the results and the whole model's energy balance."""
    import piezowing as pw

    d = _shaker_case(**NET)
    d["analysis"] = {**d["analysis"], "t_end_s": 0.1, "dt_s": 2e-5}
    d["analysis"].pop("steady_state", None)
    ds = pw.run(pw.load_case(d))
    assert ds.attrs["complete"] == 1, ds.attrs["status"]
    assert "energy_lost_in_switches" in ds and "network_switch_state" in ds
    state = ds["network_switch_state"].sel(network_element="sshi.S").values
    closings = int(np.count_nonzero(np.diff(state) > 0))
    e_sw = float(ds["energy_lost_in_switches"][-1])
    print(
        f"{closings} closings in 0.1 s, switch {e_sw:.4e} J, resistors "
        f"{float(ds['energy_lost_in_resistors'][-1]):.4e} J, balance {ds.attrs['energy_balance_relative']:.2e}"
    )
    # two extrema per period of the 50 Hz motion, and those of the start (the motion builds from rest)
    assert 9 <= closings <= 14
    assert e_sw > 0  # R_on dissipates while closed
    assert ds.attrs["energy_balance_relative"] < 5e-3  # the model's balance with the switch in it (issue 29)


@pytest.mark.parametrize("kind", ["parallel_sshi", "series_sshi"])
def test_sshi_forms_expand_into_their_networks(kind):
    """The convenience forms: the full bridge with the switch and inductor where the papers put
    them, the switch watching the harvester; they build into a model."""
    import piezowing as pw
    from piezowing.build import build_model

    case = pw.load_case(_shaker_case(**{**SSHI, "kind": kind}))
    net = case.circuits[0].network(["qp40n"])
    els = {el.name: el for el in net.elements}
    assert els["S"].kind == "switch" and els["S"].control == "piezo"
    assert els["S"].nodes == ("p", "m")
    if kind == "parallel_sshi":
        assert els["L"].nodes == ("m", "n") and els["D1"].nodes == ("p", "dc")  # across the harvester
    else:
        assert els["L"].nodes == ("m", "q") and els["D1"].nodes == ("q", "dc")  # in series with the bridge
    model = build_model(case)
    kinds = [e[1] for e in model.meta["networks"][0]["elements"]]
    assert kinds.count("switch") == 1 and kinds.count("diode") == 4


def test_case_switch_errors_and_linear_analyses_refuse_switches():
    import piezowing as pw
    from piezowing.case import CaseError

    net = NET
    pw.load_case(_shaker_case(**net))  # valid
    bad = json_copy(net)
    bad["elements"][2]["on_resistance_ohm"] = 0.0
    with pytest.raises(CaseError, match="on_resistance_ohm"):
        pw.load_case(_shaker_case(**bad))
    bad = json_copy(net)
    bad["elements"][2]["control"] = "hx"
    with pytest.raises(CaseError, match=r"elements\[2\]\.control: switch 'S' names 'hx', which is not an element"):
        pw.load_case(_shaker_case(**bad))
    bad = json_copy(net)
    bad["elements"][2]["control"] = "R"
    with pytest.raises(CaseError, match=r"elements\[2\]\.control: switch 'S' is controlled by 'R', a resistor"):
        pw.load_case(_shaker_case(**bad))
    bad = json_copy(net)
    del bad["elements"][2]["on_resistance_ohm"]
    with pytest.raises(CaseError, match="needs on_resistance_ohm"):
        pw.load_case(_shaker_case(**bad))
    for analysis in (dict(kind="modal", n_modes=2), None):
        d = _shaker_case(**(net if analysis else SSHI))
        d["analysis"] = analysis or dict(
            kind="frequency_response",
            frequency_hz=[10.0, 20.0],
            input=dict(kind="base_acceleration", direction=[0, 0, 1]),
        )
        with pytest.raises(
            CaseError, match=r"circuits\[0\].*(\('S', a switch\)|switch 'S').*not linear in its voltage \(it switches\)"
        ):
            pw.load_case(d)


def json_copy(d):
    import json

    return json.loads(json.dumps(d))


BEAM_DC = dict(storage_capacitance_F=1e-6, load_resistance_ohm=1e5)  # tau = R C_s = 0.1 s


@pytest.fixture(scope="module")
def beam_interfaces():
    """The 50 Hz shaker case (the QP40N harvester on its beam, 1 g) with its 100 kOhm load behind
    the standard full bridge and behind parallel SSHI (L = 1 H, R_on = 10 ohm), both with the
    default diode (the 1 uV corner that failed Newton at the diodes' onsets), 0.7 s at 20 us."""
    import piezowing as pw

    out = {}
    for kind, extra in (("full_bridge", {}), ("parallel_sshi", dict(inductance_H=1.0, switch_on_resistance_ohm=10.0))):
        d = _shaker_case(kind=kind, **BEAM_DC, **extra)
        d["analysis"] = {**d["analysis"], "t_end_s": 0.7, "dt_s": 2e-5}
        d["analysis"].pop("steady_state", None)
        out[kind] = pw.run(pw.load_case(d))
    return out


def _dc_power(ds, t0=0.4):
    """Mean DC load power (W) from t0 on (after 4 storage time constants), from its energy."""
    t = ds["time"].values
    e = ds["energy_to_dc_loads"].values
    i0 = np.searchsorted(t, t0)
    return (e[-1] - e[i0]) / (t[-1] - t[i0])


def test_parallel_sshi_on_the_beam_harvester_gains_over_the_full_bridge(beam_interfaces):
    fb, ss = beam_interfaces["full_bridge"], beam_interfaces["parallel_sshi"]
    for ds in (fb, ss):
        assert ds.attrs["complete"] == 1, ds.attrs["status"]
        assert ds.attrs["energy_balance_relative"] < 5e-3  # the whole model's balance (issue 29)
    # the inversion factor of each inversion (the port voltage before the closing and after the opening)
    t = ss["time"].values
    s = ss["network_switch_state"].sel(network_element="sshi.S").values
    vp = ss["voltage"].values[:, 0]
    on = np.flatnonzero(np.diff(s) > 0) + 1
    off = np.flatnonzero(np.diff(s) < 0) + 1
    gam = np.array([-vp[b] / vp[a - 1] for a, b in zip(on, off) if t[a] > 0.4 and abs(vp[a - 1]) > 1.0])
    gamma = float(np.median(gam))
    Cp = float(ss["port_capacitance"].values.ravel()[0])
    zeta = 10.0 / (2 * math.sqrt(1.0 / Cp))
    gamma_rlc = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    p_fb, p_ss = _dc_power(fb), _dc_power(ss)
    v_fb = float(fb["storage_voltage"].values[np.searchsorted(fb["time"].values, 0.4) :, 0].mean())
    # the weak-coupling bound: SSHI's I_DC(V) at the piezoelectric current amplitude I0 that the
    # bridge's DC voltage gives (I_DC = (2 I0 - 2 w C_p (V + 2 V_F)) / pi) and the measured gamma
    vf = 0.3
    i0 = (math.pi * v_fb / 1e5 + 2 * W * Cp * (v_fb + 2 * vf)) / 2
    k = W * Cp * (1 - gamma)
    v_bound = (2 * i0 - 2 * vf * k) / (math.pi / 1e5 + k)
    print(
        f"full bridge {p_fb * 1e6:.3f} uW (V_DC {v_fb:.3f} V), parallel SSHI {p_ss * 1e6:.3f} uW: gain "
        f"{p_ss / p_fb:.2f}; gamma {gamma:.4f} (R-L-C loop alone {gamma_rlc:.4f}, {len(gam)} inversions), "
        f"weak-coupling bound {v_bound**2 / 1e5 * 1e6:.1f} uW; balance {fb.attrs['energy_balance_relative']:.1e}, "
        f"{ss.attrs['energy_balance_relative']:.1e}"
    )
    assert 0.9 < gamma <= gamma_rlc + 1e-3  # an inversion loses at least the loop's R_on (the bridge and load only add)
    # gain > 1: with gamma < 1 SSHI's I_DC(V) exceeds the bridge's at every V (w C_p (1 - gamma) < 2 w C_p)
    # at the same I0 (the measured 12.7 is short of the weak-coupling bound: the printed figure)
    assert p_ss > p_fb
