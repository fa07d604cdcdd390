"""The package's kernel decorator: ``numba.njit`` with NumPy's floating-point error model and
fused multiply-adds; and two patches of Numba's code generation that remove reference counts
(error propagation marked for the pruning; counts elided in functions that only borrow).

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

The two patches apply to every function Numba compiles in the process once this module is
imported (the package's kernels import it first); they remove counting calls only where their
effect on every path is nil (see :func:`_mark_propagated_errors` and
:func:`_elide_counts_in_borrowers`; docs/performance.md, eleventh and twelfth rounds).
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

_COUNTING = ("NRT_incref", "NRT_decref")


def _holds_pointer(ty) -> bool:
    """Whether the LLVM type ``ty`` is or contains a pointer (a reference the caller would own)."""
    from llvmlite import ir

    if isinstance(ty, ir.PointerType):
        return True
    if isinstance(ty, (ir.LiteralStructType, ir.IdentifiedStructType)):
        return any(_holds_pointer(t) for t in ty.elements)
    if isinstance(ty, ir.ArrayType):
        return _holds_pointer(ty.element)
    return False


def _hands_reference(ins) -> bool:
    """Whether the call ``ins`` may hand its caller a reference, or allocate (judged
    conservatively from its LLVM types and its callee's name)."""
    from llvmlite import ir

    name = ins.callee.name if isinstance(ins.callee, ir.Function) else ""
    if name in _COUNTING or name.startswith("llvm."):
        return False
    if name.startswith("NRT_"):
        return True  # allocation or other runtime call
    if _holds_pointer(ins.type):
        return True
    if not (name.startswith("_ZN") or not name) or not ins.args:
        return False
    # Numba's convention: status = f(return slot, exception slot, args...); a call through a
    # pointer (no name) is judged the same way, conservatively. A bare i8* slot returns None
    slot = ins.args[0].type
    if not isinstance(slot, ir.PointerType):
        return False
    inner = slot.pointee
    returns_none = isinstance(inner, ir.PointerType) and inner.pointee == ir.IntType(8)
    return not returns_none and _holds_pointer(inner)


def borrows_only(function) -> bool:
    """Whether the lowered LLVM function ``function`` (llvmlite.ir) only borrows references.

    True when it allocates nothing through Numba's runtime and none of its calls hands it a
    reference of its own (:func:`_hands_reference`): every call other than the counting
    functions and LLVM intrinsics returns no pointer-bearing value and, for Numba's calling
    convention (a return slot as the first argument), its slot holds no pointer-bearing value
    other than a bare ``i8*`` (how Numba returns ``None``).
    """
    from llvmlite import ir

    return not any(isinstance(ins, ir.CallInstr) and _hands_reference(ins)
                   for block in function.blocks for ins in block.instructions)


def _elide_counts_in_borrowers() -> bool:
    """Drop the reference counts of compiled functions that only borrow references.

    Numba counts a reference up whenever a variable takes an array (an argument bound to a new
    name, a view such as ``x[:n]``, an element of a tuple of arrays) and down when the variable
    dies; llvmlite's pruning removes only the pairs it can match within simple control flow. In a
    function that allocates nothing and receives no reference from its calls (:func:`borrows_only`)
    and whose result holds no reference, every such count is matched by its opposite on every
    path, and no count can reach zero inside the call: each array it sees belongs to (or is a
    view into an array held by) its caller for the whole call. Its counting calls are then
    removed when it is lowered. Functions that allocate, or return arrays, keep them all.
    Returns whether the patch applied.
    """
    try:
        from numba.core import lowering
        from llvmlite import ir
    except ImportError:  # pragma: no cover - llvmlite ships with numba
        return False
    base = getattr(lowering, "BaseLower", None)
    original = getattr(base, "lower_normal_function", None)
    if original is None or getattr(original, "_piezowing_elides", False):
        return original is not None

    def lower_normal_function(self, fndesc):
        original(self, fndesc)
        try:
            holds = self.context.data_model_manager[fndesc.restype].contains_nrt_meminfo()
        except Exception:  # unknown model: leave the function as it is
            return
        function = self.function
        if holds or not borrows_only(function):
            return
        for block in function.blocks:
            kept = [ins for ins in block.instructions
                    if not (isinstance(ins, ir.CallInstr) and isinstance(ins.callee, ir.Function)
                            and ins.callee.name in _COUNTING)]
            if len(kept) != len(block.instructions):
                block.instructions[:] = kept

    lower_normal_function._piezowing_elides = True
    base.lower_normal_function = lower_normal_function
    return True


#: whether borrowing functions are compiled without reference counts (see above)
COUNTS_ELIDED = _elide_counts_in_borrowers()
