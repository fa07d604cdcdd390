"""Mode tracking by eigenvector correlation (MAC) and flutter boundary maps in two parameters
(issue 28, "flutter boundaries you can trust").

Crossing case: the seed wing without gravity at zero incidence, its in-plane stiffness lowered to
K44 = 7.05e5 N m^2 so the first in-plane bending (23.82 Hz, uncoupled from the aerodynamics of a
straight wing at zero incidence: its frequency does not move) lies between the first torsion at
low speed (26.9 Hz at 10 m/s) and near flutter (21.6 Hz at 66 m/s): the torsion branch crosses
it between 50 and 54 m/s, where sorting by frequency swaps the two.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

import piezowing as pw
import piezowing.studies.aeroelastic as aero
from piezowing.case import revalidate
from piezowing.cli import app
from piezowing.solvers.common import SolverError
from piezowing.solvers.stability import mac
from piezowing.studies.aeroelastic import case_at, flutter_dataset, flutter_map, flutter_search

CASE = "seed_wing_flutter"
runner = CliRunner()
U_MAP = np.arange(30.0, 106.1, 4.0)  # the grid of the seed wing's reference flutter speed


@pytest.fixture(scope="module")
def case():
    return pw.load_case(CASE)


@pytest.fixture(scope="module")
def crossing(case):
    seg = case.beam.segments[0]
    seg = seg.model_copy(update={"stiffness": seg.stiffness.model_copy(update={"K44_Nm2": 7.05e5})})
    return revalidate(
        case.model_copy(
            update={
                "beam": case.beam.model_copy(update={"segments": [seg]}),
                "loads": case.loads.model_copy(update={"gravity_m_s2": (0.0, 0.0, 0.0)}),
            }
        )
    )


def test_mac_definition():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(8, 2)) + 1j * rng.normal(size=(8, 2))
    m = mac(a, a * (0.3 - 2j))
    # a shape against itself times a complex factor: MAC 1 up to round-off
    assert np.diag(m) == pytest.approx(1.0, abs=1e-12)
    e = np.eye(4)
    # orthogonal shapes: exactly 0; a zero shape: 0 by definition
    assert np.array_equal(mac(e, e), e) and mac(np.zeros((4, 1)), e).max() == 0.0


def _fraction(v, component):
    """Share of |v|^2 in one strain component (0 eps_x, 1 kappa_x, 2 kappa_y, 3 kappa_z)."""
    w = np.abs(np.asarray(v).reshape(-1, 4)) ** 2
    return w[:, component].sum() / w.sum()


def test_mac_tracking_keeps_crossing_modes_on_their_branches(crossing):
    U = np.arange(10.0, 66.1, 4.0)
    r = flutter_search(crossing, U)
    # the branches identified independently of any tracking, per speed, by the shape of each root:
    # in-plane bending = the root whose strain vector is kappa_z, torsion = the 15-35 Hz root of
    # largest kappa_x share
    f_in, f_tor = [], []
    for lam, vec in zip(r.eigenvalues, r.vectors):
        up = np.flatnonzero((lam.imag > 0) & (lam.imag < 2 * np.pi * 35))
        kz = np.array([_fraction(vec[:, j], 3) for j in up])
        kx = np.array([_fraction(vec[:, j], 1) if lam[j].imag > 2 * np.pi * 15 else 0.0 for j in up])
        assert kz.max() > 0.999  # one pure in-plane root at every speed (decoupled: 1 to round-off)
        f_in.append(lam[up[np.argmax(kz)]].imag / (2 * np.pi))
        f_tor.append(lam[up[np.argmax(kx)]].imag / (2 * np.pi))
    f_in, f_tor = np.array(f_in), np.array(f_tor)
    # the frequencies cross inside the sweep: sorting by frequency swaps the two modes there
    assert f_tor[0] > f_in[0] and f_tor[-1] < f_in[-1]
    lo = np.minimum(f_in, f_tor)
    assert not np.allclose(lo, f_in) and not np.allclose(lo, f_tor)  # the lower one is not one branch
    # the MAC-tracked columns follow the branches: the same roots at every speed (to round-off)
    f = np.abs(r.modes.imag) / (2 * np.pi)
    m_in = int(np.nanargmin(np.abs(f[0] - f_in[0])))
    m_tor = int(np.nanargmin(np.abs(f[0] - f_tor[0])))
    assert f[:, m_in] == pytest.approx(f_in, rel=1e-12)
    assert f[:, m_tor] == pytest.approx(f_tor, rel=1e-12)
    mi, mt = np.nanmin(r.mode_mac[:, m_in]), np.nanmin(r.mode_mac[:, m_tor])
    print(f"\ncrossing at {U[np.argmax(f_tor < f_in)]:g} m/s; step MAC in-plane {mi:.6f}, torsion {mt:.6f}")
    # the step-to-step MAC of both stays near 1 (measured 1.0000 and 0.9993 at 4 m/s steps)
    assert mi > 0.999 and mt > 0.99


def test_flutter_mode_onset_frequency_and_shape(case):
    r = flutter_search(case, U_MAP)
    # the reference result of the envelope (largest growth rate) is kept: 68.5865 m/s; the grid
    # eigenvalues now come with vectors (LAPACK geev with vectors), a round-off-level change: 1e-9
    assert r.flutter_speed_m_s == pytest.approx(68.58654350, abs=1e-6)
    assert r.flutter_mode is not None and r.mode_flutter_refined
    # root finding on the tracked mode's own damping finds the same onset: both refined to a
    # quarter of tol_rel = 1e-3, so they agree to 5e-4
    assert r.mode_flutter_speed_m_s == pytest.approx(r.flutter_speed_m_s, rel=5e-4)
    assert r.mode_flutter_frequency_hz == pytest.approx(r.flutter_frequency_hz, rel=5e-4)
    # the flutter mode is the torsion branch: its strain shape at the onset is mostly twist rate
    # (measured share 0.95), largest component 1
    shape = r.flutter_mode_shape
    print(
        f"\nflutter mode {r.flutter_mode}: onset {r.mode_flutter_speed_m_s:.5f} m/s, twist share {_fraction(shape, 1):.3f}"
    )
    assert _fraction(shape, 1) > 0.8 and np.abs(shape).max() == pytest.approx(1.0, abs=1e-12)
    # the dataset reports it per tracked mode: the flutter mode's damping changes sign at its onset
    ds = flutter_dataset(r)
    z = ds["damping_ratio"].values[:, r.flutter_mode]
    k = int(np.searchsorted(U_MAP, r.mode_flutter_speed_m_s))
    assert z[k - 1] > 0 > z[k] and ds.attrs["flutter_mode"] == r.flutter_mode
    assert "eigenvector correlation" in ds.attrs["mode_tracking"] and ds["tracking_mac"].dims == ("speed", "mode")


def _map_case(**an):
    d = pw.load_case(CASE).model_dump()
    d["analysis"] = {"kind": "flutter_map", "speeds_m_s": {"start": 40.0, "stop": 80.0, "step": 10.0}, **an}
    return d


def test_map_at_one_value_equals_plain_sweep():
    ds = pw.run(_map_case(parameter="root_aoa_deg", values=[0.0]))
    d = _map_case(parameter="root_aoa_deg", values=[0.0])
    d["analysis"] = {"kind": "flutter", "speeds_m_s": d["analysis"]["speeds_m_s"]}
    ref = pw.run(d)
    # the case's own angle (0 deg) and the same grid: the same code path, identical numbers
    assert float(ds["flutter_speed"][0]) == pytest.approx(ref.attrs["flutter_speed_m_s"], rel=1e-12)
    assert float(ds["divergence_speed"][0]) == pytest.approx(ref.attrs["divergence_speed_m_s"], rel=1e-12)
    np.testing.assert_allclose(ds["max_real"].values[:, 0], ref["max_real"].values, rtol=1e-12)  # same roots
    assert ds.attrs["analysis"] == "flutter_map" and ds.attrs["complete"] == 1


def test_flutter_speed_vs_root_aoa_against_separate_sweeps(case):
    aoa = [0.0, 1.0, 2.0, 3.0]
    fm = flutter_map(case, "root_aoa_deg", aoa, U_MAP)
    got = np.array([r.flutter_speed_m_s for r in fm.sweeps])
    # independent check: separate sweeps of the same cases from the undeformed wing, on a shifted
    # grid (31-105 m/s, step 3.7): a different start and different brackets
    alt = np.arange(31.0, 105.1, 3.7)
    ref = np.array([flutter_search(case_at(case, "root_aoa_deg", a), alt).flutter_speed_m_s for a in aoa])
    print("\nroot AoA (deg):", aoa, "\nflutter speed (m/s), map:", got.round(4), "\nseparate sweeps:", ref.round(4))
    # both refined to a quarter of 1e-3 of the speed: agreement to 5e-4
    np.testing.assert_allclose(got, ref, rtol=5e-4)
    # the trend both give (gravity + incidence: the deformed equilibrium moves the onset): not
    # monotone; 1 deg has a hump mode (unstable 50-67 m/s) below the 0 deg onset, from 2 deg the
    # onset is above 94 m/s and falls with the angle (margins: 10 m/s and 0.5 m/s, far above 5e-4)
    assert got[1] < got[0] - 10 and got[2] > got[0] + 10 and got[3] < got[2] - 0.5
    assert fm.complete and [r.starts[0] for r in fm.sweeps] == ["undeformed", "given", "given", "given"]


def test_tip_load_map_matches_case_with_the_load_and_cli(tmp_path):
    import yaml

    p = tmp_path / "map.yaml"
    p.write_text(yaml.safe_dump(_map_case(parameter="tip_load_N", values=[0.0, -2.0])))
    out = tmp_path / "map.nc"
    r = runner.invoke(app, ["run", str(p), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "flutter_map analysis" in r.stdout and "tip_load_N = -2: flutter 67.8" in r.stdout
    ds = xr.load_dataset(out)
    assert ds["max_real"].dims == ("speed", "tip_load_N") and ds["tip_load_N"].attrs["units"] == "N"
    d = _map_case()
    d["analysis"] = {"kind": "flutter", "speeds_m_s": d["analysis"]["speeds_m_s"]}
    d["loads"]["point"] = [{"node": "tip", "force_N": [0.0, 0.0, -2.0]}]
    ref = pw.run(d)
    # the case with the 2 N tip load written out: same equilibria (the map starts from the 0 N
    # one), so the same flutter speed to the refinement's tolerance (5e-4 between two results)
    assert float(ds["flutter_speed"][1]) == pytest.approx(ref.attrs["flutter_speed_m_s"], rel=5e-4)
    r = runner.invoke(app, ["plot", str(out), "-o", str(tmp_path / "png")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "png" / "flutter_map.png").stat().st_size > 5000  # a figure, not an empty canvas


def test_failed_value_recorded_and_map_goes_on(case, monkeypatch):
    real = aero.flutter_search

    def failing(c, *a, **k):
        if c.aerodynamics.root_aoa_deg == 1.0:
            raise SolverError("Newton did not converge (injected)")
        return real(c, *a, **k)

    monkeypatch.setattr(aero, "flutter_search", failing)
    fm = flutter_map(case, "root_aoa_deg", [0.0, 1.0, 2.0], [40.0, 50.0])
    ds = aero.flutter_map_dataset(fm)
    # the failed value is kept as NaN with its reason; the others ran
    assert ds["sweep_failed"].values.tolist() == [0, 1, 0] and not fm.complete
    assert np.isnan(ds["max_real"].values[:, 1]).all() and np.isfinite(ds["max_real"].values[:, [0, 2]]).all()
    assert "root_aoa_deg = 1: Newton did not converge (injected)" in ds.attrs["failure_reasons"]
    assert "the sweep failed at 1 of 3 values (root_aoa_deg = 1)" in fm.status


@pytest.mark.parametrize(
    "an, field",
    [
        ({"parameter": "root_aoa_deg", "values": []}, "analysis.flutter_map.values"),
        ({"parameter": "root_aoa_deg", "values": [0.0, 2.0, 1.0]}, "analysis.flutter_map.values"),
        ({"parameter": "root_aoa_deg", "values": [0.0, 40.0]}, "analysis.flutter_map.values"),
        ({"parameter": "speed_m_s", "values": [0.0, 1.0]}, "analysis.flutter_map.parameter"),
        ({"parameter": "density_kg_m3", "values": [0.1, -0.2]}, "analysis.flutter_map.values"),
        ({"parameter": "density_kg_m3", "values": [0.1], "altitude_m": 1000.0}, "analysis.flutter_map.parameter"),
        ({"values": [0.0]}, "analysis.flutter_map.parameter"),
    ],
)
def test_cli_bad_map_inputs_exit_2_naming_the_field(tmp_path, an, field):
    import yaml

    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump(_map_case(**an)))
    r = runner.invoke(app, ["run", str(p), "-o", str(tmp_path / "f.nc")])
    assert r.exit_code == 2, r.output  # bad input
    assert field in r.output, r.output  # the error names the field
    assert not (tmp_path / "f.nc").exists()  # nothing computed or written
