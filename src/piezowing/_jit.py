"""The package's kernel decorator: ``numba.njit`` with NumPy's floating-point error model and
fused multiply-adds.

Under Numba's default (``error_model="python"``) every division checks its divisor and may raise
``ZeroDivisionError``. Those raise paths also keep Numba's reference-count pruning from removing
the increments and decrements of array arguments: a kernel that takes the model's arrays
(``SystemArrays``, 40 arrays) and divides anywhere, or calls a helper that does, counts each of
them up on entry and down on exit, 80 calls per call (docs/performance.md, eleventh round). With
``error_model="numpy"`` a division by zero gives inf or nan, as NumPy does; the solvers check
every residual for non-finite values and stop with a message, so no error goes unnoticed.

``fastmath={"contract"}`` lets LLVM fuse a multiplication and the addition that uses it into one
FMA instruction (one rounding instead of two). The kernels are chains of small dot products whose
latency sets their speed; the 100 s limit cycle ran 10-15 % faster in alternating runs
(docs/performance.md, eleventh round). Only contraction: no reassociation and no assumptions about
non-finite values, so a NaN still shows, and every kernel gets the same flag (a flag on one kernel
spreads into the callees it shares with others). Results change at the level of rounding.
"""

from __future__ import annotations

import numba


def njit(*args, **kwargs):
    """``numba.njit`` with ``error_model="numpy"`` and ``fastmath={"contract"}`` unless given (same
    arguments otherwise)."""
    kwargs.setdefault("error_model", "numpy")
    kwargs.setdefault("fastmath", {"contract"})
    return numba.njit(*args, **kwargs)


def _mark_propagated_errors() -> bool:
    """Let Numba's reference-count pruning see error propagation as a raise.

    A compiled function that calls another (not inlined) checks the callee's status and, on an
    error, stores the callee's exception and returns at once. Numba marks the stores of its own
    ``raise`` statements (metadata ``numba_exception_output``), and LLVM's reference-count
    pruning (llvmlite's refprune, ``fanout_raise``) then drops the increments and decrements of
    the function's array arguments, whose counts such an exit leaves as they are. The stores of
    propagated errors are not marked, so every function that calls a kernel keeps two counting
    calls per array argument per call: 80 for a kernel taking the model's 40 arrays, ~0.3 us
    (docs/performance.md, eleventh round). Here the propagating exit stores the exception again,
    marked, on the path that returns (not inside a ``try`` block, where execution goes on): the
    same kind of exit as a raise. Returns whether the patch applied (a Numba without this method
    compiles as before, only slower).
    """
    from numba.core import callconv

    conv = getattr(callconv, "CPUCallConv", None)
    original = getattr(conv, "return_status_propagate", None)
    if original is None or getattr(original, "_piezowing_marked", False):
        return original is not None
    try:
        from llvmlite import ir
    except ImportError:  # pragma: no cover - llvmlite ships with numba
        return False

    def return_status_propagate(self, builder, status):
        trystatus = self.check_try_status(builder)
        excptr = self._get_excinfo_argument(builder.function)
        builder.store(status.excinfoptr, excptr)
        with builder.if_then(builder.not_(trystatus.in_try)):
            store = builder.store(status.excinfoptr, excptr)
            store.set_metadata("numba_exception_output", builder.module.add_metadata([ir.IntType(1)(1)]))
            self._return_errcode_raw(builder, status.code)

    return_status_propagate._piezowing_marked = True
    conv.return_status_propagate = return_status_propagate
    return True


#: whether error propagation is marked for reference-count pruning (see above)
PROPAGATION_MARKED = _mark_propagated_errors()
