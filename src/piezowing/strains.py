"""Fibre strains, piezoelectric fields and their limits: results of static and dynamic runs.

Conventions (docs/theory.md, "Fibre strains, fields and limits"). The fibre at height ``z``
(along w_z) and chordwise offset ``y`` (along w_y) from an element's reference axis has the axial
strain

    eps_fibre = eps_x + z kappa_y - y kappa_z

of the element's elastic strain (eps - eps0): the strain-based beam's ``w_z' = kappa_y w_x - ...``
and ``w_y' = -kappa_z w_x + ...`` (beam/kinematics.py) stretch the fibre at +z when
kappa_y > 0 (the tip bending down) and shorten the one at +y when kappa_z > 0.

* A piezo layer of thickness t_p and width b_p, centred chordwise on the reference axis at mid-
  plane height z_p, has its mid-plane strain at (z_p, 0) and its extreme strain at the corner of
  (z_p +- t_p/2, +-b_p/2) where |eps_fibre| is largest (reported with its sign).
* Its electric field is E = v / (n t_p): v the voltage of the layer's port, n the number of
  layers in series in its harvester (1 for parallel layers), in the port's polarity.
* The beam's extreme strain is the signed largest |eps_fibre| over the corners of a layup's own
  layers (piezo layers excluded) or, on a segment given by stiffness and inertia, at
  (+-beam_fibre_z_m, +-beam_fibre_y_m) of the case's ``limits``; NaN where neither is known.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import xarray as xr

from .beam.layup import stack_bounds
from .build import element_sections

#: the checked quantities: result variable, limit field of ``Limits``, name in the attributes, units
LIMIT_CHECKS = (
    ("piezo_strain_extreme", "piezo_max_strain", "piezo_strain", "1"),
    ("piezo_field", "depolarization_field_V_m", "piezo_field", "V/m"),
    ("beam_strain_extreme", "beam_allowable_strain", "beam_strain", "1"),
)


class LimitExceededWarning(UserWarning):
    """A run whose fibre strains or piezoelectric fields exceeded a limit of the case's ``limits``."""


@dataclass(frozen=True)
class FibreGeometry:
    """Where a model's fibre strains and fields are evaluated (from the case's sections).

    ``layer_names``: the piezo layers, ``"harvester.layers[j]"``. Per element and layer
    (``(ne, nl)``, NaN / -1 where the layer does not cover the element): ``z_mid_m`` the layer's
    mid-plane height above the reference axis, ``port`` its port, ``field_per_volt_1_m`` the
    field per port volt 1 / (n t_p). ``thickness_m``, ``width_m``: ``(nl,)``. ``beam_corners_m``:
    ``(ne, nc, 2)`` the (z, y) of the beam fibres checked for its extreme strain (NaN: none).
    """

    layer_names: tuple[str, ...]
    z_mid_m: np.ndarray
    thickness_m: np.ndarray
    width_m: np.ndarray
    port: np.ndarray
    field_per_volt_1_m: np.ndarray
    beam_corners_m: np.ndarray


def fibre_strain(strain, z_m, y_m):
    """Axial strain of the fibre at (z, y) from the reference axis: eps_x + z kappa_y - y kappa_z.

    ``strain``: (..., 4) elastic strains (eps_x, kappa_x, kappa_y, kappa_z); ``z_m``, ``y_m``
    broadcast against ``strain[..., 0]``."""
    s = np.asarray(strain, float)
    return s[..., 0] + z_m * s[..., 2] - y_m * s[..., 3]


def _signed_extreme(values: np.ndarray, axis: int) -> np.ndarray:
    """The entry of largest magnitude along ``axis``, with its sign (NaN where all are NaN); of
    two fibres of equal magnitude (a symmetric section in pure bending) the one in tension."""
    mag = np.where(np.isnan(values), -np.inf, np.abs(values) * (1.0 + 1e-14 * (values > 0)))
    k = np.argmax(mag, axis=axis)
    out = np.take_along_axis(values, np.expand_dims(k, axis), axis).squeeze(axis)
    return np.where(np.isinf(np.max(mag, axis=axis)), np.nan, out)


def fibre_geometry(case, model) -> FibreGeometry:
    """The piezo layers' heights, ports and field factors, and the beam's checked fibres, of ``model``
    (built from ``case``)."""
    ne = model.n_elements
    secs = element_sections(case)
    port_of = model.meta.get("port_of_harvester", {})
    names, zs, ts, ws, ports, fpv = [], [], [], [], [], []
    for i, h in enumerate(case.harvesters):
        n_series = len(h.layers) if h.layer_connection == "series" else 1
        for j, lay in enumerate(h.layers):
            names.append(f"{h.name}.layers[{j}]")
            z = np.full(ne, np.nan)
            pt = np.full(ne, -1, dtype=np.int64)
            f = np.full(ne, np.nan)
            for e, zp in secs.z_offsets_m[i][j].items():
                z[e] = zp
                pt[e] = port_of[f"{h.name}[{e}]" if h.per_element else h.name]
                f[e] = 1.0 / (n_series * lay.thickness_m)
            zs.append(z)
            ports.append(pt)
            fpv.append(f)
            ts.append(lay.thickness_m)
            ws.append(lay.width_m)
    nl = len(names)
    # the beam's fibres: a layup's own layers, about each element's reference axis
    corners = []
    lim = case.limits
    seg_of = np.repeat(np.arange(len(case.beam.segments)), [s.n_elements for s in case.beam.segments])
    for e in range(ne):
        seg = case.beam.segments[int(seg_of[e])]
        sec = secs.elements[e].section
        c = []
        if seg.layup is not None and sec is not None:
            own = seg.layup.layers
            for lay, (zb, zt) in zip(own, stack_bounds([l.thickness_m for l in own], seg.layup.z_bottom_m)):
                for zz in (zb - sec.z_ref_m, zt - sec.z_ref_m):
                    c += [(zz, 0.5 * lay.width_m), (zz, -0.5 * lay.width_m)]
        elif lim is not None and lim.beam_fibre_z_m is not None:
            zf, yf = lim.beam_fibre_z_m, lim.beam_fibre_y_m
            c = [(zf, yf), (zf, -yf), (-zf, yf), (-zf, -yf)]
        corners.append(c)
    nc = max([len(c) for c in corners] + [1])
    bc = np.full((ne, nc, 2), np.nan)
    for e, c in enumerate(corners):
        if c:
            bc[e, : len(c)] = c
    return FibreGeometry(
        tuple(names),
        np.array(zs, float).T.reshape(ne, nl),
        np.array(ts, float),
        np.array(ws, float),
        np.array(ports, dtype=np.int64).T.reshape(ne, nl),
        np.array(fpv, float).T.reshape(ne, nl),
        bc,
    )


def strain_field_values(geo: FibreGeometry, strain: np.ndarray, voltage: np.ndarray) -> dict:
    """The fibre strains and fields for elastic ``strain`` (..., ne, 4) and port ``voltage`` (..., np):
    ``piezo_strain_mid``, ``piezo_strain_extreme``, ``piezo_field`` (..., ne, nl) and
    ``beam_strain_extreme`` (..., ne)."""
    s = np.asarray(strain, float)[..., :, None, :]  # (..., ne, 1, 4)
    mid = fibre_strain(s, geo.z_mid_m, 0.0)
    zc = geo.z_mid_m[..., None] + 0.5 * geo.thickness_m[None, :, None] * np.array([1.0, 1.0, -1.0, -1.0])
    yc = 0.5 * geo.width_m[None, :, None] * np.array([1.0, -1.0, 1.0, -1.0]) + 0.0 * zc
    ext = _signed_extreme(fibre_strain(s[..., None, :], zc, yc), axis=-1)
    v = np.asarray(voltage, float)
    covered = geo.port >= 0
    vl = np.where(covered, v[..., np.where(covered, geo.port, 0)], np.nan)
    field = vl * geo.field_per_volt_1_m
    beam = _signed_extreme(
        fibre_strain(
            np.asarray(strain, float)[..., :, None, :], geo.beam_corners_m[..., 0], geo.beam_corners_m[..., 1]
        ),
        axis=-1,
    )
    return {"piezo_strain_mid": mid, "piezo_strain_extreme": ext, "piezo_field": field, "beam_strain_extreme": beam}


_ATTRS = {
    "piezo_strain_mid": {
        "units": "1",
        "long_name": "axial strain at each piezo layer's mid-plane (z_p, y = 0): "
        "eps_x + z_p kappa_y of the elastic strain; NaN where the layer "
        "does not cover the element",
    },
    "piezo_strain_extreme": {
        "units": "1",
        "long_name": "axial strain at each piezo layer's extreme fibre: the "
        "corner (z_p +- t_p/2, +-b_p/2) of largest magnitude, signed",
    },
    "piezo_field": {
        "units": "V/m",
        "long_name": "electric field across each piezo layer, v / (n_series t_p), in its port's polarity",
    },
    "beam_strain_extreme": {
        "units": "1",
        "long_name": "axial strain at the beam section's extreme fibre (largest "
        "magnitude over the layup's own layers' corners, or over "
        "(+-beam_fibre_z_m, +-beam_fibre_y_m) of the case's limits), "
        "signed; NaN: no section geometry",
    },
}


def strain_variables(case, model, x: np.ndarray, v: np.ndarray) -> tuple[dict, dict]:
    """The fibre strains and piezo fields of the states ``x``, ``v`` ((n,) static or (nt, n)
    dynamic): ``(coordinates, data variables)``, each ``{name: (dims, values, attrs)}``."""
    geo = fibre_geometry(case, model)
    ns = model.n_strain
    x = np.asarray(x, float)
    v = np.asarray(v, float)
    eps = (x[..., :ns] - model.arrays.beam.eps0).reshape(*x.shape[:-1], -1, 4)
    vals = strain_field_values(geo, eps, v[..., model.layout.port])
    lead = ("time",) if x.ndim == 2 else ()
    coords = {
        "piezo_layer": (
            "piezo_layer",
            np.array(geo.layer_names, dtype=str),
            {"long_name": "piezo layer: harvester.layers[index] of the case"},
        )
    }
    data = {}
    for name, val in vals.items():
        dims = lead + (("element", "piezo_layer") if name.startswith("piezo") else ("element",))
        data[name] = (dims, val, _ATTRS[name])
    return coords, data


def add_strain_variables(ds: xr.Dataset, case, model, x: np.ndarray, v: np.ndarray) -> None:
    """Add :func:`strain_variables` to ``ds``, and the limit report of ``case.limits`` to its
    attributes (:func:`limit_report`)."""
    coords, data = strain_variables(case, model, x, v)
    ds.coords.update(coords)
    ds.update(data)
    if case.limits is not None:
        ds.attrs.update(limit_report(ds, case.limits))


def _first_crossing_time(t: np.ndarray, m: np.ndarray) -> float:
    """First time the envelope ``m(t)`` (ratio to a limit) exceeds 1, interpolated linearly
    between the two output samples around the crossing (NaN: never)."""
    over = np.nonzero(m > 1.0)[0]
    if over.size == 0:
        return math.nan
    k = int(over[0])
    if k == 0 or not np.isfinite(m[k - 1]):
        return float(t[k])
    return float(t[k - 1] + (1.0 - m[k - 1]) / (m[k] - m[k - 1]) * (t[k] - t[k - 1]))


def limit_report(ds: xr.Dataset, limits) -> dict:
    """Attributes reporting each stated limit: ``limit_<q>_value``, ``_max_ratio`` (largest
    |quantity| / limit), ``_exceeded`` (0/1), ``_element`` and ``_layer`` (where the ratio is
    largest; layer "" for the beam), and for a dynamic result ``_time_s`` (when it is largest),
    ``_first_time_s`` (first exceedance, NaN if none; interpolated between output samples) and
    ``_first_element`` / ``_first_layer`` (where it was first exceeded)."""
    out = {}
    for var, field, q, _ in LIMIT_CHECKS:
        lim = getattr(limits, field)
        if lim is None:
            continue
        da = ds[var]
        r = np.abs(da.values) / lim
        has = np.isfinite(r)
        rr = np.where(has, r, -np.inf)
        p = f"limit_{q}_"
        out[p + "value"] = float(lim)
        if not has.any():
            out.update({p + "max_ratio": math.nan, p + "exceeded": 0, p + "element": -1, p + "layer": ""})
            continue
        idx = np.unravel_index(int(np.argmax(rr)), rr.shape)
        at = dict(zip(da.dims, idx))
        mx = float(rr[idx])
        out[p + "max_ratio"] = mx
        out[p + "exceeded"] = int(mx > 1.0)
        out[p + "element"] = int(at["element"])
        out[p + "layer"] = str(ds["piezo_layer"].values[at["piezo_layer"]]) if "piezo_layer" in at else ""
        if "time" in da.dims:
            t = ds["time"].values
            out[p + "time_s"] = float(t[at["time"]])
            env = rr.reshape(rr.shape[0], -1).max(axis=1)
            out[p + "first_time_s"] = _first_crossing_time(t, env)
            if mx > 1.0:
                k = int(np.nonzero(env > 1.0)[0][0])
                j = np.unravel_index(int(np.argmax(rr[k])), rr.shape[1:])
                at1 = dict(zip(da.dims[1:], j))
                out[p + "first_element"] = int(at1["element"])
                out[p + "first_layer"] = (
                    str(ds["piezo_layer"].values[at1["piezo_layer"]]) if "piezo_layer" in at1 else ""
                )
    return out


_LABELS = {
    "piezo_strain": ("piezo strain", "piezo_max_strain"),
    "piezo_field": ("piezo electric field", "depolarization_field_V_m"),
    "beam_strain": ("beam fibre strain", "beam_allowable_strain"),
}


def limit_messages(ds: xr.Dataset) -> list[str]:
    """One line per exceeded limit in ``ds``'s attributes (empty: none stated or none exceeded)."""
    msgs = []
    for q, (label, field) in _LABELS.items():
        p = f"limit_{q}_"
        if not int(ds.attrs.get(p + "exceeded", 0)):
            continue
        where = f"element {ds.attrs[p + 'element']}"
        if ds.attrs.get(p + "layer"):
            where += f", layer {ds.attrs[p + 'layer']}"
        msg = (
            f"limit exceeded: {label} reached {float(ds.attrs[p + 'max_ratio']):.3g} x limits.{field} "
            f"({float(ds.attrs[p + 'value']):.4g}) at {where}"
        )
        if p + "first_time_s" in ds.attrs:
            first = f"element {ds.attrs[p + 'first_element']}"
            if ds.attrs.get(p + "first_layer"):
                first += f", layer {ds.attrs[p + 'first_layer']}"
            msg += (
                f", t = {float(ds.attrs[p + 'time_s']):.6g} s; first exceeded at t = "
                f"{float(ds.attrs[p + 'first_time_s']):.6g} s ({first})"
            )
        msgs.append(msg)
    return msgs


def check_limits(ds: xr.Dataset, stacklevel: int = 2) -> bool:
    """Warn (:class:`LimitExceededWarning`, one per limit) when ``ds`` reports an exceeded limit;
    True if none was exceeded."""
    msgs = limit_messages(ds)
    for m in msgs:
        warnings.warn(m, LimitExceededWarning, stacklevel=stacklevel + 1)
    return not msgs
