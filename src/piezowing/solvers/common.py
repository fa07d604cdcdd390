"""Shared helpers of the solvers: tolerances per state block, errors, BLAS pinning."""

from __future__ import annotations

import contextlib

import numpy as np

from ..beam.kinematics import point_mass_matrix_add
from ..kernels import jacobian, mass_matrix
from ..model.parameters import SystemArrays


class SolverError(RuntimeError):
    """A solve that did not converge. ``partial`` holds what was computed before the failure."""

    def __init__(self, message: str, partial=None):
        super().__init__(message)
        self.partial = partial


def structural_mass(eps, sa: SystemArrays, J=None) -> np.ndarray:
    """The generalized mass ``J^T M J`` (4 ne x 4 ne) of the beam and its attached bodies at
    strains ``eps`` (``J``: the full Jacobian there, if already at hand)."""
    beam = sa.beam
    if J is None:
        J = jacobian(np.ascontiguousarray(eps, dtype=float), beam.lengths, beam.joints, beam.h_root)
    M = mass_matrix(J, beam.lengths, beam.mass_sec)
    if beam.pm_node.shape[0]:
        point_mass_matrix_add(J, beam.pm_node, beam.pm_mass, M)
    return M


def block_scales(sa: SystemArrays, strain=1e-3, voltage=1.0, current=1e-3, inflow=1e-2) -> np.ndarray:
    """Characteristic size of each coordinate (for finite-difference steps)."""
    lay = sa.layout
    xs = np.empty(lay.n)
    xs[lay.strain] = strain
    xs[lay.port] = voltage * 1e-3  # flux linkage ~ V s
    xs[lay.rl] = current * 1e-3  # charge ~ A s
    xs[lay.node] = voltage * 1e-3  # node flux linkage ~ V s
    xs[lay.ind] = current * 1e-3
    xs[lay.inflow] = inflow * 1e-3  # integral of inflow ~ m
    return xs


def rate_atol(sa: SystemArrays, strain_rate: float, voltage: float, current: float, inflow: float = 1e-6) -> np.ndarray:
    """Absolute tolerances on the rates: strain rate, voltage (V), current (A), inflow (m/s)."""
    lay = sa.layout
    at = np.empty(lay.n)
    at[lay.strain] = strain_rate
    at[lay.port] = voltage
    at[lay.rl] = current
    at[lay.node] = voltage
    at[lay.ind] = current
    at[lay.inflow] = inflow
    return at


#: the thread-pool controller, with the BLAS libraries loaded when it was made (scanning the
#: process's libraries costs ~0.4 ms: once, not on every solve)
_CONTROLLER: dict = {}


def _controller():
    import sys

    from threadpoolctl import ThreadpoolController

    # SciPy's linear algebra may bring a BLAS of its own: look again once it is imported
    key = "scipy.linalg" in sys.modules
    ctl = _CONTROLLER.get(key)
    if ctl is None:
        _CONTROLLER.clear()
        ctl = _CONTROLLER[key] = ThreadpoolController()
    return ctl


@contextlib.contextmanager
def single_thread_blas():
    """Pin BLAS/LAPACK to one thread: small dense solves are far slower multithreaded."""
    try:
        ctl = _controller()
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        yield
        return
    with ctl.limit(limits=1):
        yield
