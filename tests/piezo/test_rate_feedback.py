"""Active damping by collocated rate feedback (``circuits: [{kind: rate_feedback, gain_ohm,
saturation_V}]``; ``piezo.circuits.feedback_voltage``).

The amplifier drives the harvester with ``v = -g B . epsdot``, so the strain equations become
``M epsddot + g B B^T epsdot + K eps = 0``: in the short-circuit mode ``phi`` (mass-normalized)
the added damping is ``2 zeta omega = g (B . phi)^2`` to first order in ``g``. Checked against
the closed-loop eigenvalues of the linearization (which differences the feedback row), against
the decay rate of a time-domain free vibration (a second, independent method), for the energy the
amplifier spends (the sources' work closes the balance), for the saturation, and on the seed wing,
whose flutter speed rises with the gain.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import piezowing as pw
from piezowing.build import build_model
from piezowing.case import CaseError
from piezowing.solvers.modal import solve_modal
from piezowing.solvers.stability import eigen


def _qp40n(circuit, damping=0.0, t_end=None, x0_rate=None):
    d = pw.load_case("qp40n_tip_force_10hz").model_dump(mode="json")
    for s in d["beam"]["segments"]:
        s["damping_s"] = damping
    d["circuits"] = [circuit]
    if t_end is not None:
        d["loads"]["point"] = []
        d["analysis"].update(t_end_s=t_end, output_every=1, initial_strain_rate=x0_rate)
    return pw.load_case(d)


def _first_bending(lam):
    """The lowest oscillatory root with Im > 0."""
    osc = lam[lam.imag > 1.0]
    return osc[np.argmin(osc.imag)]


@pytest.fixture(scope="module")
def open_loop():
    sa = build_model(_qp40n({"kind": "short"})).arrays
    x = np.zeros(sa.layout.n)
    res = solve_modal(sa, x, x, n_modes=3)
    return sa, res


@pytest.mark.parametrize("gain_ohm", [2e3, 1e4])
def test_added_damping_matches_first_order_modal_formula(open_loop, gain_ohm):
    sa_sc, modes = open_loop
    B = sa_sc.circuit.port_B[0]
    phi = modes.strain_shapes[0]
    w1 = modes.omega_rad_s[0]
    zeta_formula = gain_ohm * float(B @ phi) ** 2 / (2 * w1)
    sa = build_model(_qp40n({"kind": "rate_feedback", "gain_ohm": gain_ohm})).arrays
    lam = _first_bending(eigen(sa, np.zeros(sa.layout.n)).eigenvalues)
    zeta = -lam.real / abs(lam)
    # exact for one damped mode (2 zeta omega = c); what is left is the coupling of the higher
    # modes through B B^T: measured 1.1e-7 and 2.9e-6 relative at zeta 0.0015 and 0.0073
    assert zeta == pytest.approx(zeta_formula, rel=1e-4)
    assert 1e-3 < zeta_formula < 0.05  # the gains span a lightly and a moderately damped loop


def test_free_decay_in_time_matches_the_closed_loop_eigenvalue():
    """A free vibration from a first-mode strain rate: the logarithmic decrement of the tip
    deflection over 8 cycles against the closed-loop eigenvalue."""
    gain = 1e4
    case = _qp40n({"kind": "rate_feedback", "gain_ohm": gain}, t_end=0.5)
    sa = build_model(case).arrays
    lam = _first_bending(eigen(sa, np.zeros(sa.layout.n)).eigenvalues)
    x = np.zeros(sa.layout.n)
    modes = solve_modal(sa, x, x, n_modes=1)
    rate = (modes.strain_shapes[0] * 0.05 / np.abs(modes.strain_shapes[0]).max()).tolist()
    case = _qp40n({"kind": "rate_feedback", "gain_ohm": gain}, t_end=0.5, x0_rate=rate)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = pw.run(case)
    t = ds["time"].values
    z = ds["tip_position"].sel(xyz="z").values
    # successive maxima of the tip deflection
    k = np.flatnonzero((z[1:-1] > z[:-2]) & (z[1:-1] >= z[2:])) + 1
    k = k[(t[k] > 0.05)][:9]
    decay = np.log(z[k[0]] / z[k[-1]]) / (t[k[-1]] - t[k[0]])
    # the decay rate of the first mode is -Re(lambda) (measured 0.22 % apart): 1 % for the time
    # step's numerical damping (rho_inf 0.9 at 463 steps per cycle) and the higher modes
    assert decay == pytest.approx(-lam.real, rel=0.01)
    # the amplifier takes the energy out (the sources' work is negative) and the balance closes
    # with it (measured 1.9e-13 of the energy exchanged)
    assert ds["work_sources"].values[-1] < 0
    assert ds.attrs["energy_balance_relative"] < 1e-6


def test_saturation_bounds_the_voltage():
    case = _qp40n({"kind": "rate_feedback", "gain_ohm": 1e6, "saturation_V": 5.0})
    d = case.model_dump(mode="json")
    d["analysis"]["t_end_s"] = 0.1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = pw.run(pw.load_case(d))
    v = np.abs(ds["voltage"].values)
    assert v.max() <= 5.0 * (1 + 1e-9)  # tanh saturation: never above the limit
    assert v.max() > 4.0  # and reached: the unsaturated command would be ~100x larger


def test_seed_wing_flutter_speed_rises_with_feedback():
    base = pw.load_case("seed_wing_flutter").model_dump(mode="json")
    base["analysis"] = {"kind": "flutter", "speeds_m_s": {"start": 50.0, "stop": 90.0, "step": 4.0}}
    speeds, div = [], []
    for circuit in ({"kind": "short"}, {"kind": "rate_feedback", "gain_ohm": 1e5}):
        ds = pw.run(pw.load_case(dict(base, circuits=[circuit])))
        speeds.append(float(ds.attrs["flutter_speed_m_s"]))
        div.append(float(ds.attrs["divergence_speed_m_s"]))
    # the feedback damps the flutter mode: measured 68.59 -> 71.71 m/s at 1e5 Ohm (81.9 at 1e6,
    # none below 130 m/s at 3e6)
    assert speeds[1] > speeds[0] + 2.0, speeds
    # a rate feedback adds no stiffness: the static divergence speed (77.91 m/s) stays, to the
    # refinement tolerance 1e-3
    assert div[1] == pytest.approx(div[0], rel=1e-3)


def test_rate_feedback_case_errors():
    base = pw.load_case("qp40n_tip_force_10hz").model_dump(mode="json")
    for circuit, field in (
        ({"kind": "rate_feedback"}, "gain_ohm"),
        ({"kind": "rate_feedback", "gain_ohm": -1.0}, "gain_ohm"),
        ({"kind": "rate_feedback", "gain_ohm": 1.0, "saturation_V": 0.0}, "saturation_V"),
        ({"kind": "resistor", "resistance_ohm": 1.0, "gain_ohm": 1.0}, "gain_ohm"),
    ):
        with pytest.raises(CaseError, match=field):
            pw.load_case(dict(base, circuits=[circuit]))
