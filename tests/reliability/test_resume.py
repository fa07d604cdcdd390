"""A dynamic run killed part-way (SIGKILL: no handler runs) and resumed from its checkpoint
(``piezowing run CASE -o OUT --resume``) ends with the file an uninterrupted run writes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

import piezowing as pw
from piezowing import results
from piezowing.case import case_to_yaml

CLI = [sys.executable, "-m", "piezowing.cli"]


def _case(tmp_path: Path) -> Path:
    d = yaml.safe_load(case_to_yaml(pw.load_case("seed_wing_lco_harvesting")))
    d["analysis"]["t_end_s"] = 12.0  # 12000 steps in 6 chunks of 2000
    p = tmp_path / "lco.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def _run(args, **kw):
    return subprocess.run(CLI + ["run", *map(str, args), "-q"], capture_output=True, text=True, timeout=900, **kw)


def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path):
    case = _case(tmp_path)
    full = tmp_path / "full.nc"
    r = _run([case, "-o", full])
    assert r.returncode == 0, r.stderr
    part = tmp_path / "part.nc"
    ckpt = tmp_path / "part.nc.checkpoint.npz"
    proc = subprocess.Popen(
        CLI + ["run", str(case), "-o", str(part), "-q", "--checkpoint-every", "1e-6"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.time() + 600
        while not ckpt.exists() and proc.poll() is None and time.time() < deadline:
            time.sleep(0.02)
        assert ckpt.exists(), "no checkpoint was written before the run ended"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL  # killed, not finished
    assert not part.exists()  # nothing was written: the result exists only once complete
    r = _run([case, "-o", part, "--resume"])
    assert r.returncode == 0, r.stderr
    assert not ckpt.exists()  # a completed run removes its checkpoint
    a, b = results.load(full), results.load(part)
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        # the same chunks and the same arithmetic: equal to the last bit (round-off allowed)
        np.testing.assert_allclose(b[name].values, a[name].values, rtol=1e-12, atol=0, err_msg=name)
    for k in ("steps", "newton_iterations", "complete"):
        assert a.attrs[k] == b.attrs[k]


def test_resume_errors_name_the_reason(tmp_path):
    case = _case(tmp_path)
    r = _run([case, "-o", tmp_path / "x.nc", "--resume"])
    assert r.returncode == 2 and "no checkpoint" in r.stderr
    (tmp_path / "x.nc.checkpoint.npz").write_bytes(b"not a checkpoint")
    r = _run([case, "-o", tmp_path / "x.nc", "--resume"])
    assert r.returncode == 2 and "cannot be read" in r.stderr
    r = _run(["seed_wing_static", "-o", tmp_path / "s.nc", "--resume"])
    assert r.returncode == 2 and "only a dynamic analysis" in r.stderr
