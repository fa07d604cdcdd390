"""Results are never lost: output paths checked before a run, atomic writes, partial results.

In-process tests (fast) of the output checks, the atomic writer under injected faults, the
partial results of stopped runs and sweeps, the readers' warnings and the energy-balance flag.
The signal tests on real processes are in test_signals.py.
"""

from __future__ import annotations

import errno
import os
import signal

import numpy as np
import pytest
import xarray as xr
import yaml
from typer.testing import CliRunner

import piezowing as pw
from piezowing import cli, output, results
from piezowing.build import build_model
from piezowing.case import case_to_yaml
from piezowing.interrupts import stop_requests
from piezowing.model.parameters import with_flight_condition
from piezowing.solvers.dynamic import simulate
from piezowing.solvers.genalpha import GeneralizedAlpha
from piezowing.solvers.stability import flutter_sweep
from piezowing.solvers.static import solve_static

runner = CliRunner()


def invoke(*args):
    return runner.invoke(cli.app, [str(a) for a in args])


def _case_dict(name: str) -> dict:
    return yaml.safe_load(case_to_yaml(pw.load_case(name)))


def _write_case(path, d) -> str:
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return str(path)


@pytest.fixture(scope="module")
def long_case(tmp_path_factory):
    """A dynamic case that would run for minutes: a bad output must be found before it starts."""
    d = _case_dict("seed_wing_tip_sine")
    d["analysis"]["t_end_s"] = 1000.0
    return _write_case(tmp_path_factory.mktemp("long") / "long.yaml", d)


@pytest.fixture(scope="module")
def short_result(tmp_path_factory):
    d = _case_dict("seed_wing_tip_sine")
    d["analysis"].update(t_end_s=0.05, dt_s=0.001, output_every=1)
    ds = pw.run(pw.load_case(d))
    path = tmp_path_factory.mktemp("res") / "short.nc"
    results.save(ds, path)
    return path


# ----------------------------------------------------------------------------------------
# output paths are checked before the run (exit 2, with the reason)
# ----------------------------------------------------------------------------------------
def _file_as_folder(tmp, case):
    (tmp / "file").write_text("x")
    return tmp / "file" / "out.nc"


def _link_to_case(tmp, case):
    os.symlink(case, tmp / "case.nc")
    return tmp / "case.nc"


@pytest.mark.parametrize(
    "make_bad, reason",
    [
        (lambda tmp, case: tmp, "is a directory"),
        (lambda tmp, case: tmp / "out.txt", "must end in .nc"),
        (lambda tmp, case: "/proc/piezowing-no-such-dir/out.nc", "cannot create files"),
        (_file_as_folder, "is not a directory"),
        (_link_to_case, "input case file"),
    ],
)
def test_run_rejects_bad_output_before_running(long_case, tmp_path, make_bad, reason):
    bad = make_bad(tmp_path, long_case)
    r = invoke("run", long_case, "-o", bad)
    # a 1000 s run takes minutes: exit 2 within this test means it never started
    assert r.exit_code == 2, r.output
    assert reason in r.output and "Traceback" not in r.output


def test_run_refuses_to_overwrite_its_case_file(tmp_path):
    case = tmp_path / "case.nc"  # an odd name, but a valid case: the check compares the files
    case.write_text(case_to_yaml(pw.load_case("seed_wing_static")))
    before = case.read_bytes()
    r = invoke("run", case, "-o", case)
    assert r.exit_code == 2 and "input case file" in r.output
    assert case.read_bytes() == before


def test_flutter_plot_vtk_reject_bad_outputs(short_result, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    r = invoke("flutter", "seed_wing_flutter", "--speeds", "20:80:5", "-o", tmp_path)
    assert r.exit_code == 2 and "is a directory" in r.output
    r = invoke("flutter", "seed_wing_flutter", "--speeds", "20:80:5", "--plot", f)
    assert r.exit_code == 2 and "not a directory" in r.output
    for cmd in ("plot", "vtk"):
        r = invoke(cmd, short_result, "-o", f)
        assert r.exit_code == 2 and "not a directory" in r.output, (cmd, r.output)
    assert f.read_text() == "x"


# ----------------------------------------------------------------------------------------
# atomic writes: a failed write leaves the previous file intact and no temporary file
# ----------------------------------------------------------------------------------------
def _dataset(value: float) -> xr.Dataset:
    return xr.Dataset({"a": ("t", np.full(1000, value))})


def test_failed_write_keeps_previous_file(tmp_path, monkeypatch):
    path = tmp_path / "r.nc"
    results.save(_dataset(1.0), path)
    before = path.read_bytes()

    def disk_full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(output, "_fsync", disk_full)
    with pytest.raises(OSError, match="No space"):
        results.save(_dataset(2.0), path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.nc"]  # no stray temporary file


def test_interrupted_write_keeps_previous_file(tmp_path, monkeypatch):
    path = tmp_path / "r.nc"
    results.save(_dataset(1.0), path)
    before = path.read_bytes()

    class Killed(BaseException):
        pass

    def killed(fd):
        raise Killed

    monkeypatch.setattr(output, "_fsync", killed)
    with pytest.raises(Killed):
        results.save(_dataset(2.0), path)
    assert path.read_bytes() == before and len(list(tmp_path.iterdir())) == 1


def test_signal_during_write_is_held_until_the_file_is_complete(tmp_path, monkeypatch):
    """Two Ctrl-C during the write: the file is written whole, then the interrupt is raised."""
    path = tmp_path / "r.nc"
    real = output._fsync

    def interrupted_twice(fd):
        os.kill(os.getpid(), signal.SIGINT)
        os.kill(os.getpid(), signal.SIGINT)
        real(fd)

    monkeypatch.setattr(output, "_fsync", interrupted_twice)
    with pytest.raises(KeyboardInterrupt):
        results.save(_dataset(3.0), path)
    assert float(results.load(path)["a"][0]) == 3.0
    assert len(list(tmp_path.iterdir())) == 1


def test_cli_write_failure_exit_1_and_old_file_kept(tmp_path, monkeypatch):
    path = tmp_path / "s.nc"
    assert invoke("run", "seed_wing_static", "-o", path, "-q").exit_code == 0
    before = path.read_bytes()
    monkeypatch.setattr(output, "_fsync", lambda fd: (_ for _ in ()).throw(OSError(errno.ENOSPC, "No space left")))
    r = invoke("run", "seed_wing_static", "-o", path, "-q")
    assert r.exit_code == 1 and "cannot write" in r.output and "unchanged" in r.output
    assert path.read_bytes() == before and len(list(tmp_path.iterdir())) == 1


@pytest.fixture
def small_filesystem(tmp_path):
    """A 256 kB tmpfs (needs mount rights; skipped where the machine does not give them)."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    if os.geteuid() != 0 or os.system(f"mount -t tmpfs -o size=256k tmpfs {mnt} 2>/dev/null") != 0:
        pytest.skip("cannot mount a small file system here")
    yield mnt
    os.system(f"umount {mnt}")


def test_full_disk_keeps_previous_result(small_filesystem):
    path = small_filesystem / "r.nc"
    results.save(_dataset(1.0), path)
    before = path.read_bytes()
    big = xr.Dataset({"a": ("t", np.random.default_rng(0).standard_normal(100_000))})  # 800 kB > 256 kB
    with pytest.raises(OSError):
        results.save(big, path)
    assert path.read_bytes() == before
    assert [p.name for p in small_filesystem.iterdir()] == ["r.nc"]


# ----------------------------------------------------------------------------------------
# partial results
# ----------------------------------------------------------------------------------------
def _tip_sine_arrays():
    m = build_model(pw.load_case("seed_wing_tip_sine"))
    lay = m.layout
    x0 = lay.zeros()
    x0[lay.strain] = m.arrays.beam.eps0
    return m.arrays, x0, lay.zeros()


def test_last_step_kept_when_the_span_is_not_a_multiple_of_output_every():
    sa, x0, v0 = _tip_sine_arrays()
    res = simulate(sa, x0, v0, 0.1, GeneralizedAlpha(1e-3, 0.9), output_every=7)
    # 100 steps, samples every 7: the last sample at step 98, then the final step 100
    assert res.complete
    assert res.t[-1] == pytest.approx(0.1, abs=1e-12)  # the state at t_end is kept
    assert res.t[-2] == pytest.approx(0.098, abs=1e-12)
    ref = simulate(sa, x0, v0, 0.1, GeneralizedAlpha(1e-3, 0.9), output_every=1)
    np.testing.assert_allclose(res.x[-1], ref.x[-1], rtol=0, atol=1e-14)  # same steps: same state
    np.testing.assert_allclose(res.energy[-1], ref.energy[-1], rtol=1e-12, atol=1e-18)


def test_stop_request_keeps_steps_and_names_the_signal():
    sa, x0, v0 = _tip_sine_arrays()
    calls = []

    def progress(t, rate, done, total):
        calls.append(done)
        if len(calls) == 2:
            os.kill(os.getpid(), signal.SIGINT)

    res = simulate(sa, x0, v0, 10.0, GeneralizedAlpha(1e-3, 0.9), output_every=10, progress=progress, chunk_steps=500)
    assert res.status == 3 and res.signal == signal.SIGINT
    assert res.steps == 1000  # stopped after the second chunk of 500 steps
    assert res.t[-1] == pytest.approx(1.0, abs=1e-12)
    assert res.message.startswith("interrupted by user (SIGINT) at t = 1 s")


def test_newton_failure_keeps_last_accepted_step_between_samples():
    """A tip force that jumps to 1e9 N at t = 0.0125 s: Newton fails there; the last accepted
    step (between two samples of every 10th step) is the last row kept."""
    d = _case_dict("seed_wing_tip_sine")
    d["loads"]["point"] = [
        {
            "node": "tip",
            "force_N": [0.0, 0.0, 1.0],
            "time": {"kind": "table", "t_s": [0.0, 0.0125, 0.01251], "value": [0.0, 0.0, 1e9]},
        }
    ]
    d["analysis"].update(t_end_s=0.05, output_every=7)
    ds = pw.run(pw.load_case(d))
    assert ds.attrs["complete"] == 0 and "Newton" in ds.attrs["status"]
    t = ds["time"].values
    dt = d["analysis"]["dt_s"]
    t_last = float(ds.attrs["status"].split("at t = ")[1].split(" s")[0])  # the last accepted step
    k = round(t_last / dt)
    assert k % 7 != 0  # premise: the last accepted step is not a regular sample
    assert t[-1] == pytest.approx(t_last, rel=1e-5)  # printed to 6 digits
    assert t[-2] == pytest.approx((k // 7) * 7 * dt, abs=1e-12)  # the regular sample before it


def test_readers_warn_on_incomplete_results(short_result, tmp_path):
    ds = results.load(short_result)
    ds.attrs.update(complete=0, status="interrupted by SIGTERM at t = 0.05 s")
    part = tmp_path / "part.nc"
    results.save(ds, part)
    with pytest.warns(results.IncompleteResultWarning, match="SIGTERM"):
        ds2 = results.load(part)
    for reader in (
        lambda: results.rms(ds2, "voltage"),
        lambda: __import__("piezowing.plots", fromlist=["plot_result"]).plot_result(ds2, tmp_path / "p"),
        lambda: __import__("piezowing.vtk", fromlist=["write_vtk_series"]).write_vtk_series(ds2, tmp_path / "v"),
    ):
        with pytest.warns(results.IncompleteResultWarning):
            reader()
    for cmd in (["rms", part], ["plot", part, "-o", tmp_path / "p2"], ["vtk", part, "-o", tmp_path / "v2"]):
        r = invoke(*cmd)
        assert r.exit_code == 0 and "warning: this result is incomplete" in r.output, (cmd, r.output)


def test_flutter_sweep_stopped_keeps_speeds_computed():
    m = build_model(pw.load_case("seed_wing_flutter"))
    sa = m.arrays
    seen = []

    def sa_at(U):
        seen.append(U)
        if len(seen) == 3:
            os.kill(os.getpid(), signal.SIGINT)  # arrives during the third speed
        return with_flight_condition(sa, speed_m_s=float(U))

    def solve_eq(s):
        st = solve_static(s)
        return st.x, st.v

    res = flutter_sweep(sa_at, solve_eq, np.arange(10.0, 60.0, 5.0))
    assert not res.complete and "interrupted by user" in res.status
    # the speed in progress completes, then the sweep stops: 3 of 10 speeds kept
    assert res.speeds_m_s.tolist() == [10.0, 15.0, 20.0] and len(res.eigenvalues) == 3


def test_flutter_sweep_failed_solve_keeps_speeds_computed():
    m = build_model(pw.load_case("seed_wing_flutter"))
    sa = m.arrays

    def solve_eq(s):
        if s.aero.U > 22.0:
            raise pw.SolverError("Newton did not converge (injected)")
        st = solve_static(s)
        return st.x, st.v

    res = flutter_sweep(lambda U: with_flight_condition(sa, speed_m_s=float(U)), solve_eq, np.arange(10.0, 60.0, 5.0))
    # the failed speeds are recorded and the sweep goes on (issue 28): every speed kept
    assert "failed at 7 of 10 speeds (25, 30, 35, 40, 45, 50, 55 m/s)" in res.status
    assert "injected" in res.failure_reasons[3] and res.failed_speeds_m_s == list(np.arange(25.0, 60.0, 5.0))
    assert res.speeds_m_s.tolist() == list(np.arange(10.0, 60.0, 5.0)) and len(res.eigenvalues) == 10
    assert all(e.size == 0 for e in res.eigenvalues[3:]) and np.isnan(res.max_real[3:]).all()


def test_stop_requests_restore_handlers():
    before = signal.getsignal(signal.SIGINT)
    with stop_requests() as req:
        os.kill(os.getpid(), signal.SIGINT)
        os.kill(os.getpid(), signal.SIGINT)
    assert req.signum == signal.SIGINT and req.count == 2
    assert signal.getsignal(signal.SIGINT) is before


# ----------------------------------------------------------------------------------------
# a run whose energy balance does not close is not a clean success
# ----------------------------------------------------------------------------------------
def test_energy_balance_flagged_on_absurd_stiffness(tmp_path):
    d = _case_dict("seed_wing_tip_sine")
    for s in d["beam"]["segments"]:
        s["stiffness"]["K11_N"] *= 1e300
    d["analysis"]["t_end_s"] = 0.2
    path = _write_case(tmp_path / "absurd.yaml", d)
    with pytest.warns(results.EnergyBalanceWarning):
        ds = pw.run(pw.load_case(path))
    # measured: the damping's work is -1.6e260 J, all created energy: the measure saturates at 0.5
    assert ds.attrs["energy_balance_ok"] == 0
    assert ds.attrs["energy_balance_relative"] > results.ENERGY_BALANCE_FAIL
    r = invoke("run", path, "-o", tmp_path / "absurd.nc", "-q")
    assert r.exit_code == 1 and "not trustworthy" in r.output and "RuntimeWarning" not in r.output
    assert (tmp_path / "absurd.nc").exists()  # kept for inspection, flagged


def test_energy_balance_closes_on_the_default_case(short_result):
    ds = results.load(short_result)
    assert ds.attrs["energy_balance_ok"] == 1
    assert ds.attrs["energy_balance_relative"] < 1e-4  # measured 2e-6 over 5 s at the default step
