r"""Classical 2-D unsteady indicial and frequency-domain functions.

* :func:`theodorsen` -- Theodorsen's lift-deficiency function
  :math:`C(k) = H_1^{(2)}(k) / (H_1^{(2)}(k) + i H_0^{(2)}(k))`
  (T. Theodorsen, NACA Report 496, 1935), Hankel functions of the second kind
  from :mod:`scipy.special`; reduced frequency :math:`k = \omega b / U`.
* :func:`wagner_jones` -- Wagner's indicial lift function in R. T. Jones'
  two-exponential approximation (R. T. Jones, NACA Report 667, 1939):
  :math:`\phi(s) = 1 - 0.165 e^{-0.0455 s} - 0.335 e^{-0.3 s}`.
* :func:`kussner_sears` -- Kussner's sharp-edged-gust function in the
  Sears & Sparks approximation (W. R. Sears and B. O. Sparks, J. Aeronautical
  Sciences 8(7), 1941; as quoted by Bisplinghoff, Ashley & Halfman,
  *Aeroelasticity*, 1955, sec. 5-7):
  :math:`\psi(s) = 1 - 0.5 e^{-0.13 s} - 0.5 e^{-s}`.

``s = U t / b`` is the distance travelled in semichords; both indicial functions
are 0 for ``s < 0``.  All functions accept array_like input and return float64 /
complex128 arrays of the same shape.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import hankel2e

__all__ = ["theodorsen", "wagner_jones", "kussner_sears"]

# Above this reduced frequency theodorsen() uses the asymptotic expansion.
_K_ASYMPTOTIC = 1.0e6


def theodorsen(k: ArrayLike) -> NDArray[np.complex128]:
    r"""Theodorsen's function :math:`C(k) = F(k) + i G(k)`.

    Parameters
    ----------
    k : array_like
        Reduced frequency :math:`\omega b/U` (dimensionless).  ``k = 0`` gives the
        quasi-steady limit 1; negative ``k`` gives :math:`\overline{C(|k|)}`.

    Returns
    -------
    ndarray of complex128
        Same shape as ``k``.

    Notes
    -----
    :math:`C(k) = H_1^{(2)}(k) / (H_1^{(2)}(k) + i H_0^{(2)}(k))`, evaluated with
    the exponentially scaled ``scipy.special.hankel2e`` (the scale factor cancels).
    For :math:`k > 10^6`, where the Bessel routines lose accuracy, the Hankel
    asymptotic expansion is used instead:
    :math:`C(k) = 1/2 - i/(8k) + 1/(16k^2) + O(k^{-3})` (error below 1e-18 there).
    """
    k_arr = np.asarray(k, dtype=np.float64)
    ka = np.abs(k_arr)
    out = np.ones(k_arr.shape, dtype=np.complex128)
    pos = ka > 0.0
    big = ka > _K_ASYMPTOTIC
    mid = pos & ~big
    kk = ka[mid]
    h1 = hankel2e(1, kk)
    h0 = hankel2e(0, kk)
    out[mid] = h1 / (h1 + 1j * h0)
    kb = ka[big]
    inv = 1.0 / kb
    out[big] = 0.5 - 0.125j * inv + (0.25 * inv) ** 2
    out = np.where(k_arr < 0.0, np.conj(out), out)
    return out


def wagner_jones(s: ArrayLike) -> NDArray[np.float64]:
    r"""Wagner function, R. T. Jones' approximation.

    Parameters
    ----------
    s : array_like
        Distance travelled in semichords, :math:`s = U t / b`.

    Returns
    -------
    ndarray of float64
        :math:`\phi(s) = 1 - 0.165 e^{-0.0455 s} - 0.335 e^{-0.3 s}` for
        :math:`s \ge 0` (so :math:`\phi(0) = 1/2`, :math:`\phi(\infty) = 1`), 0 for
        :math:`s < 0`.
    """
    s_arr = np.asarray(s, dtype=np.float64)
    sp = np.maximum(s_arr, 0.0)
    phi = 1.0 - 0.165 * np.exp(-0.0455 * sp) - 0.335 * np.exp(-0.3 * sp)
    return np.where(s_arr >= 0.0, phi, 0.0)


def kussner_sears(s: ArrayLike) -> NDArray[np.float64]:
    r"""Kussner function, Sears & Sparks (1941) approximation.

    Parameters
    ----------
    s : array_like
        Distance the gust front has penetrated past the leading edge, in semichords.

    Returns
    -------
    ndarray of float64
        :math:`\psi(s) = 1 - 0.5 e^{-0.13 s} - 0.5 e^{-s}` for :math:`s \ge 0`
        (:math:`\psi(0) = 0`, :math:`\psi(\infty) = 1`), 0 for :math:`s < 0`.
    """
    s_arr = np.asarray(s, dtype=np.float64)
    sp = np.maximum(s_arr, 0.0)
    psi = 1.0 - 0.5 * np.exp(-0.13 * sp) - 0.5 * np.exp(-sp)
    return np.where(s_arr >= 0.0, psi, 0.0)
