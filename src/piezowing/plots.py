"""Figures of piezowing results (matplotlib, no GUI).

Every ``plot_*`` function takes a result :class:`xarray.Dataset` (or the path of a netCDF file
written by ``piezowing run``) and returns a :class:`matplotlib.figure.Figure`. The figures are
built with the object-oriented API (``matplotlib.figure.Figure``), so nothing here touches pyplot's
global state or needs a display; ``fig.savefig("x.png")`` renders with Agg.
:func:`plot_result` picks the figures that suit a static, modal or dynamic result and saves them
as PNG files.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

__all__ = [
    "plot_tip_history",
    "plot_voltage_history",
    "plot_rms_bars",
    "plot_deformation_3d",
    "plot_flutter",
    "plot_flutter_map",
    "plot_gust_psd",
    "plot_gust",
    "plot_modes",
    "plot_result",
    "save_figure",
    "plot_frf_voltage",
    "plot_frf_power",
    "plot_frf_optimum",
    "plot_frf_figures",
]

DPI = 120


def _as_dataset(ds) -> xr.Dataset:
    if isinstance(ds, xr.Dataset):
        return ds
    from .results import load

    return load(Path(ds))


def _title(ds: xr.Dataset, what: str) -> str:
    name = ds.attrs.get("case_name")
    return f"{name}: {what}" if name else what


def _need(ds: xr.Dataset, *names: str, analysis: str | None = None) -> None:
    missing = [n for n in names if n not in ds.variables]
    if missing:
        kind = ds.attrs.get("analysis", "unknown")
        raise ValueError(
            f"the dataset ({kind} result) has no {', '.join(missing)}"
            + (f"; this figure needs a {analysis} result" if analysis else "")
        )


def _figure(w=7.0, h=4.0) -> Figure:
    return Figure(figsize=(w, h), dpi=DPI, layout="constrained")


def save_figure(fig: Figure, path) -> Path:
    """Save ``fig`` as a PNG (parent folders are created; written atomically, so an existing
    figure of that name is replaced whole or not at all) and return the path."""
    import io

    from .output import write_atomic

    buf = io.BytesIO()
    fig.savefig(buf, dpi=DPI, format="png")
    return write_atomic(path, buf.getbuffer())


# ------------------------------------------------------------------------------------------
# dynamic results
# ------------------------------------------------------------------------------------------
def plot_tip_history(ds, component: str = "z") -> Figure:
    """Tip displacement component (default vertical, z) against time, in metres."""
    ds = _as_dataset(ds)
    _need(ds, "tip_position", "time", analysis="dynamic")
    t = ds["time"].values
    z = ds["tip_position"].sel(xyz=component).values
    fig = _figure()
    ax = fig.add_subplot()
    ax.plot(t, z, lw=1.2)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"tip {component} (m)")
    ax.set_title(_title(ds, f"tip {component} position"))
    ax.grid(True, alpha=0.3)
    if not ds.attrs.get("complete", 1):
        ax.text(
            0.01,
            0.98,
            f"incomplete: {ds.attrs.get('status', '')}",
            transform=ax.transAxes,
            va="top",
            color="C3",
            fontsize=8,
        )
    return fig


def plot_gust(ds) -> Figure:
    """The vertical gust velocity (m/s) the wing meets against time, over the tip displacement.

    Upper panel: the gust at the reference strip (``gust_velocity_at_time``, or the realization on
    its own time axis clipped to the run); lower panel: the tip z position, on the same time axis.
    """
    ds = _as_dataset(ds)
    _need(ds, "time", "tip_position", analysis="dynamic")
    if "gust_velocity_at_time" not in ds.variables and "gust_velocity" not in ds.variables:
        raise ValueError("the dataset has no gust_velocity: this figure needs a dynamic result with a gust")
    t = ds["time"].values
    fig = _figure(7.0, 5.0)
    ax_g, ax_z = fig.subplots(2, 1, sharex=True)
    if "gust_velocity_at_time" in ds.variables:
        ax_g.plot(t, ds["gust_velocity_at_time"].values, lw=1.0, color="C2")
    else:
        tg = ds["gust_time"].values
        keep = (tg >= t[0]) & (tg <= t[-1])
        ax_g.plot(tg[keep], ds["gust_velocity"].values[keep], lw=1.0, color="C2")
    ax_g.set_ylabel("gust w (m/s)")
    model = ds.attrs.get("gust_model")
    ax_g.set_title(_title(ds, f"gust ({model})" if model else "gust"))
    ax_z.plot(t, ds["tip_position"].sel(xyz="z").values, lw=1.2)
    ax_z.set_ylabel("tip z (m)")
    ax_z.set_xlabel("time (s)")
    for ax in (ax_g, ax_z):
        ax.grid(True, alpha=0.3)
    note = ds.attrs.get("gust_band_note")
    if note:
        ax_g.text(0.01, 0.98, str(note), transform=ax_g.transAxes, va="top", color="C3", fontsize=7, wrap=True)
    return fig


def plot_voltage_history(ds, total: bool = True, max_ports: int = 20) -> Figure:
    """Voltage of every electrical port against time; with ``total`` also their instantaneous sum
    (the voltage of the harvesters as one series string)."""
    ds = _as_dataset(ds)
    _need(ds, "voltage", "time", analysis="dynamic")
    t = ds["time"].values
    v = ds["voltage"].values
    ports = [str(p) for p in ds["port"].values]
    fig = _figure(7.0, 6.0 if total else 4.0)
    axes = fig.subplots(2 if total else 1, 1, sharex=True, squeeze=False)[:, 0]
    ax = axes[0]
    if not ports:
        ax.text(0.5, 0.5, "no electrical ports", transform=ax.transAxes, ha="center")
    for k, p in enumerate(ports[:max_ports]):
        ax.plot(t, v[:, k], lw=0.9, label=p)
    if len(ports) > max_ports:
        ax.set_title(f"(first {max_ports} of {len(ports)} ports)", fontsize=8, loc="right")
    ax.set_ylabel("port voltage (V)")
    ax.grid(True, alpha=0.3)
    if ports:
        ax.legend(fontsize=7, ncol=max(1, min(5, len(ports[:max_ports]) // 4)), loc="upper right")
    fig.suptitle(_title(ds, "harvester voltages"))
    if total:
        axes[1].plot(t, v.sum(axis=1) if ports else np.zeros_like(t), color="k", lw=1.0)
        axes[1].set_ylabel("sum of port voltages (V)")
        axes[1].grid(True, alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    return fig


def plot_rms_bars(ds, t_start_s: float | None = None, t_end_s: float | None = None, var: str = "voltage") -> Figure:
    """Bar chart of the RMS of ``var`` (default voltage) per port over [t_start_s, t_end_s]
    (:func:`piezowing.results.rms`; ``None`` means the start or the end of the run)."""
    from .results import rms

    ds = _as_dataset(ds)
    _need(ds, var, "time", analysis="dynamic")
    r = rms(ds, var, t_start_s, t_end_s)
    ports = [str(p) for p in r["port"].values]
    fig = _figure(max(5.0, 0.35 * len(ports) + 2), 4.0)
    ax = fig.add_subplot()
    ax.bar(np.arange(len(ports)), r.values, color="C0")
    ax.set_xticks(np.arange(len(ports)), ports, rotation=60 if len(ports) > 6 else 0, fontsize=8)
    units = r.attrs.get("units", "")
    ax.set_ylabel(f"RMS {var} ({units})" if units else f"RMS {var}")
    t = ds["time"].values
    lo = t[0] if t_start_s is None else t_start_s
    hi = t[-1] if t_end_s is None else t_end_s
    ax.set_title(_title(ds, f"RMS {var}, t = {lo:.3g} to {hi:.3g} s"))
    ax.grid(True, axis="y", alpha=0.3)
    return fig


def _snapshot_indices(t: np.ndarray, n: int, t_start_s: float | None) -> np.ndarray:
    start = 0 if t_start_s is None else int(np.searchsorted(t, t_start_s))
    start = min(start, t.size - 1)
    return np.unique(np.linspace(start, t.size - 1, max(1, n)).round().astype(int))


def plot_deformation_3d(ds, n_snapshots: int = 8, t_start_s: float | None = None) -> Figure:
    """Reference line of the wing in 3-D (root frame, metres): ``n_snapshots`` instants evenly
    spread from ``t_start_s`` (default: the first output) to the end of a dynamic result, or the
    single deformed shape of a static result."""
    ds = _as_dataset(ds)
    _need(ds, "node_position", analysis="static or dynamic")
    pos = ds["node_position"]
    fig = _figure(7.0, 5.5)
    ax = fig.add_subplot(projection="3d")
    if "time" in pos.dims:
        t = ds["time"].values
        idx = _snapshot_indices(t, n_snapshots, t_start_s)
        P = pos.values[idx]
        labels = [f"t = {t[k]:.3g} s" for k in idx]
    else:
        P = pos.values[None]
        labels = ["static equilibrium"]
    colors = [(0.1, 0.3 + 0.6 * i / max(1, len(P) - 1), 0.9 - 0.6 * i / max(1, len(P) - 1)) for i in range(len(P))]
    for p, lab, c in zip(P, labels, colors):
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color=c, lw=1.4, label=lab)
    ax.scatter([0.0], [0.0], [0.0], color="k", marker="s", s=20, label="root (clamped)")
    # axes are scaled separately (a flexible wing's deflection is small against its span)
    allp = P.reshape(-1, 3)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = np.maximum(0.05 * (hi - lo), 1e-3 * max(float(np.max(hi - lo)), 1e-9))
    for setter, a, b in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), lo - pad, hi + pad):
        setter(a, b)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(_title(ds, "deformed reference line (axes not to scale)"))
    ax.legend(fontsize=7, loc="upper left")
    return fig


# ------------------------------------------------------------------------------------------
# modal and stability results
# ------------------------------------------------------------------------------------------
def plot_modes(ds, n_modes: int | None = 6) -> Figure:
    """Mode shapes of a modal result against arc length: vertical (z) and chordwise (y)
    displacement and torsional curvature kappa_x, each mode normalized to a unit peak."""
    ds = _as_dataset(ds)
    _need(ds, "mode_shape", "frequency", analysis="modal")
    nm = ds.sizes["mode"] if n_modes is None else min(n_modes, ds.sizes["mode"])
    s = ds["node_s"].values
    shape = ds["mode_shape"].values[:nm]
    strain = ds["strain_shape"].values[:nm] if "strain_shape" in ds else None
    fig = _figure(7.5, 7.5)
    axes = fig.subplots(3, 1, sharex=True)
    for m in range(nm):
        sh = shape[m]
        scale = np.max(np.abs(sh)) or 1.0
        lab = f"mode {m + 1}: {float(ds['frequency'][m]):.4g} Hz"
        axes[0].plot(s, sh[:, 2] / scale, lw=1.2, label=lab)
        axes[1].plot(s, sh[:, 1] / scale, lw=1.2, label=lab)
        if strain is not None:
            kx = strain[m][:, 1]
            se = 0.5 * (s[0:-1:2] + s[2::2])  # element mid-points (3 nodes per element)
            ks = np.max(np.abs(strain[m])) or 1.0
            axes[2].plot(se[: kx.size], kx / ks, lw=1.2, marker=".", label=lab)
    axes[0].set_ylabel("z displacement (norm.)")
    axes[1].set_ylabel("y displacement (norm.)")
    axes[2].set_ylabel("kappa_x (norm.)")
    axes[2].set_xlabel("arc length s (m)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(_title(ds, "mode shapes"))
    return fig


def plot_flutter(flutter_ds, n_roots: int = 12) -> Figure:
    """Damping ratio and frequency of the ``n_roots`` lowest-frequency oscillatory roots against
    speed (a dataset from :func:`piezowing.studies.aeroelastic.flutter_dataset`: one line per
    tracked mode), with the flutter speed marked; the title counts the roots actually plotted."""
    ds = _as_dataset(flutter_ds)
    _need(ds, "damping_ratio", "frequency", "speed")
    U = ds["speed"].values
    zeta_all = ds["damping_ratio"].values
    f_all = ds["frequency"].values
    fig = _figure(7.0, 6.5)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    if "mode" in ds.dims:
        # tracked modes: the n_roots modes of lowest frequency (their lowest over the sweep), one line each
        ok = np.isfinite(f_all) & np.isfinite(zeta_all)
        fmin = np.where(ok.any(axis=0), np.nanmin(np.where(ok, f_all, np.inf), axis=0), np.inf)
        sel = [m for m in np.argsort(fmin, kind="stable")[:n_roots] if np.isfinite(fmin[m])]
        zeta, f = zeta_all[:, sel], f_all[:, sel]
        for j in range(len(sel)):
            ax1.plot(U, zeta[:, j], ".-", ms=4, lw=0.8, color=f"C{j % 10}")
            ax2.plot(U, f[:, j], ".-", ms=4, lw=0.8, color=f"C{j % 10}")
    else:  # an older layout: per speed, the n_roots lowest-frequency roots (NaN pads missing roots)
        order = np.argsort(np.where(np.isfinite(f_all), f_all, np.inf), axis=1)[:, :n_roots]
        zeta = np.take_along_axis(zeta_all, order, axis=1)
        f = np.take_along_axis(f_all, order, axis=1)
        for k in range(zeta.shape[1]):
            ax1.plot(U, zeta[:, k], ".", ms=4, color="C0")
            ax2.plot(U, f[:, k], ".", ms=4, color="C0")
    ax1.axhline(0.0, color="k", lw=0.8)
    uf = float(ds.attrs.get("flutter_speed_m_s", np.nan))
    if np.isfinite(uf):
        ff = float(ds.attrs.get("flutter_frequency_hz", np.nan))
        for ax in (ax1, ax2):
            ax.axvline(uf, color="C3", ls="--", lw=1.0)
        ax1.text(uf, ax1.get_ylim()[1], f" U_F = {uf:.4g} m/s", color="C3", va="top", fontsize=8)
        if np.isfinite(ff):
            ax2.plot([uf], [ff], "o", color="C3", label=f"flutter: {ff:.4g} Hz")
            ax2.legend(fontsize=8)
    ud = float(ds.attrs.get("divergence_speed_m_s", np.nan))
    if np.isfinite(ud):
        ax1.axvline(ud, color="C2", ls=":", lw=1.0, label=f"divergence {ud:.4g} m/s")
        ax1.legend(fontsize=8)
    ax1.set_ylabel("damping ratio")
    ax2.set_ylabel("frequency (Hz)")
    ax2.set_xlabel("speed (m/s)")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    # the roots actually plotted: columns with at least one finite point (fewer than n_roots
    # when the dataset holds fewer oscillatory roots)
    n_plotted = int(np.count_nonzero(np.any(np.isfinite(zeta) & np.isfinite(f), axis=0)))
    tracked = " (tracked modes)" if "mode" in ds.dims else ""
    fig.suptitle(
        _title(ds, f"flutter sweep: {n_plotted} lowest-frequency root{'s' if n_plotted != 1 else ''}{tracked}")
    )
    return fig


def plot_flutter_map(map_ds) -> Figure:
    """A flutter map (:func:`piezowing.studies.aeroelastic.flutter_map_dataset`): above, the
    flutter and divergence speeds against the parameter (values whose sweep failed marked on the
    axis); below, the growth rate ``max_real`` over parameter x speed (colour, centred at zero;
    white where the solve failed) with its zero contour, the flutter boundary."""
    from matplotlib.colors import TwoSlopeNorm

    ds = _as_dataset(map_ds)
    _need(ds, "flutter_speed", "max_real", "speed", analysis="flutter_map")
    p = ds.attrs.get("parameter", ds["flutter_speed"].dims[0])
    P = ds[p].values
    U = ds["speed"].values
    unit = ds[p].attrs.get("units", "")
    label = f"{p} ({unit})" if unit else p
    fig = _figure(7.0, 7.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    uf = ds["flutter_speed"].values
    ud = ds["divergence_speed"].values if "divergence_speed" in ds else np.full(P.size, np.nan)
    ax1.plot(P, uf, "o-", color="C3", label="flutter")
    if np.isfinite(ud).any():
        ax1.plot(P, ud, "s:", color="C2", label="divergence")
    if "sweep_failed" in ds and ds["sweep_failed"].values.any():
        bad = ds["sweep_failed"].values.astype(bool)
        ax1.plot(P[bad], np.full(bad.sum(), U[0]), "kx", label="sweep failed")
    ax1.set_ylabel("speed (m/s)")
    ax1.grid(True, alpha=0.3)
    ax1.legend(fontsize=8)
    g = ds["max_real"].values  # (speed, parameter)
    fin = g[np.isfinite(g)]
    if P.size >= 2 and fin.size:
        lo, hi = float(fin.min()), float(fin.max())
        norm = TwoSlopeNorm(0.0, min(lo, -1e-12), max(hi, 1e-12))
        mesh = ax2.pcolormesh(P, U, np.ma.masked_invalid(g), cmap="RdBu_r", norm=norm, shading="nearest")
        fig.colorbar(mesh, ax=ax2, label="largest growth rate (1/s)")
        if lo < 0 < hi:
            ax2.contour(P, U, np.ma.masked_invalid(g), levels=[0.0], colors="k", linewidths=0.8)
    elif fin.size:  # one value: the growth rate against speed
        ax2.plot(np.full(U.size, P[0]), U, ".", color="C0")
    ax2.plot(P, uf, "o", color="C3", ms=4)
    ax2.set_ylabel("speed (m/s)")
    ax2.set_xlabel(label)
    fig.suptitle(_title(ds, f"flutter map in {p}"))
    return fig


# ------------------------------------------------------------------------------------------
# gusts
# ------------------------------------------------------------------------------------------
def plot_gust_psd(t_s, w_m_s, model=None, nperseg: int | None = None) -> Figure:
    """Welch estimate of the one-sided PSD of a gust velocity history (in (m/s)^2/Hz), with the
    analytic PSD of ``model`` (a :class:`piezowing.gust.Dryden` or :class:`~piezowing.gust.VonKarman`,
    whose ``psd`` is per rad/s: shown as ``2 pi psd(2 pi f)`` per Hz) when given."""
    from scipy.signal import welch

    t = np.asarray(t_s, float)
    w = np.asarray(w_m_s, float)
    if t.ndim != 1 or t.shape != w.shape or t.size < 8:
        raise ValueError("t_s and w_m_s must be 1-D arrays of the same length (at least 8 samples)")
    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        raise ValueError("t_s must be increasing")
    nps = nperseg or min(w.size, max(8, 2 ** int(np.log2(max(8, w.size // 8)))))
    f, S = welch(w - w.mean(), fs=1.0 / dt, nperseg=nps)
    fig = _figure()
    ax = fig.add_subplot()
    ok = f > 0
    ax.loglog(f[ok], S[ok], lw=1.0, label=f"Welch estimate (sigma = {np.std(w):.3g} m/s)")
    if model is not None:
        fm = np.logspace(np.log10(f[ok][0]), np.log10(f[ok][-1]), 300)
        ax.loglog(
            fm,
            2 * np.pi * np.asarray(model.psd(2 * np.pi * fm)),
            "k--",
            lw=1.2,
            label=f"{getattr(model, 'name', type(model).__name__)} (sigma = {model.sigma_w_m_s:.3g} m/s)",
        )
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD of w ((m/s)^2/Hz)")
    ax.set_title("vertical gust velocity spectrum")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _plot_static_strain(ds) -> Figure:
    s = ds["node_s"].values
    se = 0.5 * (s[0:-1:2] + s[2::2])
    st = ds["strain"].values
    fig = _figure(7.0, 6.0)
    axes = fig.subplots(4, 1, sharex=True)
    for k, comp in enumerate(ds["component"].values):
        axes[k].plot(se[: st.shape[0]], st[:, k], ".-")
        axes[k].set_ylabel(str(comp), fontsize=8)
        axes[k].grid(True, alpha=0.3)
    axes[-1].set_xlabel("arc length s (m)")
    fig.suptitle(_title(ds, "element strains (eps_x: 1; curvatures: 1/m)"))
    return fig


# ------------------------------------------------------------------------------------------
# frequency responses
# ------------------------------------------------------------------------------------------
#: standard gravity (m/s^2) for the |V|/g and P/g^2 axes of the frequency-response plots
G_M_S2 = 9.80665


def _frf_scale(ds, power: bool) -> tuple[float, str]:
    """Factor and unit label of the plotted FRF quantity: per g (or per g^2) for a base acceleration, per N
    (per N^2) for a tip force."""
    if ds.attrs.get("input_kind", "base_acceleration") == "base_acceleration":
        return (G_M_S2**2, "W/g^2") if power else (G_M_S2, "V/g")
    return (1.0, "W/N^2") if power else (1.0, "V/N")


def _frf_curves(ds, name: str):
    """(label, values over frequency) per resistance (or one curve without resistances)."""
    da = ds[name]
    if "resistance" in da.dims:
        return [(f"R = {float(r):.3g} ohm", da.sel(resistance=r).values) for r in ds["resistance"].values]
    return [("case circuits", da.values)]


def _g_note(ds) -> str:
    return ", g = 9.80665 m/s^2" if ds.attrs.get("input_kind", "base_acceleration") == "base_acceleration" else ""


def _frf_finish(fig, ax, ds, xlabel: str, ylabel: str, what: str) -> Figure:
    """Labels, log grid, legend and title of a frequency-response figure."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(_title(ds, what), fontsize=9)
    return fig


def plot_frf_voltage(ds, port: int | str | None = None) -> Figure:
    """|V|/g (per N for a tip force) against frequency, one curve per resistance, log axes; the
    largest port voltage when ``port`` is None, else that port's (index or name)."""
    ds = _as_dataset(ds)
    _need(ds, "voltage_amplitude", "frequency", analysis="frequency_response")
    k, unit = _frf_scale(ds, power=False)
    v = ds["voltage_amplitude"]
    if port is None:
        v = v.max("port")
        what = "largest port voltage"
    else:
        v = v.sel(port=port) if isinstance(port, str) else v.isel(port=port)
        what = f"voltage of port {v['port'].item()}"
    f = ds["frequency"].values
    fig = _figure()
    ax = fig.add_subplot()
    curves = (
        [(f"R = {float(r):.3g} ohm", v.sel(resistance=r).values) for r in ds["resistance"].values]
        if "resistance" in v.dims
        else [("case circuits", v.values)]
    )
    for lab, y in curves:
        ax.loglog(f, k * y, lw=1.2, label=lab)
    return _frf_finish(fig, ax, ds, "frequency (Hz)", f"|V| ({unit}{_g_note(ds)})", f"frequency response: {what}")


def plot_frf_power(ds) -> Figure:
    """Total time-averaged power P/g^2 (per N^2 for a tip force) against frequency, one curve per
    resistance, log axes, with the peak marked."""
    ds = _as_dataset(ds)
    _need(ds, "total_power", "frequency", analysis="frequency_response")
    k, unit = _frf_scale(ds, power=True)
    f = ds["frequency"].values
    fig = _figure()
    ax = fig.add_subplot()
    for lab, y in _frf_curves(ds, "total_power"):
        ax.loglog(f, k * np.maximum(y, 1e-300), lw=1.2, label=lab)
    fp = float(ds.attrs.get("peak_frequency_hz", np.nan))
    pp = float(ds.attrs.get("peak_total_power", np.nan))
    if np.isfinite(fp) and np.isfinite(pp) and pp > 0:
        ax.plot([fp], [k * pp], "kv", ms=6, label=f"peak {k * pp:.3g} {unit} at {fp:.4g} Hz")
    return _frf_finish(
        fig, ax, ds, "frequency (Hz)", f"mean power ({unit}{_g_note(ds)})", "frequency response: total mean power"
    )


def plot_frf_optimum(ds) -> Figure:
    """P/g^2 against resistance at the peak frequency (``attrs peak_frequency_hz``), with the
    optimum resistance marked; needs a result with a ``resistance`` dimension."""
    ds = _as_dataset(ds)
    _need(ds, "total_power", "resistance", analysis="frequency_response with resistances")
    k, unit = _frf_scale(ds, power=True)
    fp = float(ds.attrs["peak_frequency_hz"])
    kf = int(np.argmin(np.abs(ds["frequency"].values - fp)))
    R = ds["resistance"].values
    order = np.argsort(R)
    P = ds["total_power"].isel(frequency=kf).values
    fig = _figure()
    ax = fig.add_subplot()
    ax.loglog(R[order], k * P[order], "o-", lw=1.2, label=f"f = {fp:.4g} Hz")
    ro = float(ds.attrs.get("optimal_resistance_ohm_at_peak", np.nan))
    if np.isfinite(ro):
        ax.axvline(ro, color="C3", ls="--", lw=1.0, label=f"optimum {ro:.3g} ohm")
    if "port_capacitance" in ds and ds.sizes.get("port", 0) == 1:
        rc = 1.0 / (2 * np.pi * fp * float(ds["port_capacitance"].values[0]))
        ax.axvline(rc, color="0.5", ls=":", lw=1.0, label=f"1/(omega C_p) = {rc:.3g} ohm")
    return _frf_finish(
        fig,
        ax,
        ds,
        "load resistance (ohm)",
        f"mean power ({unit}{_g_note(ds)})",
        "total mean power against resistance at the peak",
    )


def plot_frf_figures(ds, out_dir) -> list[Path]:
    """Save frf_voltage.png, frf_power.png and, with resistances, frf_optimum.png in ``out_dir``."""
    ds = _as_dataset(ds)
    out = Path(out_dir)
    figs = [("frf_voltage", plot_frf_voltage(ds)), ("frf_power", plot_frf_power(ds))]
    if "resistance" in ds.dims and ds.sizes["resistance"] >= 2:
        figs.append(("frf_optimum", plot_frf_optimum(ds)))
    return [save_figure(fig, out / f"{name}.png") for name, fig in figs]


def plot_storage(ds) -> Figure:
    """A circuit network's storage voltages (top) and its cumulative energies (bottom): delivered
    to the DC loads, lost in the diodes and in the other resistors, stored, and the energy the
    harvesters delivered to their circuits."""
    ds = _as_dataset(ds)
    _need(ds, "storage_voltage", analysis="dynamic with a circuit network")
    t = ds["time"].values
    fig = _figure(7.0, 6.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for k, name in enumerate(ds["storage"].values):
        ax1.plot(t, ds["storage_voltage"].values[:, k], lw=1.2, label=str(name))
    ax1.set_ylabel("storage voltage (V)")
    ax1.legend(fontsize=8)
    ax1.set_title(_title(ds, "storage voltage and cumulative energies"))
    curves = [
        ("energy_to_dc_loads", "to the DC loads"),
        ("energy_lost_in_diodes", "lost in diodes"),
        ("energy_lost_in_resistors", "lost in other resistors"),
        ("network_stored_energy", "stored in the network"),
    ]
    for var, label in curves:
        if var in ds:
            ax2.plot(t, ds[var].values, lw=1.2, label=label)
    if "harvested_energy" in ds:
        ax2.plot(t, ds["harvested_energy"].values.sum(axis=1), "k--", lw=1.0, label="delivered by the harvesters")
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("energy (J)")
    ax2.legend(fontsize=8)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    return fig


def plot_energy_balance(ds) -> Figure:
    """The energy balance of a dynamic result against time: the change of the stored energy,
    the works of the external loads, the damping and the circuit loads, the integrator's
    numerical dissipation and the residual (docs/theory.md, section 9)."""
    ds = _as_dataset(ds)
    _need(ds, "work_external", "energy_balance_residual", analysis="dynamic")
    t = ds["time"].values
    stored = (ds["kinetic_energy"] + ds["strain_energy"] + ds["electric_energy"]).values
    fig = _figure()
    ax = fig.add_subplot()
    ax.plot(t, stored - stored[0], lw=1.2, label="change of T + U + E_el")
    for var, label in (
        ("work_external", "W_ext (loads, aerodynamics)"),
        ("work_damping", "W_damp"),
        ("energy_to_loads", "E_loads"),
        ("work_sources", "W_src"),
        ("numerical_dissipation", "numerical dissipation"),
        ("energy_balance_residual", "residual"),
    ):
        if var in ds and np.any(ds[var].values != 0):
            ax.plot(t, ds[var].values, lw=1.0 if var != "energy_balance_residual" else 1.6, label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("energy (J)")
    ax.set_title(_title(ds, "energy balance"))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


# ------------------------------------------------------------------------------------------
# everything for one result
# ------------------------------------------------------------------------------------------
def plot_result(ds, out_dir, t_start_s: float | None = None, t_end_s: float | None = None) -> list[Path]:
    """Write the PNGs that suit the result's analysis into ``out_dir`` and return their paths.

    static: deformation_3d, strain; modal: modes; flutter: flutter; flutter_map: flutter_map
    (flutter speed against the parameter and the growth-rate map); dynamic: tip_history,
    deformation_3d, gust (with
    a gust), energy_balance (with the energy terms), storage (with a circuit network's capacitors)
    and, with electrical ports, voltage_history and rms_bars (over [t_start_s, t_end_s]). Warns when
    the result is marked incomplete.
    """
    if isinstance(ds, xr.Dataset):
        from .results import warn_if_incomplete

        warn_if_incomplete(ds)
    ds = _as_dataset(ds)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    kind = ds.attrs.get("analysis")
    if kind is None:  # guess from the content
        kind = (
            "modal"
            if "mode_shape" in ds
            else ("dynamic" if "time" in ds.dims else ("flutter" if "damping_ratio" in ds else "static"))
        )
    figs: list[tuple[str, Figure]] = []
    if kind == "static":
        figs = [("deformation_3d", plot_deformation_3d(ds)), ("strain", _plot_static_strain(ds))]
    elif kind == "modal":
        figs = [("modes", plot_modes(ds))]
    elif kind == "dynamic":
        figs = [("tip_history", plot_tip_history(ds))]
        if "gust_velocity" in ds.variables or "gust_velocity_at_time" in ds.variables:
            figs.append(("gust", plot_gust(ds)))
        if ds.sizes.get("port", 0):
            figs.append(("voltage_history", plot_voltage_history(ds)))
            if ds.sizes.get("time", 0) >= 2:
                figs.append(("rms_bars", plot_rms_bars(ds, t_start_s, t_end_s)))
        if "storage_voltage" in ds and ds.sizes.get("storage", 0):
            figs.append(("storage", plot_storage(ds)))
        if "energy_balance_residual" in ds and np.all(np.isfinite(ds["energy_balance_residual"].values)):
            figs.append(("energy_balance", plot_energy_balance(ds)))
        figs.append(("deformation_3d", plot_deformation_3d(ds, t_start_s=t_start_s)))
    elif kind == "flutter":
        figs = [("flutter", plot_flutter(ds))]
    elif kind == "flutter_map":
        figs = [("flutter_map", plot_flutter_map(ds))]
    elif kind == "frequency_response":
        return plot_frf_figures(ds, out)
    else:
        raise ValueError(f"unknown analysis {kind!r} in the dataset attributes")
    paths = [save_figure(fig, out / f"{name}.png") for name, fig in figs]
    return paths
