"""Flutter as an analysis kind: refined flutter and divergence speeds, mode tracking, case and CLI.

The seed wing (built-in case seed_wing_flutter, Table 2 wing at 20 km) flutters near 68.58 m/s (zeta_tol = 1e-4)
(torsion-dominated branch, ~21 Hz) and diverges near 77.9 m/s (reference axis at mid-chord,
0.125 m behind the quarter-chord aerodynamic centre; strip theory U_D = 77.8 m/s). One speed
costs ~0.05 s, so the grids below are cheap.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

import piezowing as pw
from piezowing.build import build_model
from piezowing.cli import app
from piezowing.model.parameters import with_flight_condition
from piezowing.solvers.stability import flutter_sweep
from piezowing.solvers.static import solve_static
from piezowing.studies.aeroelastic import flutter_dataset, flutter_search

CASE = "seed_wing_flutter"


@pytest.fixture(scope="module")
def case():
    return pw.load_case(CASE)


def _fine(case, speeds):
    """Unrefined sweep on a fine grid: the first grid point past each crossing."""
    sa = build_model(case).arrays

    def solve_eq(s):
        st = solve_static(s)
        return st.x, st.v

    return flutter_sweep(lambda U: with_flight_condition(sa, speed_m_s=float(U)), solve_eq, speeds, refine=False)


@pytest.fixture(scope="module")
def coarse(case):
    return flutter_search(case, np.arange(40.0, 80.1, 10.0))


def test_refined_flutter_speed_vs_fine_grid(case, coarse):
    assert coarse.flutter_refined and coarse.complete
    fine = _fine(case, np.arange(68.0, 69.001, 0.02))
    # fine grid: flutter in [U_k, U_k+1], 0.02 m/s wide; its midpoint is within 0.01 m/s (1.5e-4)
    assert fine.flutter_speed_m_s is not None
    print(f"\nflutter: refined {coarse.flutter_speed_m_s:.5f} m/s, fine grid {fine.flutter_speed_m_s:.5f} m/s")
    # the refinement's tolerance is 0.1 % of the speed
    assert abs(coarse.flutter_speed_m_s / fine.flutter_speed_m_s - 1) < 1e-3
    # same branch: flutter frequency of the refined and fine results within 0.5 % (the fine grid's
    # frequency is taken 0.01 m/s past the crossing)
    assert abs(coarse.flutter_frequency_hz / fine.flutter_frequency_hz - 1) < 5e-3


def test_refined_flutter_speed_grid_independent(case, coarse):
    grids = [np.arange(40.0, 80.1, 10.0), np.arange(35.0, 80.0, 7.5), np.array([45.0, 61.0, 73.0])]
    uf = [coarse.flutter_speed_m_s] + [flutter_search(case, g).flutter_speed_m_s for g in grids[1:]]
    print("\nflutter speed on three grids:", [f"{u:.5f}" for u in uf])
    # each is within 0.1 % of the crossing, so any two agree to 0.2 %; in practice to 0.1 %
    assert max(uf) / min(uf) - 1 < 1e-3


def test_refined_divergence_speed_vs_fine_grid(case, coarse):
    assert coarse.divergence_refined and coarse.divergence_speed_m_s is not None
    ud = coarse.divergence_speed_m_s
    fine = _fine(case, np.arange(77.0, 79.001, 0.05))
    # unrefined divergence = the first fine grid speed with a positive real root: within 0.05 m/s above
    print(f"\ndivergence: refined {ud:.5f} m/s, fine grid (first unstable) {fine.divergence_speed_m_s:.5f} m/s")
    assert fine.divergence_speed_m_s - 0.05 - 1e-3 * ud <= ud <= fine.divergence_speed_m_s + 1e-3 * ud
    # strip-theory torsional divergence of the uniform wing, U_D = sqrt(GJ (pi/2L)^2 / (2 pi rho b e)),
    # e = 0.125 m (axis at mid-chord, AC at the quarter chord): within 1 % (the bending-torsion
    # coupling of the gravity-sagged equilibrium and the lumped strips shift it slightly)
    aero = case.aerodynamics
    GJ, L, b, e = 2710.0, 8.0, 0.25, 0.125
    UD = np.sqrt(GJ * (np.pi / (2 * L)) ** 2 / (2 * np.pi * aero.density() * b * e))
    assert abs(ud / UD - 1) < 0.01


def test_divergence_at_first_speed_is_not_refined(case):
    r = flutter_search(case, [80.0, 85.0])
    # already divergent at the first speed: reported there, flagged unrefined ("at or below")
    assert r.divergence_speed_m_s == 80.0 and not r.divergence_refined


def test_mode_tracking_continuous(case):
    U = np.arange(10.0, 80.1, 2.5)
    ds = flutter_dataset(flutter_search(case, U))
    f = ds["frequency"].values
    z = ds["damping_ratio"].values
    assert ds["frequency"].dims == ("speed", "mode") and ds["eigenvalue_real"].dims == ("speed", "mode")
    bend = int(np.nanargmin(f[0]))  # first bending: the lowest root at 10 m/s (~2.1 Hz)
    # first torsion: nearest the uncoupled (1/4L) sqrt(GJ/Ixx) = 27.5 Hz at 10 m/s
    tors = int(np.nanargmin(np.abs(f[0] - 0.25 / 8.0 * np.sqrt(2710.0 / 0.0035))))
    assert f[0, bend] == pytest.approx(2.1, rel=0.05)  # cantilever bending 0.56 sqrt(EI/mL^4) = 2.1 Hz
    for m, name in ((bend, "first bending"), (tors, "first torsion")):
        assert np.all(np.isfinite(f[:, m])), name  # followed over the whole sweep
        jump = np.abs(np.diff(f[:, m])).max()
        print(f"\n{name}: {f[0, m]:.2f} -> {f[-1, m]:.2f} Hz, largest step {jump:.3f} Hz")
        # both branches move by < 0.7 Hz per 2.5 m/s; a jump to a neighbouring branch (2nd bending
        # 12 Hz, in-plane 30 Hz) would be > 3 Hz: bound 1 Hz
        assert jump < 1.0, name
    # the torsion branch is the flutter mode: its damping ratio changes sign at the flutter speed
    uf = float(ds.attrs["flutter_speed_m_s"])
    k = np.searchsorted(U, uf)
    assert z[k - 1, tors] > 0 > z[k, tors]
    # frequency of the flutter root is on the torsion branch (interpolated between grid speeds): 2 %
    assert float(ds.attrs["flutter_frequency_hz"]) == pytest.approx(np.interp(uf, U, f[:, tors]), rel=0.02)
    # bending branch crosses 2nd bending near 80 m/s and stays the fast-rising one
    assert f[-1, bend] > f[0, bend] + 8


def _flutter_case(**an):
    d = pw.load_case(CASE).model_dump()
    d["analysis"] = {"kind": "flutter", "speeds_m_s": {"start": 40.0, "stop": 80.0, "step": 10.0}, **an}
    return d


def test_case_kind_runs_through_api(coarse):
    ds = pw.run(_flutter_case())
    assert ds.attrs["analysis"] == "flutter" and ds.attrs["complete"] == 1
    # same sweep as flutter_search on the same grid: identical flutter speed (same code path)
    assert ds.attrs["flutter_speed_m_s"] == pytest.approx(coarse.flutter_speed_m_s, rel=1e-12)
    assert ds.attrs["flutter_refined"] == 1 and ds.attrs["divergence_refined"] == 1
    assert "eigenvector correlation" in ds.attrs["mode_tracking"]  # MAC tracking at the grid speeds


def test_case_density_override_lowers_flutter_speed():
    base = pw.run(_flutter_case(speeds_m_s=[40.0, 50.0, 60.0, 70.0, 80.0]))
    dense = pw.run(_flutter_case(speeds_m_s=[30.0, 40.0, 50.0, 60.0, 70.0, 80.0], altitude_m=15000.0))
    # denser air (15 km, 0.195 vs 0.088 kg/m^3): divergence q_D fixed, so U_D ~ 1/sqrt(rho) to 1 %
    assert dense.attrs["density_kg_m3"] > 2 * base.attrs["density_kg_m3"]
    ratio = np.sqrt(base.attrs["density_kg_m3"] / dense.attrs["density_kg_m3"])
    assert dense.attrs["divergence_speed_m_s"] == pytest.approx(base.attrs["divergence_speed_m_s"] * ratio, rel=0.01)


runner = CliRunner()


def _write(tmp_path, d, name="c.yaml"):
    import yaml

    p = tmp_path / name
    p.write_text(yaml.safe_dump(d))
    return p


def test_cli_run_flutter_kind_and_plot(tmp_path):
    p = _write(tmp_path, _flutter_case())
    out = tmp_path / "flutter.nc"
    r = runner.invoke(app, ["run", str(p), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "flutter analysis" in r.stdout and "flutter speed: 68.5" in r.stdout  # summary names the speed
    assert "flutter frequency: 20.9" in r.stdout and "divergence speed: 77.9" in r.stdout
    ds = xr.load_dataset(out)
    assert ds.attrs["analysis"] == "flutter" and ds["frequency"].dims == ("speed", "mode")
    r = runner.invoke(app, ["plot", str(out), "-o", str(tmp_path / "png")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "png" / "flutter.png").stat().st_size > 5000


def test_cli_run_flutter_none_in_range(tmp_path):
    p = _write(tmp_path, _flutter_case(speeds_m_s=[20.0, 30.0]))
    r = runner.invoke(app, ["run", str(p), "-o", str(tmp_path / "f.nc")])
    assert r.exit_code == 0, r.output
    assert "no flutter between 20 and 30 m/s" in r.stdout and "no divergence between 20 and 30 m/s" in r.stdout


@pytest.mark.parametrize(
    "an, field",
    [
        ({"speeds_m_s": {"start": 50.0, "stop": 40.0, "step": 5.0}}, "analysis.flutter.speeds_m_s"),
        ({"speeds_m_s": {"start": 40.0, "stop": 50.0, "step": -1.0}}, "step"),
        ({"speeds_m_s": [40.0]}, "analysis.flutter.speeds_m_s"),
        ({"speeds_m_s": [40.0, 30.0]}, "analysis.flutter.speeds_m_s"),
        ({"speeds_m_s": [-5.0, 30.0]}, "analysis.flutter.speeds_m_s"),
        ({"tolerance_rel": 0.0}, "analysis.flutter.tolerance_rel"),
        ({"min_frequency_hz": -1.0}, "analysis.flutter.min_frequency_hz"),
        ({"density_kg_m3": 0.0}, "analysis.flutter.density_kg_m3"),
        ({"altitude_m": 40000.0}, "analysis.flutter.altitude_m"),
        ({"density_kg_m3": 1.0, "altitude_m": 1000.0}, "analysis.flutter.density_kg_m3"),
        ({"tolerance": 1e-3}, "analysis.flutter.tolerance"),
    ],
)
def test_cli_bad_flutter_inputs_exit_2_naming_the_field(tmp_path, an, field):
    p = _write(tmp_path, _flutter_case(**an))
    r = runner.invoke(app, ["run", str(p), "-o", str(tmp_path / "f.nc")])
    assert r.exit_code == 2, r.output  # bad input
    assert field in r.output, r.output  # the error names the field
    assert not (tmp_path / "f.nc").exists()  # nothing computed or written


def test_cli_flutter_kind_needs_aerodynamics(tmp_path):
    d = _flutter_case()
    d.pop("aerodynamics")
    r = runner.invoke(app, ["run", str(_write(tmp_path, d)), "-o", str(tmp_path / "f.nc")])
    assert r.exit_code == 2 and "analysis" in r.output and "aerodynamics" in r.output, r.output


def test_flutter_verb_reports_refined_divergence():
    r = runner.invoke(app, ["flutter", CASE, "--speeds", "60:80:10"])
    assert r.exit_code == 0, r.output
    assert "flutter speed: 68.5" in r.stdout and "divergence speed: 77.9" in r.stdout  # refined, not "at or below"


def test_failed_solve_while_refining_keeps_bracket(case):
    sa = build_model(case).arrays

    def solve_eq(s):
        if s.aero.U not in (60.0, 70.0):
            raise pw.SolverError("Newton did not converge (injected)")
        st = solve_static(s)
        return st.x, st.v

    r = flutter_sweep(lambda U: with_flight_condition(sa, speed_m_s=float(U)), solve_eq, [60.0, 70.0])
    # the grid is kept, the refinement stops at its first solve: bracket midpoint, flagged
    assert not r.complete and "while refining the flutter speed" in r.status and "injected" in r.status
    assert "flutter bracketed between 60 and 70 m/s" in r.status
    assert r.flutter_speed_m_s == 65.0 and not r.flutter_refined
    assert r.speeds_m_s.tolist() == [60.0, 70.0]


def test_cli_run_incomplete_flutter_writes_partial_and_exits_1(tmp_path, monkeypatch):
    import piezowing.studies.aeroelastic as aero
    from piezowing.solvers.stability import FlutterResult

    U = np.array([40.0, 50.0])
    eig = [np.array([-0.1 + 20j, -0.1 - 20j])] * 2
    fake = FlutterResult(
        U,
        eig,
        np.full(2, -0.1),
        None,
        None,
        None,
        False,
        "equilibrium solve failed at 60 m/s after 2 of 5 speeds: injected",
    )
    monkeypatch.setattr(aero, "flutter_search", lambda *a, **k: fake)
    out = tmp_path / "f.nc"
    r = runner.invoke(app, ["run", str(_write(tmp_path, _flutter_case())), "-o", str(out)])
    assert r.exit_code == 1, r.output  # failed solve: exit 1, partial result kept
    assert "sweep incomplete" in r.output and out.exists()
    ds = xr.load_dataset(out)
    assert ds.attrs["complete"] == 0 and ds.sizes["speed"] == 2 and ds.sizes["mode"] == 1
