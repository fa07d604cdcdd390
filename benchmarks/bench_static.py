"""Benchmark: static, modal and flutter analyses, and accuracy per unknown (mesh convergence).

Each timing is the best of several repeats on one core, with the accuracy it buys, and is set
against a reference path measured in the same run:

* the Mattiasson tip-load cantilever (PL^2/EI = 1, 5, 10) to rtol 1e-10 at 8 - 64 elements:
  tip error against the exact elastica (tests/reference_solutions/elastica.py), the Richardson
  extrapolation of each mesh pair (second order: ``(4 w_h - w_2h) / 3``) and its error, the
  Richardson error estimate ``|w_h - w_2h| / 3`` beside the true error; reference path: SciPy's
  ``root`` (MINPACK hybrid, the same residual and analytic tangent) stepping the load in the
  increments our solver chose;
* the built-in ``seed_wing_static`` (10 elements): the solver, and ``pw.run`` (model build and
  result dataset included);
* the built-in ``seed_wing_modes``: ``pw.run``;
* the seed wing's 20-speed flutter sweep (30 - 106 m/s) with refinement to 1e-3 of the speed;
  reference path: the same sweep with the eigenvalues from the full generalized eigenproblem
  (``stability.eigen``, QZ with eigenvectors);
* mesh convergence of the seed wing's first frequencies and its flutter speed at 5 - 40
  elements, with cost and the Richardson estimate.

    python benchmarks/bench_static.py [--quick]

Writes results/bench_static.json (results/bench_static_quick.json with --quick).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import piezowing as pw  # noqa: E402
from piezowing.beam.section import sectional_mass_matrix  # noqa: E402
from piezowing.build import build_model  # noqa: E402
from piezowing.kernels import nodal_states  # noqa: E402
from piezowing.model import ModelBuilder  # noqa: E402
from piezowing.solvers import stability  # noqa: E402
from piezowing.solvers.common import single_thread_blas  # noqa: E402
from piezowing.solvers.static import StaticProblem, StaticSettings, solve_static  # noqa: E402
from reference_solutions.elastica import tip_dead_load  # noqa: E402

RESULTS = Path(__file__).with_name("results")
L, EI = 1.5, 2.0


def best(f, repeats):
    """Best wall time of ``repeats`` calls of ``f`` (s) and its last value."""
    t_best = np.inf
    out = None
    for _ in range(repeats):
        t = time.perf_counter()
        out = f()
        t_best = min(t_best, time.perf_counter() - t)
    return t_best, out


def cantilever(ne, k):
    mb = ModelBuilder()
    mb.add_segment(ne, L, np.diag([1e9, 5.0, EI, 20.0]), sectional_mass_matrix(1.0))
    mb.add_point_load(3 * ne - 1, force_N=(0.0, 0.0, k * EI / L**2))
    return mb.build().arrays


def tip(sa, x):
    H, _ = nodal_states(x, np.zeros_like(x), sa)
    return H[-1, 0]


def scipy_path(sa, history, rtol):
    """SciPy's hybrid root finder on the same residual and tangent, through our load steps."""
    from scipy.optimize import root

    prob = StaticProblem(sa)
    ns = sa.layout.n_strain
    y = np.zeros(prob.m)
    r_ref = np.linalg.norm(prob.residual(y, 1.0) - prob.residual(y, 0.0))
    ok = True
    for lf, _, _ in history:
        sol = root(lambda q, lf=lf: prob.evaluate(q, lf), y, jac=True, method="hybr", options={"xtol": 1e-14})
        y = sol.x
        ok = ok and np.linalg.norm(prob.residual(y, lf)) <= rtol * r_ref * 10
    x = np.zeros(sa.layout.n)
    x[:ns] = y[:ns]
    return x, ok


def mattiasson(meshes, loads, repeats):
    rows = []
    for k in loads:
        ref = tip_dead_load(k)
        w_exact = ref.w_over_L * L
        prev = None
        for ne in meshes:
            sa = cantilever(ne, k)
            settings = StaticSettings(rtol=1e-10)
            t, st = best(lambda sa=sa, settings=settings: solve_static(sa, settings), repeats)
            w = float(tip(sa, st.x)[2])
            t_ref, (x_ref, ok_ref) = best(lambda sa=sa, st=st: scipy_path(sa, st.history, 1e-10), max(1, repeats // 2))
            w_ref = float(tip(sa, x_ref)[2])
            row = dict(
                PL2_EI=k,
                n_elements=ne,
                unknowns=4 * ne,
                newton_iterations=st.iterations,
                load_steps=st.load_steps,
                solve_ms=1e3 * t,
                tip_w_error_rel=abs(w - w_exact) / w_exact,
                scipy_root_ms=1e3 * t_ref,
                scipy_root_converged=bool(ok_ref),
                scipy_vs_ours_tip_rel=abs(w_ref - w) / w_exact,
            )
            if prev is not None:
                w_rich = (4.0 * w - prev) / 3.0
                row["richardson_error_rel"] = abs(w_rich - w_exact) / w_exact
                row["richardson_estimate_rel"] = abs(w - prev) / 3.0 / w_exact
            rows.append(row)
            prev = w
    return rows


def seed_static(repeats):
    case = pw.load_case("seed_wing_static")
    sa = build_model(case).arrays
    t_solver, st = best(lambda: solve_static(sa), repeats)
    t_run, _ = best(lambda: pw.run(case), repeats)
    t_modes, _ = best(lambda: pw.run(pw.load_case("seed_wing_modes")), repeats)
    return dict(
        static_solver_ms=1e3 * t_solver,
        static_run_ms=1e3 * t_run,
        static_overhead_ms=1e3 * (t_run - t_solver),
        newton_iterations=st.iterations,
        modal_run_ms=1e3 * t_modes,
    )


def flutter_case(ne=None):
    d = pw.load_case("seed_wing_flutter").model_dump(mode="json")
    if ne is not None:
        for s in d["beam"]["segments"]:
            s["n_elements"] = int(ne)
    d["analysis"] = {"kind": "flutter", "speeds_m_s": {"start": 30.0, "stop": 106.0, "step": 4.0}}
    return pw.load_case(d)


def flutter(repeats):
    case = flutter_case()
    t_fast, ds = best(lambda: pw.run(case), repeats)
    fast_eigs = stability.eigenvalues

    def full(sa, x, v=None, t=0.0, max_abs=1e7):
        return stability.eigen(sa, x, v, t, max_abs).eigenvalues

    stability.eigenvalues = full  # the reference path: the whole pencil by QZ, with eigenvectors
    try:
        t_ref, ds_ref = best(lambda: pw.run(case), max(1, repeats // 2))
    finally:
        stability.eigenvalues = fast_eigs
    return dict(
        speeds=int(ds.sizes.get("speed", 20)),
        sweep_s=t_fast,
        flutter_speed_m_s=float(ds.attrs["flutter_speed_m_s"]),
        reference_sweep_s=t_ref,
        reference_flutter_speed_m_s=float(ds_ref.attrs["flutter_speed_m_s"]),
    )


def seed_mesh(meshes, with_flutter=True):
    rows = []
    prev = None
    for ne in meshes:
        d = pw.load_case("seed_wing_modes").model_dump(mode="json")
        for s in d["beam"]["segments"]:
            s["n_elements"] = int(ne)
        case = pw.load_case(d)
        t_m, ds = best(lambda case=case: pw.run(case), 2)
        f = np.asarray(ds["frequency"].values[:4], float)
        t_f, uf = np.nan, np.nan
        if with_flutter:
            t_f, dsf = best(lambda ne=ne: pw.run(flutter_case(ne)), 1)
            uf = float(dsf.attrs["flutter_speed_m_s"])
        row = dict(n_elements=ne, modal_ms=1e3 * t_m, frequencies_hz=f.tolist(), flutter_s=t_f, flutter_speed_m_s=uf)
        if prev is not None:
            row["richardson_frequencies_hz"] = ((4 * f - prev[0]) / 3).tolist()
            row["richardson_flutter_speed_m_s"] = (4 * uf - prev[1]) / 3
            row["flutter_estimate_rel"] = abs(uf - prev[1]) / 3 / uf
        rows.append(row)
        prev = (f, uf)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer meshes and repeats (seconds)")
    args = ap.parse_args()
    reps = 3 if args.quick else 9
    with single_thread_blas():
        solve_static(cantilever(4, 1.0))  # compile
        pw.run(flutter_case())
        out = dict(
            mattiasson=mattiasson(
                [8, 16] if args.quick else [8, 16, 32, 64], [1.0, 10.0] if args.quick else [1.0, 5.0, 10.0], reps
            ),
            seed_wing=seed_static(reps),
            flutter=flutter(1 if args.quick else 3),
            mesh=seed_mesh([5, 10] if args.quick else [5, 10, 20, 40], with_flutter=not args.quick),
        )
    print("Mattiasson cantilever, rtol 1e-10 (best of %d)" % reps)
    print(" PL2/EI  ne  iters  ms     tip err   Richardson err  estimate   scipy ms")
    for r in out["mattiasson"]:
        print(
            f"  {r['PL2_EI']:4.0f} {r['n_elements']:4d} {r['newton_iterations']:5d} {r['solve_ms']:7.2f} "
            f"{r['tip_w_error_rel']:10.2e}  {r.get('richardson_error_rel', float('nan')):10.2e}  "
            f"{r.get('richardson_estimate_rel', float('nan')):10.2e} {r['scipy_root_ms']:8.2f}"
        )
    s = out["seed_wing"]
    print(
        f"seed_wing_static: solver {s['static_solver_ms']:.2f} ms, pw.run {s['static_run_ms']:.2f} ms "
        f"(outside the solver {s['static_overhead_ms']:.2f} ms); seed_wing_modes pw.run {s['modal_run_ms']:.2f} ms"
    )
    f = out["flutter"]
    print(
        f"flutter sweep ({f['speeds']} speeds + refinement): {f['sweep_s']:.3f} s, U_F = {f['flutter_speed_m_s']:.6f} m/s; "
        f"reference (QZ) {f['reference_sweep_s']:.3f} s, U_F = {f['reference_flutter_speed_m_s']:.6f} m/s"
    )
    print(" ne  modal ms  f1..f4 (Hz)                          flutter s  U_F (m/s)  Richardson est.")
    for r in out["mesh"]:
        fr = " ".join(f"{v:8.4f}" for v in r["frequencies_hz"])
        print(
            f"{r['n_elements']:3d} {r['modal_ms']:8.1f}  {fr}  {r['flutter_s']:8.3f}  {r['flutter_speed_m_s']:9.4f}  "
            f"{r.get('flutter_estimate_rel', float('nan')):10.2e}"
        )
    RESULTS.mkdir(exist_ok=True)
    name = "bench_static_quick.json" if args.quick else "bench_static.json"
    (RESULTS / name).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
