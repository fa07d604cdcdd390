"""Ahead-of-time compilation: the machinery that builds the compiled layer's entry points into
one extension module, loads it, and routes calls to it (the entries themselves are declared in
:mod:`piezowing.kernels`; this module imports nothing else of the package).

Numba compiles a kernel the first time it is called and caches it on disk; the first run of a
fresh installation therefore spends 35-55 s compiling (docs/performance.md, "Start-up").
``piezowing compile`` (:func:`piezowing.kernels.build`) compiles the kernels that Python calls -- the
evaluation (residual, tangent columns, energies), the fixed-step and error-controlled step
loops, the kinematics the results and the modal solvers call -- with Numba's ahead-of-time
compiler (``numba.pycc``) into one extension module. Later processes import it (~0.1 s) and
compile nothing for these entries, whatever the state of Numba's cache.

The module is built for this machine's CPU (as the JIT is) and stored beside Numba's cache,
under a name keyed by a hash of the kernels' sources and of the Python, NumPy, Numba and CPU it
was built for: an edit, an upgrade or another machine finds no module of its key and uses the
JIT kernels, as before. ``PIEZOWING_AOT=0`` turns the module off; ``PIEZOWING_AOT_DIR``
chooses its directory.

Each entry (:class:`Entry`) checks its arguments' types against the exported signature before
calling the compiled code, which (unlike a JIT dispatcher) would read wrongly typed arrays as
they lie in memory; arguments of other types go to the JIT kernel. The compiled code is the
same Numba code as the JIT's, called directly rather than through the step loop's function
pointers, so results agree with the JIT path to rounding (``tests/test_aot.py``).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.machinery
import importlib.util
import os
import pickle
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

#: the name of the extension module (before its key)
MODULE_PREFIX = "_piezowing_kernels_"
#: Numba versions whose ahead-of-time compiler (numba.pycc) takes the kernels' flags as built here
#: (see :func:`_kernel_flags`); with another version the module is built with pycc's own flags
TESTED_NUMBA = ("0.68",)


def enabled() -> bool:
    """Whether compiled entries may be used (``PIEZOWING_AOT`` is not "0")."""
    return os.environ.get("PIEZOWING_AOT", "1") != "0"


def directory() -> Path:
    """Where the extension module is stored (``PIEZOWING_AOT_DIR``, else the user cache)."""
    if "PIEZOWING_AOT_DIR" in os.environ:
        return Path(os.environ["PIEZOWING_AOT_DIR"])
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "piezowing" / "aot"


@functools.cache
def source_hash() -> str:
    """Hash of the sources of the package's modules that define compiled kernels (read once per
    process: the code this process runs is the code it imported)."""
    root = Path(__file__).parent
    h = hashlib.sha1()
    for p in sorted(root.rglob("*.py")):
        src = p.read_bytes()
        if b"njit" not in src:  # only modules that define compiled kernels matter
            continue
        h.update(p.relative_to(root).as_posix().encode())
        h.update(src)
    return h.hexdigest()


def key() -> str:
    """Hash of the kernels' sources and of the Python, NumPy, Numba and CPU they are built for
    (not of Numba's optimization level: the module's code is its own, whatever the JIT's level)."""
    import llvmlite.binding as ll
    import numba

    h = hashlib.sha1()
    h.update(source_hash().encode())
    h.update(f"{sys.version}|{np.__version__}|{numba.__version__}".encode())
    h.update(ll.get_host_cpu_name().encode())
    h.update(ll.get_host_cpu_features().flatten().encode())
    return h.hexdigest()[:16]


def _signatures_path(module: Path) -> Path:
    """The exported signatures stored beside ``module`` (a pickle of Numba types)."""
    return module.parent / (module.name.split(".")[0] + ".sigs.pkl")


def module_path() -> Path:
    """The extension module this installation would load (it may not exist)."""
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    return directory() / f"{MODULE_PREFIX}{key()}{suffix}"


def flags_supported() -> bool:
    """Whether this Numba is one whose pycc the kernels' flags are given to (:data:`TESTED_NUMBA`)."""
    import numba

    return any(numba.__version__.startswith(v + ".") or numba.__version__ == v for v in TESTED_NUMBA)


@contextlib.contextmanager
def _kernel_flags():
    """pycc compiles the exported functions with flags of its own (it has no public option for
    them): give them the error model and the fused multiply-adds of the package's kernels
    (``piezowing._jit``) for the duration of the build, and restore pycc afterwards. Only for the
    Numba versions this is tested with (:data:`TESTED_NUMBA`); elsewhere the module is built
    with pycc's defaults (a warning says so), and its results agree with the JIT's to rounding
    all the same, except that a division by zero raises instead of giving inf."""
    if not flags_supported():
        import warnings

        import numba

        warnings.warn(
            f"piezowing compile: Numba {numba.__version__} is not among the tested versions "
            f"{TESTED_NUMBA}; the module is built with pycc's default flags",
            RuntimeWarning,
            stacklevel=3,
        )
        yield
        return
    import numba.pycc.compiler as pycc_compiler
    from numba.core import cpu

    from ._jit import ERROR_MODEL, FASTMATH

    base = pycc_compiler.Flags

    class Flags(base):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.error_model = ERROR_MODEL
            self.fastmath = cpu.FastMathOptions(set(FASTMATH))

    pycc_compiler.Flags = Flags
    try:
        yield
    finally:
        pycc_compiler.Flags = base


def build(exports, force: bool = False, verbose: bool = False) -> tuple[Path, float]:
    """Compile ``exports`` into the extension module (see the module docstring).

    ``exports()`` returns ``{name: (python_function, numba_signature)}``, the entries to compile
    (:func:`piezowing.kernels.exports`); it is called only when the module is to be built.
    Returns the module's path and the seconds spent (0 when it exists already and not ``force``).
    Needs a C compiler (Numba's pycc links the module with the platform's compiler).
    """
    import warnings

    from numba.core.errors import NumbaExperimentalFeatureWarning, NumbaPendingDeprecationWarning

    with warnings.catch_warnings():  # pycc is "pending deprecation" since Numba 0.57, still shipped
        warnings.simplefilter("ignore", NumbaPendingDeprecationWarning)
        from numba.pycc import CC

    target = module_path()
    if target.exists() and _signatures_path(target).exists() and not force:
        return target, 0.0
    t0 = time.perf_counter()
    table = exports()
    sigs = {k: sig for k, (_, sig) in table.items()}
    funcs = {k: fn for k, (fn, _) in table.items()}
    name = target.name.split(".")[0]
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        cc = CC(name)
        cc.output_dir = tmp
        cc.target_cpu = "host"  # as the JIT: the key names the CPU
        cc.verbose = verbose
        for entry, sig in sigs.items():
            cc.export(entry, sig)(funcs[entry])
        with warnings.catch_warnings(), _kernel_flags():
            warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
            cc.compile()
        built = next(Path(tmp).glob(name + "*"))
        with open(Path(tmp) / (name + ".sigs.pkl"), "wb") as f:
            pickle.dump({k: tuple(s.args) for k, s in sigs.items()}, f)
        # signatures first, then the module under its final name (a reader sees both or neither)
        os.replace(Path(tmp) / (name + ".sigs.pkl"), _signatures_path(target))
        os.replace(built, target)
    reset()
    return target, time.perf_counter() - t0


def remove_stale() -> int:
    """Delete modules of other keys from :func:`directory` (returns how many)."""
    d = directory()
    keep = module_path().name.split(".")[0]
    n = 0
    if d.is_dir():
        for p in d.glob(MODULE_PREFIX + "*"):
            if not p.name.startswith(keep):
                try:
                    p.unlink()
                    n += 1
                except OSError:
                    pass
    return n


# ---------------------------------------------------------------------------------------------
# loading and calling

_STATE: dict = {}


def loaded():
    """(module, signatures) of the compiled kernels, or (None, None) where there is none."""
    if "module" in _STATE:
        return _STATE["module"], _STATE["sigs"]
    mod = sigs = None
    if enabled():
        path = module_path()
        sig_path = _signatures_path(path)
        if path.exists() and sig_path.exists():
            try:
                with open(sig_path, "rb") as f:
                    sigs = pickle.load(f)
                spec = importlib.util.spec_from_file_location(path.name.split(".")[0], path)
                mod = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(mod)
            except Exception as err:  # noqa: BLE001 - an unusable module means the JIT kernels
                import warnings

                warnings.warn(
                    f"piezowing: the ahead-of-time module {path} could not be loaded "
                    f"({type(err).__name__}: {err}); the kernels are compiled on first use "
                    "instead ('piezowing compile --force' rebuilds it)",
                    RuntimeWarning,
                    stacklevel=2,
                )
                mod = sigs = None
    _STATE["module"], _STATE["sigs"] = mod, sigs
    return mod, sigs


def _checker(arg_types):
    """A function telling whether Python values have exactly the Numba types ``arg_types``
    (C-contiguous writeable arrays of the dtype and rank, Python/NumPy scalars, the model)."""
    from numba import types

    checks = []
    for t in arg_types:
        if isinstance(t, types.Array):
            checks.append(("a", np.dtype(str(t.dtype)), t.ndim))
        elif isinstance(t, types.BaseNamedTuple):
            checks.append(("nt", t))
        elif isinstance(t, types.BaseTuple):
            checks.append(("t", [(np.dtype(str(e.dtype)), e.ndim) for e in t.types]))
        elif t == types.boolean:
            checks.append(("b",))
        elif isinstance(t, types.Integer):
            checks.append(("i",))
        elif isinstance(t, types.Float):
            checks.append(("f",))
        else:  # pragma: no cover - no other argument types are exported
            raise TypeError(f"no check for argument type {t}")
    seen: dict = {}
    typed: dict = {}  # structure fingerprint (_fingerprint) -> whether it has the exported type

    def _array(x, dt, nd):
        return type(x) is np.ndarray and x.dtype == dt and x.ndim == nd and x.flags.c_contiguous and x.flags.writeable

    def check(args):
        if len(args) != len(checks):
            return False
        for x, c in zip(args, checks):
            k = c[0]
            if k == "a":
                if not _array(x, c[1], c[2]):
                    return False
            elif k == "f":
                if not isinstance(x, (float, np.floating)):
                    return False
            elif k == "i":
                if not isinstance(x, (int, np.integer)) or isinstance(x, (bool, np.bool_)):
                    return False
            elif k == "b":
                if not isinstance(x, (bool, np.bool_)):
                    return False
            elif k == "t":
                if type(x) is not tuple or len(x) != len(c[1]):
                    return False
                for xe, (dt, nd) in zip(x, c[1]):
                    if not _array(xe, dt, nd):
                        return False
            else:  # the model's arrays: typed once per object, and once per structure
                hit = seen.get(id(x))
                if hit is None or hit[0] is not x:
                    fp = _fingerprint(x)
                    ok = typed.get(fp)
                    if ok is None:
                        import numba

                        try:
                            ok = numba.typeof(x) == c[1]
                        except Exception:  # noqa: BLE001 - untypeable: not the exported type
                            ok = False
                        if len(typed) > 64:
                            typed.clear()
                        typed[fp] = ok
                    if len(seen) > 64:
                        seen.clear()
                    hit = seen[id(x)] = (x, ok)
                if not hit[1]:
                    return False
        return True

    return check


def _fingerprint(x):
    """What Numba's type of ``x`` depends on, for nested (named) tuples of arrays and scalars: the
    tuple types, and each array's dtype, rank, layout flags, writeability and alignment. Two
    models of one structure (a sweep's speeds) share it, so the exported type is checked once
    for them (``numba.typeof`` of a model costs ~0.7 ms)."""
    if type(x) is np.ndarray:
        f = x.flags
        return (x.dtype.str, x.ndim, f.c_contiguous, f.f_contiguous, f.writeable, f.aligned)
    if isinstance(x, tuple):
        return (type(x), tuple(_fingerprint(e) for e in x))
    return type(x)


class Entry:
    """A kernel called from Python: the compiled entry where there is one and the arguments
    have its types, else the JIT kernel ``jit``. ``calls`` counts the calls that went to the
    compiled entry and ``fallbacks`` those that went to the JIT with a compiled entry present."""

    __slots__ = ("name", "jit", "_fn", "_check", "calls", "fallbacks")

    def __init__(self, name: str, jit):
        self.name = name
        self.jit = jit
        self._fn = None
        self._check = None
        self.calls = 0
        self.fallbacks = 0

    def _resolve(self):
        mod, sigs = loaded()
        fn = getattr(mod, self.name, None) if mod is not None else None
        if fn is None or self.name not in sigs:
            self._fn = False
        else:
            self._check = _checker(sigs[self.name])
            self._fn = fn
        return self._fn

    def _resolved(self):
        """The compiled function, or False where there is none."""
        return self._fn if self._fn is not None else self._resolve()

    def reset(self) -> None:
        """Forget the resolved module (after :func:`build` or a change of ``PIEZOWING_AOT``)."""
        self._fn = None
        self._check = None

    @property
    def compiled(self) -> bool:
        """Whether a compiled entry is available."""
        return self._resolved() is not False

    def pick(self, *args):
        """The function a call with ``args`` would run (the compiled entry or the JIT kernel),
        for loops whose calls all have the types of ``args``."""
        fn = self._resolved()
        if fn is not False and self._check(args):
            return fn
        return self.jit

    def __call__(self, *args):
        fn = self._resolved()
        if fn is not False:
            if self._check(args):
                self.calls += 1
                return fn(*args)
            self.fallbacks += 1
        return self.jit(*args)


#: every entry, by name (registered by the compiled layer, piezowing.kernels)
ENTRIES: dict[str, Entry] = {}


def entry(name: str, jit) -> Entry:
    """The :class:`Entry` for kernel ``name`` (one per name)."""
    e = ENTRIES.get(name)
    if e is None:
        e = ENTRIES[name] = Entry(name, jit)
    return e


def reset() -> None:
    """Forget the loaded module in every entry (after :func:`build`, or to honour a changed
    ``PIEZOWING_AOT`` in this process)."""
    _STATE.clear()
    for e in ENTRIES.values():
        e.reset()
