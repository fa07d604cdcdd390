"""The package's kernel decorator (piezowing._jit): NumPy's error model and error propagation
marked for Numba's reference-count pruning. The marking must keep exceptions working (raised,
propagated through callers, caught in try blocks) while the counting calls go."""

import re

import numpy as np
import pytest

from piezowing import _jit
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


@njit(cache=False, no_cpython_wrapper=True)
def _calls_kernel(a, b, c):
    # phi_functions is not inlined at this size: the call checks its status
    for i in range(a.shape[0]):
        p2, p3, d2, d3, dd2, dd3 = phi_functions(b[i])
        a[i] += p2 * c[i] + d3


@njit(cache=False)
def _driver(a, b, c):
    _calls_kernel(a, b, c)


def test_numpy_error_model():
    assert _divide(1.0, 0.0) == np.inf  # NumPy's semantics, no ZeroDivisionError
    assert np.isnan(_divide(0.0, 0.0))


def test_propagation_marked_and_exceptions_still_work():
    assert _jit.PROPAGATION_MARKED  # the patch applies to this Numba
    a = np.ones(3)
    assert _propagates(a, 0.5) == 2.0
    with pytest.raises(ValueError, match="x above 1"):
        _propagates(a, 2.0)  # raised in the callee, propagated through the caller
    assert _catches(0.25) == 0.5
    assert _catches(3.0) == -1.0  # caught inside compiled code: the try path goes on


def test_a_kernel_calling_a_kernel_counts_no_references():
    a, b, c = np.zeros(4), np.full(4, 1e-3), np.ones(4)
    _driver(a, b, c)
    expected = np.array([phi_functions(1e-3)[0] + phi_functions(1e-3)[3]] * 4)
    np.testing.assert_allclose(a, expected, rtol=1e-15)  # same arithmetic, rounding only
    ir = next(iter(_calls_kernel.inspect_llvm().values()))
    own = []
    inside = False
    for line in ir.splitlines():
        if line.startswith("define"):
            inside = "_calls_kernel" in line and "cpython" not in line
        elif inside:
            own.append(line)
    assert own, "the kernel's own definition is in its module"
    # exact count: every argument count pair is pruned once propagation is marked (3 array
    # arguments: 3 increments and 3 decrements without the marking)
    assert len(re.findall(r"call void @NRT_incref", "\n".join(own))) == 0
