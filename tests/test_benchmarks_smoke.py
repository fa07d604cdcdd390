"""The benchmark suite runs (its quick mode); timings are reported, never asserted."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_benchmark_suite_quick_runs():
    out = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "run_all.py"), "--quick"],
        capture_output=True,
        text=True,
        timeout=1500,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert "limit cycle with harvesting" in out.stdout
    data = json.loads((ROOT / "benchmarks" / "results" / "benchmarks_quick.json").read_text())
    # every benchmark produced a row with a positive wall time
    assert len(data["rows"]) == 5 and all(r["wall_s"] > 0 for r in data["rows"])


def test_static_benchmark_quick_runs():
    out = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "bench_static.py"), "--quick"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    data = json.loads((ROOT / "benchmarks" / "results" / "bench_static_quick.json").read_text())
    # every table has its rows, with positive times; the two sweeps find the same flutter speed
    assert len(data["mattiasson"]) == 4 and all(r["solve_ms"] > 0 for r in data["mattiasson"])
    assert data["seed_wing"]["static_solver_ms"] > 0 and len(data["mesh"]) == 2
    f = data["flutter"]
    assert abs(f["flutter_speed_m_s"] - f["reference_flutter_speed_m_s"]) < 1e-6 * f["flutter_speed_m_s"]
