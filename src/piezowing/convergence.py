"""Mesh convergence: Richardson extrapolation and observed orders of accuracy.

The constant-strain elements converge at second order in the element length ``h`` (tip
deflections, frequencies and flutter speeds: measured in ``tests/test_convergence.py`` and
``benchmarks/bench_static.py``): ``u_h = u + c h^p + O(h^(p+1))`` with ``p = 2``. Two meshes a
ratio ``q`` apart (``h`` and ``q h``) then give

    u ~ u_h + (u_h - u_qh) / (q^p - 1)          (Richardson's extrapolation)
    |u_h - u| ~ |u_h - u_qh| / (q^p - 1)          (the fine mesh's error estimate)

and three meshes ``q`` apart the observed order ``p = log(|u_qqh - u_qh| / |u_qh - u_h|) / log q``.
The extrapolated value is accurate to ``O(h^(p+1))`` (``O(h^4)`` here, the error being even in
``h``): on the Mattiasson cantilever, 16 elements extrapolated from 8 reach 6e-7 where 16 alone
reach 9e-4, at 1.5x the cost of the fine mesh alone (docs/performance.md).
"""

from __future__ import annotations

import math

import numpy as np

#: the order of the constant-strain elements (measured)
ELEMENT_ORDER = 2.0


def richardson(coarse, fine, order: float = ELEMENT_ORDER, ratio: float = 2.0):
    """Richardson's extrapolation from a coarse and a fine mesh ``ratio`` apart in element length.

    Returns ``(extrapolated, error_estimate)``: the extrapolated value(s) and the estimated
    error of ``fine``, ``|fine - coarse| / (ratio^order - 1)`` (same shape as the inputs)."""
    if not (ratio > 1 and order > 0):
        raise ValueError(f"richardson: ratio must be > 1 and order > 0, got ratio={ratio!r}, order={order!r}")
    c = np.asarray(coarse, float)
    f = np.asarray(fine, float)
    d = (f - c) / (ratio**order - 1.0)
    return f + d, np.abs(d)


def observed_order(coarse, medium, fine, ratio: float = 2.0):
    """The observed order of convergence from three meshes ``ratio`` apart (NaN where the
    differences vanish or change sign: no asymptotic range there)."""
    c, m, f = (np.asarray(a, float) for a in (coarse, medium, fine))
    d1 = m - c
    d2 = f - m
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.log(np.abs(d1 / d2)) / math.log(ratio)
    return np.where((d1 * d2 > 0) & np.isfinite(p), p, np.nan)
