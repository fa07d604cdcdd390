"""Regenerate the figures of docs/validation.md from real runs: ``python docs/make_validation_figures.py``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the independent reference solutions live with the tests

from reference_solutions.elastica import tip_dead_load  # noqa: E402

from reference_solutions.theodorsen import theodorsen  # noqa: E402
from reference_solutions.typical_section import lift_transfer  # noqa: E402
from piezowing.beam.section import sectional_mass_matrix  # noqa: E402
from piezowing.gust import Dryden, band_variance, generate_turbulence  # noqa: E402
from piezowing.model import ModelBuilder  # noqa: E402
from piezowing.solvers.static import StaticSettings, solve_static  # noqa: E402
from piezowing.kernels import nodal_states  # noqa: E402

OUT = Path(__file__).with_name("validation_figures")


def elastica_convergence():
    EI, L = 1.0, 1.0
    fig = Figure(figsize=(5.5, 4))
    ax = fig.add_subplot()
    for k in (1.0, 5.0, 10.0):
        ref = tip_dead_load(k)
        errs = []
        nes = (4, 8, 16, 32)
        for ne in nes:
            mb = ModelBuilder()
            mb.add_segment(ne, L, np.diag([1e9, 1.0, EI, 10.0]), sectional_mass_matrix(1.0, 0, 0, 2e-9, 1e-9, 1e-9))
            mb.add_point_load(3 * ne - 1, force_N=(0, 0, k * EI / L**2))
            sa = mb.build().arrays
            st = solve_static(sa, StaticSettings(load_steps=4))
            tip = nodal_states(st.x, st.v, sa)[0][-1, 0]
            errs.append(abs(abs(tip[2]) / L - ref.w_over_L))
        ax.loglog(nes, errs, "o-", label=f"P L^2/EI = {k:g}")
    ax.loglog([4, 32], [1e-2, 1e-2 / 64], "k--", label="slope -2")
    ax.set_xlabel("elements")
    ax.set_ylabel("tip deflection error / L")
    ax.set_title("Tip dead load vs the elliptic-integral elastica")
    ax.legend()
    fig.tight_layout()
    fig.savefig(OUT / "elastica_convergence.png", dpi=110)


def theodorsen_comparison():
    k = np.logspace(-2, np.log10(2), 200)
    C = theodorsen(k)
    fig = Figure(figsize=(5.5, 4))
    ax = fig.add_subplot()
    ax.plot(C.real, C.imag, "k", lw=2, label="Theodorsen C(k)")
    for N in (4, 6, 8):
        CN = lift_transfer(k, N)
        ax.plot(CN.real, CN.imag, "--", label=f"Peters, N = {N}")
    ax.set_xlabel("Re C")
    ax.set_ylabel("Im C")
    ax.set_title("Lift deficiency, k = 0.01..2")
    ax.legend()
    fig.tight_layout()
    fig.savefig(OUT / "theodorsen.png", dpi=110)


def gust_psd():
    from scipy.signal import welch

    m = Dryden(2.315, 533.4, 18.0)
    h = generate_turbulence(m, 4000.0, 0.01, seed=3)
    f, p = welch(np.asarray(h.w_m_s), fs=100.0, nperseg=8192)
    fig = Figure(figsize=(5.5, 4))
    ax = fig.add_subplot()
    ax.loglog(f[1:], p[1:], label="Welch PSD of a 4000 s realization")
    ax.loglog(f[1:], 2 * np.pi * m.psd(2 * np.pi * f[1:]), "k", label="Dryden (MIL-F-8785C), one-sided")
    ax.axvspan(0.1, 6.0, color="0.9", zorder=0, label="band 0.1-6 Hz")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD ((m/s)^2/Hz)")
    var = float(np.var(np.asarray(h.w_m_s)))
    ax.set_title(f"Strong turbulence, 20 km, 18 m/s: var {var:.3f} vs {band_variance(m):.3f}")
    ax.set_xlim(0.02, 20)
    ax.set_ylim(1e-5, 1e2)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / "gust_psd.png", dpi=110)


if __name__ == "__main__":
    OUT.mkdir(exist_ok=True)
    elastica_convergence()
    theodorsen_comparison()
    gust_psd()
    print("\n".join(str(p) for p in sorted(OUT.glob("*.png"))))
