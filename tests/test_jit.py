"""The package's kernel decorator (piezowing._jit): NumPy's error model and fused multiply-adds
through Numba's public options. Exceptions still work (raised, propagated through callers,
caught in try blocks), and reference counting is Numba's own: nothing leaks, nothing is freed
early."""

import gc
import sys

from numba.core.runtime import _nrt_python as _nrt
from numba.core.runtime import rtsys

import numpy as np
import pytest

from piezowing._jit import njit
from piezowing.beam.expmap import phi_functions


@njit(cache=False)
def _divide(a, b):
    return a / b


@njit(cache=False, no_cpython_wrapper=True, no_cfunc_wrapper=True)
def _raises(x):
    if x > 1.0:
        raise ValueError("x above 1")
    return 2.0 * x


@njit(cache=False)
def _propagates(a, x):
    # a caller with array arguments: the callee's error goes through it to Python
    return a[0] + _raises(x)


@njit(cache=False)
def _catches(x):
    try:
        return _raises(x)
    except Exception:  # noqa: BLE001 - the point of the test
        return -1.0


@njit(cache=False)
def _borrower(pair, x, first):
    # views of arguments and of a tuple's arrays, a call: all borrowed, nothing allocated; the
    # array chosen by a branch lives on through the loop
    u, w = pair
    v = u if first else w
    head = x[: x.shape[0] // 2]
    acc = 0.0
    for i in range(head.shape[0]):
        p2, p3, d2, d3, dd2, dd3 = phi_functions(head[i])
        acc += p2 * v[i] + w[i]
    return acc


@njit(cache=False)
def _allocator(x):
    tmp = np.empty(x.shape[0])  # a temporary: its count must fall to zero here
    for i in range(x.shape[0]):
        tmp[i] = 2.0 * x[i]
    return tmp.sum()


@njit(cache=False)
def _view_of(x):
    return x[1:]  # the returned view holds a reference to x's memory


def test_numpy_error_model():
    assert _divide(1.0, 0.0) == np.inf  # NumPy's semantics, no ZeroDivisionError
    assert np.isnan(_divide(0.0, 0.0))


def test_exceptions_are_raised_propagated_and_caught():
    a = np.ones(3)
    assert _propagates(a, 0.5) == 2.0
    with pytest.raises(ValueError, match="x above 1"):
        _propagates(a, 2.0)  # raised in the callee, propagated through the caller
    assert _catches(0.25) == 0.5
    assert _catches(3.0) == -1.0  # caught inside compiled code: the try path goes on


def _stats():
    _nrt.memsys_enable_stats()  # (off by default; counts from here on)
    s = rtsys.get_allocation_stats()
    return s.alloc, s.free, s.mi_alloc, s.mi_free


def test_borrowing_kernel_keeps_its_arguments_intact():
    u, w, x = np.arange(4.0), np.ones(4), np.full(8, 1e-3)
    expected = sum(phi_functions(1e-3)[0] * u[i] + 1.0 for i in range(4))
    assert _borrower((u, w), x, True) == pytest.approx(expected, rel=1e-14)  # rounding only
    refs = [sys.getrefcount(a) for a in (u, w, x)]
    before = _stats()
    for _ in range(1000):
        _borrower((u, w), x, True)
    assert [sys.getrefcount(a) for a in (u, w, x)] == refs  # exact: Python's own counts unchanged
    after = _stats()
    # exact: every allocation of the calls (the unboxed arguments' wrappers) was freed again
    assert after[0] - before[0] == after[1] - before[1] and after[2] - before[2] == after[3] - before[3]


def test_allocating_kernel_keeps_its_counts_and_frees_its_temporaries():
    x = np.arange(5.0)
    assert _allocator(x) == 20.0
    before = _stats()
    for _ in range(100):
        _allocator(x)
    after = _stats()
    assert after[0] - before[0] >= 100  # each call allocated its temporary
    assert after[0] - before[0] == after[1] - before[1]  # exact: and freed it


def test_returned_view_keeps_its_memory_alive():
    v = _view_of(np.arange(5.0))  # the only reference to the input is the view's
    gc.collect()
    clobber = [np.full(5, -1.0) for _ in range(100)]  # reuse of freed memory would show here
    np.testing.assert_array_equal(v, [1.0, 2.0, 3.0, 4.0])
    assert len(clobber) == 100


def test_decorator_sets_the_flags_through_public_options():
    from piezowing import _jit

    assert _divide.targetoptions["error_model"] == _jit.ERROR_MODEL == "numpy"
    assert set(_divide.targetoptions["fastmath"]) == {"contract"}
