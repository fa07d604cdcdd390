"""The package's kernel decorator: ``numba.njit`` with NumPy's floating-point error model and
fused multiply-adds, both through Numba's public decorator options.

Under Numba's default (``error_model="python"``) every division checks its divisor and may raise
``ZeroDivisionError``, and those raise paths keep Numba's reference-count pruning from removing
the increments and decrements of the array arguments. With ``error_model="numpy"`` a division by
zero gives inf or nan, as NumPy does; the solvers check every residual for non-finite values and
stop with a message, so no error goes unnoticed.

``fastmath={"contract"}`` lets LLVM fuse a multiplication and the addition that uses it into one
FMA instruction (one rounding instead of two): the kernels are chains of small dot products whose
latency sets their speed. Only contraction: no reassociation and no assumptions about non-finite
values, so a NaN still shows, and every kernel gets the same flag (a flag on one kernel spreads
into the callees it shares with others). Results change at the level of rounding.

This module changes nothing in Numba itself: the decorator only passes options.
"""

from __future__ import annotations

import numba


#: the kernels' error model and fast-math flags (also given to the ahead-of-time build, piezowing.aot)
ERROR_MODEL = "numpy"
FASTMATH = frozenset({"contract"})


def njit(*args, **kwargs):
    """``numba.njit`` with :data:`ERROR_MODEL` and :data:`FASTMATH` unless given (same arguments
    otherwise)."""
    kwargs.setdefault("error_model", ERROR_MODEL)
    kwargs.setdefault("fastmath", set(FASTMATH))
    return numba.njit(*args, **kwargs)
