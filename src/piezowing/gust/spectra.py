"""Continuous vertical-turbulence spectra (Dryden, von Karman) and their parameters.

Conventions (used throughout :mod:`piezowing.gust`)
----------------------------------------------------
* SI units, float64.  Angular frequency ``omega`` in rad/s (temporal frequency seen by a
  vehicle flying at airspeed ``U`` through frozen turbulence, ``omega = U * Omega`` with
  ``Omega`` the spatial frequency in rad/m).
* ``psd(omega)`` is the **one-sided** power spectral density in omega, in (m/s)^2 per
  rad/s, defined for ``omega >= 0`` and normalised so that
  ``integral_0^inf psd(omega) d omega = sigma_w**2``.
* White-noise convention for the shaping filters: the input ``n(t)`` is Gaussian white
  noise with one-sided PSD ``Phi_n(omega) = 1`` (per rad/s, omega >= 0), i.e. with
  autocorrelation ``E[n(t) n(t + tau)] = pi * delta(tau)`` (:data:`WHITE_NOISE_INTENSITY`).
  With this input the output of ``H(s)`` has ``Phi_w(omega) = |H(i omega)|^2``, which is
  seed Eq. 20.
* Two standards write the same spectra differently (docs/theory.md):
  ``"MIL-F-8785C"`` uses the scale length ``L``; ``"MIL-HDBK-1797"`` writes the identical
  shapes with ``2 L`` in place of ``L`` and therefore has its own (half as large) scale
  lengths.  Each model stores the standard it was specified in, and ``scale_length_m`` is
  always the scale length *of that standard*.  :meth:`with_standard` converts explicitly
  (same spectrum, other standard's scale length); nothing ever converts implicitly.

References
----------
* MIL-F-8785C, "Flying Qualities of Piloted Airplanes", US DoD, 1980, sec. 3.7.
* MIL-HDBK-1797, "Flying Qualities of Piloted Aircraft", US DoD, 1997, Appendix A
  (turbulence spectra and the rational approximation of the von Karman vertical spectrum).
* MathWorks Aerospace Blockset documentation, "Dryden Wind Turbulence Model (Continuous)" and
  "Von Karman Wind Turbulence Model (Continuous)", which reproduce both standards' forms.
* Seed paper, Eqs. 17-21 (Dryden spectrum, scale length, intensity, shaping filter).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np
from scipy import signal

__all__ = [
    "STANDARDS",
    "WHITE_NOISE_INTENSITY",
    "VON_KARMAN_A",
    "Dryden",
    "VonKarman",
    "SEED_W20_M_S",
    "seed_scale_length",
    "seed_intensity",
    "FT_M",
    "KNOT_M_S",
    "MIL_F_8785C_W20_M_S",
    "mil_f_8785c_low_altitude_scale_length",
    "mil_f_8785c_low_altitude_intensity",
    "mil_f_8785c_high_altitude_scale_length",
]

#: Standards accepted by the continuous models.
STANDARDS: tuple[str, str] = ("MIL-F-8785C", "MIL-HDBK-1797")

#: Two-sided intensity q of the unit white noise, E[n(t) n(t+tau)] = q delta(tau); q = pi is
#: what makes the one-sided PSD in omega equal to 1.
WHITE_NOISE_INTENSITY: float = math.pi

#: One international foot in metres.
FT_M: float = 0.3048
#: One knot in m/s.
KNOT_M_S: float = 1852.0 / 3600.0


def _check_positive(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return v


def _check_omega(omega_rad_s) -> np.ndarray:
    w = np.asarray(omega_rad_s, dtype=np.float64)
    if not np.all(np.isfinite(w)):
        raise ValueError("omega_rad_s must be finite")
    if np.any(w < 0.0):
        raise ValueError("omega_rad_s must be >= 0 (the PSD is one-sided)")
    return w


def _out(a: np.ndarray):
    """Return a Python float for 0-d results, else the array."""
    return float(a) if a.ndim == 0 else a


@dataclass(frozen=True)
class _VerticalTurbulence:
    """Common fields and validation of the continuous vertical-turbulence models."""

    sigma_w_m_s: float
    scale_length_m: float
    airspeed_m_s: float
    standard: str = "MIL-F-8785C"

    #: Model name written to metadata.
    name: ClassVar[str] = ""
    #: Whether :meth:`shaping_filter` reproduces :meth:`psd` exactly.
    shaping_filter_is_exact: ClassVar[bool] = True

    def __post_init__(self) -> None:
        try:
            sigma = float(self.sigma_w_m_s)
        except (TypeError, ValueError):
            raise ValueError(f"sigma_w_m_s must be a real number, got {self.sigma_w_m_s!r}") from None
        if not math.isfinite(sigma) or sigma < 0.0:
            raise ValueError(f"sigma_w_m_s must be finite and >= 0, got {self.sigma_w_m_s!r}")
        object.__setattr__(self, "sigma_w_m_s", sigma)
        object.__setattr__(self, "scale_length_m", _check_positive("scale_length_m", self.scale_length_m))
        object.__setattr__(self, "airspeed_m_s", _check_positive("airspeed_m_s", self.airspeed_m_s))
        if self.standard not in STANDARDS:
            raise ValueError(f"standard must be one of {STANDARDS}, got {self.standard!r}")

    # -- derived quantities -------------------------------------------------------------
    @property
    def effective_scale_length_m(self) -> float:
        """Scale length in the MIL-F-8785C form: ``L`` (MIL-F-8785C) or ``2 L`` (MIL-HDBK-1797)."""
        return self.scale_length_m if self.standard == "MIL-F-8785C" else 2.0 * self.scale_length_m

    @property
    def time_scale_s(self) -> float:
        """``T = L_eff / U`` in s, the time the vehicle needs to cross one effective scale length."""
        return self.effective_scale_length_m / self.airspeed_m_s

    def with_standard(self, standard: str):
        """Return the same spectrum written in ``standard`` (scale length converted explicitly).

        Parameters
        ----------
        standard : {"MIL-F-8785C", "MIL-HDBK-1797"}
            Target standard.

        Returns
        -------
        same type as ``self``
            Model whose :meth:`psd` is identical to this one's.
        """
        if standard not in STANDARDS:
            raise ValueError(f"standard must be one of {STANDARDS}, got {standard!r}")
        l_eff = self.effective_scale_length_m
        new_l = l_eff if standard == "MIL-F-8785C" else 0.5 * l_eff
        return replace(self, scale_length_m=new_l, standard=standard)

    # -- filters ------------------------------------------------------------------------
    def shaping_filter(self) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        raise NotImplementedError

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Shaping filter as a continuous state space ``x' = A x + B n, w = C x + D n``.

        Returns
        -------
        A, B, C, D : ndarray
            Controllable canonical realisation (``scipy.signal.tf2ss``) of
            :meth:`shaping_filter`; ``D`` is zero (strictly proper filter).  The input ``n``
            follows the white-noise convention of the module docstring.
        """
        num, den = self.shaping_filter()
        a, b, c, d = signal.tf2ss(num, den)
        return (np.asarray(a, float), np.asarray(b, float), np.asarray(c, float), np.asarray(d, float))

    def shaping_filter_psd(self, omega_rad_s):
        """``|H(i omega)|^2`` of :meth:`shaping_filter`, in (m/s)^2 per rad/s.

        Equal to :meth:`psd` for exact filters; the PSD actually produced by the
        ``method="filter"`` generator (before band limiting) otherwise.
        """
        w = _check_omega(omega_rad_s)
        num, den = self.shaping_filter()
        s = 1j * w
        h = np.polyval(num, s) / np.polyval(den, s)
        return _out(np.abs(h) ** 2)


@dataclass(frozen=True)
class Dryden(_VerticalTurbulence):
    """Dryden vertical-turbulence spectrum (docs/theory.md; seed Eqs. 17, 21).

    With ``L_e`` the :attr:`effective_scale_length_m` (``L`` for MIL-F-8785C, ``2 L`` for
    MIL-HDBK-1797) and ``T = L_e / U``::

        Phi_w(omega) = sigma^2 T / pi * (1 + 3 (T omega)^2) / (1 + (T omega)^2)^2

    Parameters
    ----------
    sigma_w_m_s : float
        RMS vertical gust velocity sigma_w (m/s), >= 0.
    scale_length_m : float
        Scale length L_w (m) *of the chosen standard*, > 0.
    airspeed_m_s : float
        Vehicle true airspeed U (m/s), > 0.
    standard : {"MIL-F-8785C", "MIL-HDBK-1797"}, default "MIL-F-8785C"
        Standard in which ``scale_length_m`` is written.  The seed's 533.4 m (1750 ft)
        is a MIL-F-8785C value, hence the default.
    """

    name: ClassVar[str] = "Dryden"
    shaping_filter_is_exact: ClassVar[bool] = True

    def psd(self, omega_rad_s):
        """One-sided PSD in omega, (m/s)^2 per rad/s; integrates to sigma^2 over 0..inf.

        Parameters
        ----------
        omega_rad_s : array_like
            Angular frequency (rad/s), >= 0.

        Returns
        -------
        float or ndarray
        """
        w = _check_omega(omega_rad_s)
        t = self.time_scale_s
        x2 = (t * w) ** 2
        return _out(self.sigma_w_m_s**2 * t / math.pi * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2)

    def shaping_filter(self) -> tuple[np.ndarray, np.ndarray]:
        """Seed Eq. 21: ``H(s) = sigma sqrt(T/pi) (1 + sqrt(3) T s) / (1 + T s)^2``.

        Returns
        -------
        num, den : ndarray
            Polynomial coefficients in descending powers of ``s`` (scipy convention).
            ``|H(i omega)|^2 == psd(omega)`` exactly for unit white noise as defined in the
            module docstring.
        """
        t = self.time_scale_s
        g = self.sigma_w_m_s * math.sqrt(t / math.pi)
        return np.array([g * math.sqrt(3.0) * t, g]), np.array([t * t, 2.0 * t, 1.0])


#: The von Karman constant a = Gamma(1/3) / (sqrt(pi) Gamma(5/6)) = 1.338985...; the standards
#: print it rounded as 1.339, which alone would make the spectrum integrate to
#: (1 - 1.1e-5) sigma^2.  The exact value is used so that the integral is sigma^2.
VON_KARMAN_A: float = math.gamma(1.0 / 3.0) / (math.sqrt(math.pi) * math.gamma(5.0 / 6.0))

#: Coefficients of the MIL-HDBK-1797 rational approximation of the von Karman vertical
#: spectrum, in powers of (T s) with T = L_e / U: numerator 1, 2.7478, 0.3398; denominator
#: 1, 2.9958, 1.9754, 0.1539.
_VK_NUM = (1.0, 2.7478, 0.3398)
_VK_DEN = (1.0, 2.9958, 1.9754, 0.1539)


@dataclass(frozen=True)
class VonKarman(_VerticalTurbulence):
    """Von Karman vertical-turbulence spectrum.

    With ``L_e`` the :attr:`effective_scale_length_m` (``L`` for MIL-F-8785C, ``2 L`` for
    MIL-HDBK-1797) and ``T = L_e / U``::

        Phi_w(omega) = sigma^2 T / pi * (1 + 8/3 (a T omega)^2) / (1 + (a T omega)^2)^(11/6)

    with ``a = Gamma(1/3) / (sqrt(pi) Gamma(5/6)) = 1.338985`` (:data:`VON_KARMAN_A`), printed
    as 1.339 in MIL-F-8785C / MIL-HDBK-1797; the exact value makes the integral exactly
    sigma^2 (with 1.339 it is 1.1e-5 short) and changes Phi by less than 2e-5 relative.

    The shaping filter is *not* exact (the spectrum is irrational): :meth:`shaping_filter`
    returns the third-order rational approximation of MIL-HDBK-1797 (also used by the
    MathWorks Aerospace Blockset).  Its error ``|H|^2 / Phi - 1`` in terms of ``x = T omega``
    is within +1.5 % / -4.6 % for x <= 10, -10.5 % at x = 30, -36 % at x = 100 and -70 % at
    x = 1000, because it decays as omega^-2 instead of omega^-5/3.  For large ``T`` (e.g.
    the seed's high-altitude case, T = 762 m / 18 m/s = 42 s, x up to 1600 at 6 Hz) use the
    exact spectral generator ``generate_turbulence(..., method="spectral")``.

    Parameters
    ----------
    sigma_w_m_s : float
        RMS vertical gust velocity sigma_w (m/s), >= 0.
    scale_length_m : float
        Scale length L_w (m) of the chosen standard, > 0 (MIL-F-8785C high altitude:
        2500 ft = 762 m).
    airspeed_m_s : float
        Vehicle true airspeed U (m/s), > 0.
    standard : {"MIL-F-8785C", "MIL-HDBK-1797"}, default "MIL-F-8785C"
        Standard in which ``scale_length_m`` is written.
    """

    name: ClassVar[str] = "VonKarman"
    shaping_filter_is_exact: ClassVar[bool] = False

    def psd(self, omega_rad_s):
        """One-sided PSD in omega, (m/s)^2 per rad/s; integrates to sigma^2 over 0..inf.

        Parameters
        ----------
        omega_rad_s : array_like
            Angular frequency (rad/s), >= 0.

        Returns
        -------
        float or ndarray
        """
        w = _check_omega(omega_rad_s)
        t = self.time_scale_s
        y2 = (VON_KARMAN_A * t * w) ** 2
        return _out(self.sigma_w_m_s**2 * t / math.pi * (1.0 + 8.0 / 3.0 * y2) / (1.0 + y2) ** (11.0 / 6.0))

    def shaping_filter(self) -> tuple[np.ndarray, np.ndarray]:
        """MIL-HDBK-1797 third-order approximation of the von Karman vertical filter.

        ``H(s) = sigma sqrt(T/pi) (1 + 2.7478 T s + 0.3398 (T s)^2)
        / (1 + 2.9958 T s + 1.9754 (T s)^2 + 0.1539 (T s)^3)``, ``T = L_e / U``.

        Returns
        -------
        num, den : ndarray
            Coefficients in descending powers of ``s``.  ``|H(i omega)|^2`` approximates
            :meth:`psd` (error quoted in the class docstring).
        """
        t = self.time_scale_s
        g = self.sigma_w_m_s * math.sqrt(t / math.pi)
        num = np.array([g * _VK_NUM[2] * t**2, g * _VK_NUM[1] * t, g * _VK_NUM[0]])
        den = np.array([_VK_DEN[3] * t**3, _VK_DEN[2] * t**2, _VK_DEN[1] * t, _VK_DEN[0]])
        return num, den


# ---------------------------------------------------------------------------------------
# Scale length and intensity
# ---------------------------------------------------------------------------------------

#: Seed Eq. 19 wind speed at 20 ft (6 m), m/s, per turbulence level.  The first three are
#: MIL-F-8785C's light/moderate/severe W20 (15, 30, 45 kt) rounded; "very_strong" (75 m/s)
#: is the seed's own choice.
SEED_W20_M_S: dict[str, float] = {"weak": 7.72, "moderate": 15.43, "strong": 23.15, "very_strong": 75.0}

#: MIL-F-8785C sec. 3.7.2.3 low-altitude W20 (wind speed at 20 ft), m/s.
MIL_F_8785C_W20_M_S: dict[str, float] = {
    "light": 15.0 * KNOT_M_S,
    "moderate": 30.0 * KNOT_M_S,
    "severe": 45.0 * KNOT_M_S,
}


def seed_scale_length(altitude_m):
    """Seed Eq. 18: Dryden vertical scale length (m) as a function of altitude H (m).

    ``L_w = 533.4`` for ``H >= 609.6``; ``L_w = 228.6/304.8 (H + 101.6)`` for
    ``304.8 <= H < 609.6``; ``L_w = H`` for ``H < 304.8``.

    This is the interpolation exactly as printed.  It is the straight line joining the
    MIL-F-8785C low-altitude value ``L_w = h`` at 1000 ft (304.8 m) to the medium/high
    altitude Dryden value 1750 ft (533.4 m) at 2000 ft (609.6 m), so it is continuous at
    both break points.  The result is a **MIL-F-8785C** scale length: use it with
    ``standard="MIL-F-8785C"`` (or halve it for MIL-HDBK-1797).

    Parameters
    ----------
    altitude_m : array_like
        Altitude H (m), finite and > 0.

    Returns
    -------
    float or ndarray
        Scale length L_w (m).
    """
    h = np.asarray(altitude_m, dtype=np.float64)
    if not np.all(np.isfinite(h)) or np.any(h <= 0.0):
        raise ValueError(f"altitude_m must be finite and > 0, got {altitude_m!r}")
    out = np.where(h >= 609.6, 533.4, np.where(h >= 304.8, 228.6 / 304.8 * (h + 101.6), h))
    return _out(np.asarray(out, dtype=np.float64))


def seed_intensity(level: str) -> float:
    """Seed Eq. 19: sigma_w = 0.1 w20 (m/s) for a named turbulence level.

    Parameters
    ----------
    level : {"weak", "moderate", "strong", "very_strong"}
        w20 = 7.72, 15.43, 23.15, 75 m/s respectively.

    Returns
    -------
    float
        sigma_w (m/s).

    Notes
    -----
    ``0.1 W20`` is the MIL-F-8785C *low-altitude* intensity law; the seed applies it at
    20 km altitude.
    """
    if level not in SEED_W20_M_S:
        raise ValueError(f"level must be one of {tuple(SEED_W20_M_S)}, got {level!r}")
    return 0.1 * SEED_W20_M_S[level]


def mil_f_8785c_low_altitude_scale_length(altitude_m):
    """MIL-F-8785C low-altitude vertical scale length: ``L_w = h`` (sec. 3.7.2.3).

    Valid for altitudes below 1000 ft (304.8 m); the specification's low-altitude model is
    intended for 10 ft < h < 1000 ft.  Same for Dryden and von Karman.  The MIL-HDBK-1797
    equivalent is ``L_w = h / 2`` (it writes ``2 L_w = h``).

    Parameters
    ----------
    altitude_m : array_like
        Height above ground h (m), 0 < h <= 304.8.

    Returns
    -------
    float or ndarray
        L_w (m), a MIL-F-8785C scale length.
    """
    h = np.asarray(altitude_m, dtype=np.float64)
    if not np.all(np.isfinite(h)) or np.any(h <= 0.0) or np.any(h > 1000.0 * FT_M):
        raise ValueError(f"altitude_m must be in (0, 304.8] m for the low-altitude model, got {altitude_m!r}")
    return _out(h.copy())


def mil_f_8785c_low_altitude_intensity(w20_m_s):
    """MIL-F-8785C low-altitude vertical intensity: ``sigma_w = 0.1 W20`` (sec. 3.7.2.3).

    Parameters
    ----------
    w20_m_s : array_like or {"light", "moderate", "severe"}
        Wind speed at 20 ft (m/s), >= 0, or a named category (15, 30, 45 kt).

    Returns
    -------
    float or ndarray
        sigma_w (m/s).
    """
    if isinstance(w20_m_s, str):
        if w20_m_s not in MIL_F_8785C_W20_M_S:
            raise ValueError(f"w20_m_s must be >= 0 or one of {tuple(MIL_F_8785C_W20_M_S)}, got {w20_m_s!r}")
        return 0.1 * MIL_F_8785C_W20_M_S[w20_m_s]
    w = np.asarray(w20_m_s, dtype=np.float64)
    if not np.all(np.isfinite(w)) or np.any(w < 0.0):
        raise ValueError(f"w20_m_s must be finite and >= 0, got {w20_m_s!r}")
    return _out(0.1 * w)


def mil_f_8785c_high_altitude_scale_length(model: str) -> float:
    """MIL-F-8785C medium/high-altitude (h >= 2000 ft) scale length (m).

    1750 ft = 533.4 m for the Dryden form, 2500 ft = 762.0 m for the von Karman form
    (MIL-F-8785C sec. 3.7.2.1).  Halve them for MIL-HDBK-1797.

    Parameters
    ----------
    model : {"Dryden", "VonKarman"}

    Returns
    -------
    float
    """
    table = {"Dryden": 1750.0 * FT_M, "VonKarman": 2500.0 * FT_M}
    if model not in table:
        raise ValueError(f"model must be one of {tuple(table)}, got {model!r}")
    return table[model]
