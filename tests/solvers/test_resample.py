"""Error-controlled runs stored at a requested sampling (``step_control.output_interval_s``,
``solvers.dynamic.resample``): the interpolated samples against a converged fixed-step
solution at the same times, the interpolation's own order on a closed-form motion, and the
energy balance carried over."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import piezowing as pw
from piezowing.case import CaseError
from piezowing.solvers.dynamic import DynamicResult, resample


def _run(step_control=None, dt=None, t_end=0.1, every=1):
    d = pw.load_case("qp40n_tip_force_10hz").model_dump(mode="json")
    d["analysis"].update(t_end_s=t_end, output_every=every)
    if dt is not None:
        d["analysis"]["dt_s"] = dt
    d["analysis"]["step_control"] = step_control
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pw.run(pw.load_case(d))


def test_resampled_output_is_as_accurate_as_the_accepted_steps():
    ref = _run(dt=6.25e-6, every=16)  # 16000 steps per 0.1 s: converged to ~1e-9 m here
    sc = {"rtol": 1e-4, "dt_max_s": 1e-3}
    steps = _run(sc)
    sampled = _run(dict(sc, output_interval_s=1e-3))
    t = sampled["time"].values
    # the requested grid, and the end
    np.testing.assert_allclose(t, np.arange(101) * 1e-3, rtol=0, atol=1e-12)
    zr = ref["tip_position"].sel(xyz="z")
    err_samples = np.abs(sampled["tip_position"].sel(xyz="z").values - zr.interp(time=t).values).max()
    ts = steps["time"].values
    err_steps = np.abs(steps["tip_position"].sel(xyz="z").values - zr.interp(time=ts).values).max()
    # interpolation (O(h^4)) adds nothing visible to the steps' own error (O(h^2)): measured
    # err_samples / err_steps = 1.001 (2.16e-4 m on a 3.1e-2 m motion; 101 samples from 313 steps)
    assert err_samples <= 1.2 * err_steps, (err_samples, err_steps)
    assert sampled.sizes["time"] < steps.sizes["time"]
    assert sampled.attrs["energy_balance_relative"] < 1e-3  # measured 1.4e-7: the balance carried over


def test_hermite_interpolation_is_fourth_order():
    """x = sin(w t) sampled at steps h, interpolated at the midpoints: error ratio 16 per halving."""
    w = 7.0
    errs = []
    for h in (0.02, 0.01, 0.005):
        t = np.arange(0.0, 1.0 + 1e-12, h)
        x = np.sin(w * t)[:, None]
        v = w * np.cos(w * t)[:, None]
        a = -w * w * np.sin(w * t)[:, None]
        res = DynamicResult(t, x, v, a, np.zeros((t.size, 8)), 0, "complete", 0.0, t.size, 0, 0)
        out = resample(res, 0.0125)
        errs.append(np.abs(out.x[:, 0] - np.sin(w * out.t)).max())
    order = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(order > 3.7), order  # cubic Hermite: fourth order (measured ~4.0)


def test_interval_must_be_positive():
    with pytest.raises(CaseError, match="output_interval_s"):
        d = pw.load_case("qp40n_tip_force_10hz").model_dump(mode="json")
        d["analysis"]["step_control"] = {"output_interval_s": 0.0}
        pw.load_case(d)
