"""piezowing: nonlinear strain-based beams with piezoelectric harvesters, aerodynamics and gusts.

Quick start::

    import piezowing as pw
    ds = pw.run(pw.load_case("seed_wing_tip_sine"))
"""

__version__ = "0.1.0"


#: hash of the sources of the modules that define compiled kernels (keys the caches)
_SOURCE_HASH = ""


def _numba_cache_dir() -> None:
    """Key the on-disk Numba cache by a hash of this package's sources.

    Numba invalidates a cached function only when its own file changes, not when a kernel it
    calls does; a cache directory per source hash makes every edit or upgrade start clean.
    An explicit NUMBA_CACHE_DIR is respected. Also sets NUMBA_OPT=1 unless it is set already
    (or numba was imported first).
    """
    import hashlib
    import os
    import sys
    from pathlib import Path

    # LLVM optimization level of the kernels: 2 compiled in about half the time of numba's
    # default 3, 1 in ~10 % less than 2 (18 vs 20 s fresh), and the time-stepping loop runs as
    # fast at all three (limit cycle: 306-308 us/step at 1 and 2; benchmarks/run_all.py);
    # NUMBA_OPT wins
    opt = os.environ.setdefault("NUMBA_OPT", "1") if "numba" not in sys.modules else "preset"
    root = Path(__file__).parent
    h = hashlib.sha1()
    for p in sorted(root.rglob("*.py")):
        src = p.read_bytes()
        if b"njit" not in src:  # only modules that define compiled kernels matter
            continue
        h.update(p.relative_to(root).as_posix().encode())
        h.update(src)
    global _SOURCE_HASH
    _SOURCE_HASH = h.hexdigest()
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    h.update(f"opt={opt}".encode())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    path = base / "piezowing" / "numba" / h.hexdigest()[:16]
    os.environ["NUMBA_CACHE_DIR"] = str(path)
    if "numba" in sys.modules:  # numba already configured: point it there directly
        sys.modules["numba"].config.CACHE_DIR = str(path)


_numba_cache_dir()

from .case import Case, CaseError, builtin_cases, load_case  # noqa: E402
from .api import run  # noqa: E402
from .solvers.common import SolverError  # noqa: E402

__all__ = ["Case", "CaseError", "SolverError", "builtin_cases", "load_case", "run", "__version__"]
