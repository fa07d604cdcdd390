"""Test configuration: makes ``tests/reference_solutions`` importable as ``reference_solutions``,
and gives the test run a Numba cache keyed by the package's kernel sources.

Numba invalidates a cached kernel only when its own file changes, not when a kernel it calls
(and inlines) does; a developer who edits one module and reruns the tests would otherwise get
stale compiled callers. The package itself sets no environment variable; the test harness does,
for its own process and the processes it starts, unless NUMBA_CACHE_DIR is already set.
"""

import importlib.util
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))


def _kernel_source_hash() -> str:
    """:func:`piezowing.aot.source_hash`, from the module file alone: importing the package would
    import Numba before its cache directory is set (aot.py imports nothing of the package at its
    top level)."""
    path = Path(__file__).resolve().parents[1] / "src" / "piezowing" / "aot.py"
    spec = importlib.util.spec_from_file_location("_piezowing_aot_for_tests", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.source_hash()[:16]


if "NUMBA_CACHE_DIR" not in os.environ and "numba" not in sys.modules:
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    os.environ["NUMBA_CACHE_DIR"] = str(base / "piezowing" / "numba-tests" / _kernel_source_hash())
