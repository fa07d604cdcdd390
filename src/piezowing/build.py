"""Turn a validated :class:`~piezowing.case.Case` into a discretized :class:`~piezowing.model.Model`."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from dataclasses import dataclass

from .beam.layup import Layer, Section, layer_increment, neutral_axis, section_about, stack_bounds
from .beam.section import point_mass_matrix, rotation_matrix, sectional_mass_matrix
from .case import Case, CaseError, Circuit, ConstantTime, FullBridgeCircuit, SineTime, TableTime, revalidate
from .model import Model, ModelBuilder
from .model.builder import NetElement
from .piezo.harvester import ResolvedLayer, harvester_port
from .loads.signals import Constant, Sine, Table


def to_signal(tf):
    if tf is None:
        return None
    if isinstance(tf, ConstantTime):
        return Constant(tf.value)
    if isinstance(tf, SineTime):
        return Sine(tf.amplitude, tf.frequency_Hz, tf.phase_rad, tf.offset)
    if isinstance(tf, TableTime):
        return Table(tuple(tf.t_s), tuple(tf.value))
    raise TypeError(tf)


def internal_node(unique: int) -> int:
    """Unique node index (0 = root, 2 ne = tip) to the internal 3-nodes-per-element index."""
    if unique == 0:
        return 0
    e, k = divmod(unique - 1, 2)
    return 3 * e + k + 1


def unique_nodes(ne: int) -> np.ndarray:
    """Internal indices of the 2 ne + 1 distinct nodes, root to tip."""
    idx = [0]
    for e in range(ne):
        idx += [3 * e + 1, 3 * e + 2]
    return np.asarray(idx)


def gust_signal(case: Case):
    """The gust history of a case as a tabulated signal, plus the realization for the results.

    Continuous turbulence comes from :func:`piezowing.gust.generate_turbulence_blocks`: the
    realization of a seed is fixed by the seed, the model, the band, the method and the gust's
    sampling step, not by the run length (runs of 4 s and 8 s with one seed see the same gust
    over their first 4 s). Raises :class:`CaseError` for gust parameters the generator rejects.
    """
    from .case import ContinuousGust, OneMinusCosineGust, TableGust
    from . import gust as G

    g = case.gust
    aero = case.aerodynamics
    an = case.analysis
    t_end = getattr(an, "t_end_s", 10.0)
    dt = getattr(an, "dt_s", 1e-2)
    U = aero.speed_m_s
    if isinstance(g, ContinuousGust):
        alt = g.altitude_m if g.altitude_m is not None else aero.altitude_m
        L = g.scale_length_m if g.scale_length_m is not None else G.seed_scale_length(alt)
        sigma = g.sigma_w_m_s if g.sigma_w_m_s is not None else G.seed_intensity(g.intensity)
        if U <= 0:
            raise CaseError("gust: continuous turbulence needs aerodynamics.speed_m_s > 0")
        cls = G.Dryden if g.kind == "dryden" else G.VonKarman
        model = cls(sigma, L, U, standard=g.standard)
        dur = max(t_end - g.start_s, 0.0) + 2 * dt
        # fixed-length blocks from (seed, block index): the realization does not depend on the
        # run length, so a longer run with the same seed sees the same gust first
        try:
            hist = G.generate_turbulence_blocks(
                model, max(dur, 4 * (g.dt_s or dt)), g.dt_s or dt, g.seed, band_hz=g.band_hz, method=g.method
            )
        except ValueError as err:
            raise CaseError(f"gust: {err}") from None
        t = np.asarray(hist.t_s) + g.start_s
        w = np.asarray(hist.w_m_s).copy()
        # the wing enters the turbulence over a short half-cosine taper instead of a step (a step
        # in w would be an impulse in the inflow forcing, which a time step cannot resolve)
        taper = np.clip((t - g.start_s) / max(g.entry_taper_s, 1e-12), 0.0, 1.0)
        w *= 0.5 * (1.0 - np.cos(np.pi * taper)) if g.entry_taper_s > 0 else 1.0
        t = np.concatenate([[min(0.0, t[0] - 1.0)], t])
        w = np.concatenate([[0.0], w])
        meta = {
            "gust_model": g.kind,
            "gust_standard": g.standard,
            "gust_sigma_m_s": sigma,
            "gust_scale_length_m": L,
            "gust_seed": g.seed,
            "gust_band_hz": list(g.band_hz),
            "gust_method": g.method,
        }
    elif isinstance(g, OneMinusCosineGust):
        t = np.arange(0.0, t_end + 2 * dt, min(dt, g.length_m / max(U, 1e-9) / 50))
        w = G.one_minus_cosine(t, g.amplitude_m_s, g.length_m, U, g.start_s)
        meta = {"gust_model": "one_minus_cosine", "gust_amplitude_m_s": g.amplitude_m_s, "gust_length_m": g.length_m}
    elif isinstance(g, TableGust):
        try:
            tg = G.TabulatedGust.from_file(g.file)
        except (OSError, ValueError) as err:
            raise CaseError(f"gust.file: {err}") from None
        t = np.asarray(tg.t_s)
        w = np.asarray(tg.w_m_s)
        meta = {"gust_model": "table", "gust_file": g.file}
    else:  # pragma: no cover
        raise TypeError(g)
    return Table(tuple(t), tuple(w)), t, w, meta


@dataclass(frozen=True)
class RayleighDamping:
    """Rayleigh damping ``C = alpha M + mu K`` from modal ratios: ``zeta(omega) = alpha/(2 omega) + mu omega/2``."""

    alpha_1_s: float  # mass-proportional coefficient (1/s)
    mu_s: float  # stiffness-proportional coefficient (s)
    frequencies_hz: tuple  # the frequencies the ratios were matched at
    ratios: tuple
    modes: tuple  # the 1-based mode numbers, empty when frequencies were given
    note: str

    def ratio_at(self, frequency_hz) -> np.ndarray:
        """The damping ratio the coefficients give at ``frequency_hz``."""
        w = 2 * np.pi * np.asarray(frequency_hz, float)
        return self.alpha_1_s / (2 * w) + self.mu_s * w / 2

    def meta(self) -> dict:
        """The model-metadata entries (``damping_*``) of these coefficients."""
        return {
            "damping_kind": "rayleigh_ratios",
            "damping_alpha_1_s": self.alpha_1_s,
            "damping_mu_s": self.mu_s,
            "damping_frequencies_hz": list(self.frequencies_hz),
            "damping_ratios": list(self.ratios),
            "damping_modes": list(self.modes),
            "damping_note": self.note,
        }


def rayleigh_coefficients(frequencies_hz, ratios, modes=()) -> RayleighDamping:
    """Solve ``zeta_i = alpha / (2 omega_i) + mu omega_i / 2`` at one or two frequencies.

    One frequency: stiffness-proportional only (alpha = 0, mu = 2 zeta / omega). Two: both
    coefficients; ratios that would need a negative coefficient (zeta_2 / zeta_1 outside
    [f_1 / f_2, f_2 / f_1]) raise :class:`CaseError` naming ``beam.damping.ratios``.
    """
    f = [float(x) for x in frequencies_hz]
    z = [float(x) for x in ratios]
    w = [2 * np.pi * x for x in f]
    src = (
        f"modes {list(modes)} ({', '.join(f'{x:.6g}' for x in f)} Hz)"
        if modes
        else f"{', '.join(f'{x:.6g}' for x in f)} Hz"
    )
    if len(f) == 1:
        mu, alpha = 2 * z[0] / w[0], 0.0
        note = (
            f"stiffness-proportional only (one ratio): zeta = {z[0]:g} at {src}, "
            f"zeta(f) = {z[0]:g} f / {f[0]:.6g} Hz elsewhere"
        )
    else:
        if not f[1] > f[0] * (1 + 1e-9):
            raise CaseError(
                f"beam.damping: the two frequencies ({src}) coincide; give one ratio, or two distinct modes"
            )
        d = w[1] ** 2 - w[0] ** 2
        alpha = 2 * w[0] * w[1] * (z[0] * w[1] - z[1] * w[0]) / d
        mu = 2 * (z[1] * w[1] - z[0] * w[0]) / d
        if alpha < -1e-15 * abs(mu) * w[0] ** 2 or mu < 0:
            raise CaseError(
                f"beam.damping.ratios: {z} at {src} need a negative Rayleigh coefficient (alpha = {alpha:.4g} "
                f"1/s, mu = {mu:.4g} s): the ratio of the ratios must lie in [f1/f2, f2/f1] = "
                f"[{f[0] / f[1]:.4g}, {f[1] / f[0]:.4g}]"
            )
        alpha = max(alpha, 0.0)
        note = f"Rayleigh damping matched at {src}: zeta = {z}"
    return RayleighDamping(float(alpha), float(mu), tuple(f), tuple(z), tuple(int(m) for m in modes), note)


def invacuo_frequencies_hz(mb: ModelBuilder, n_modes: int) -> np.ndarray:
    """The first ``n_modes`` in-vacuo short-circuit frequencies (Hz) of the structure built so far,
    about the undeformed state (the builder's damping plays no part)."""
    from .solvers.modal import solve_modal

    pre = mb.build()
    x = pre.layout.zeros()
    x[pre.layout.strain] = pre.arrays.beam.eps0
    n = min(int(n_modes), pre.n_strain)
    return np.asarray(solve_modal(pre.arrays, x, None, n, "short").frequency_hz[:n], float)


def _beam_damping(case: Case, mb: ModelBuilder) -> RayleighDamping | None:
    """``case.beam.damping`` converted to Rayleigh coefficients and applied to every element of ``mb``."""
    d = case.beam.damping
    if d is None:
        return None
    if d.modes is not None:
        freqs = invacuo_frequencies_hz(mb, max(d.modes))
        if max(d.modes) > freqs.size:
            raise CaseError(f"beam.damping.modes: mode {max(d.modes)} asked for, but the beam has {freqs.size} modes")
        f = [float(freqs[m - 1]) for m in d.modes]
        if any(not x > 0 for x in f):
            raise CaseError(
                f"beam.damping.modes: modes {d.modes} include an unstable (imaginary) mode at the undeformed state"
            )
        ray = rayleigh_coefficients(f, d.ratios, d.modes)
    else:
        ray = rayleigh_coefficients(d.frequencies_hz, d.ratios)
    # the segments carry no damping of their own (the schema forbids both): set every element's
    for e in range(mb.n_elements):
        mb.C[e] = ray.mu_s * mb.K[e]
        mb.alpha[e] = ray.alpha_1_s
    mb.meta.update(ray.meta())
    return ray


class GustBandWarning(UserWarning):
    """A continuous gust whose frequency band leaves out structural modes."""


#: how many in-vacuo modes the gust band is checked against
GUST_BAND_MODES = 3


def _check_gust_band(case: Case, mb: ModelBuilder) -> None:
    """Note in ``mb.meta['gust_band_note']`` the first :data:`GUST_BAND_MODES` in-vacuo modes a
    continuous gust's band leaves out; warn (:class:`GustBandWarning`) when mode 1 is one of them.

    The seed's 0.1-6 Hz band holds the seed wing's first mode but not its second (12.8 Hz): that
    is noted, not warned about."""
    from .case import ContinuousGust

    g = case.gust
    if not isinstance(g, ContinuousGust):
        return
    lo, hi = g.band_hz
    f = invacuo_frequencies_hz(mb, GUST_BAND_MODES)
    out = [(i + 1, float(x)) for i, x in enumerate(f) if x > 0 and not lo <= x <= hi]
    if out:
        listed = ", ".join(f"mode {i} at {x:.3g} Hz" for i, x in out)
        note = (
            f"gust.band_hz = [{lo:g}, {hi:g}] Hz leaves out {listed} (in vacuo, short circuit): the turbulence "
            f"does not excite them; widen gust.band_hz to include them"
        )
        mb.meta["gust_band_note"] = note
        if out[0][0] == 1:
            warnings.warn(note, GustBandWarning, stacklevel=4)


@dataclass(frozen=True)
class ElementSection:
    """The sectional matrices of one element, and how they were obtained.

    ``uniform``: the element has its segment's section unchanged (no harvester adds structure
    to it). ``section``: the layup :class:`~piezowing.beam.layup.Section` of the element
    (piezo layers that add structure included), None for a segment given by stiffness and
    inertia. ``piezo_z_m``: mid-plane offset z_p of every piezo layer on the element from its
    reference axis, keyed by (harvester index, layer index).
    """

    K: np.ndarray
    Ms: np.ndarray
    uniform: bool
    section: Section | None
    piezo_z_m: dict


@dataclass(frozen=True)
class ElementSections:
    elements: tuple  # ElementSection per element, root to tip
    layers: tuple  # per harvester: its layers as ResolvedLayer (e31, eps33^S resolved)
    z_offsets_m: tuple  # per harvester, per layer: {element: z_p}


def _inertia_args(inn):
    """(m, cg_y, cg_z, Ixx, Iyy, Izz) of an Inertia; an inertia on the edge of the triangle
    inequality within the case tolerance (a flat plate, Ixx = Iyy + Izz up to round-off) is put
    exactly on it, so the section's second moments are not negative by round-off."""
    I = [inn.Ixx_kg_m, inn.Iyy_kg_m, inn.Izz_kg_m]
    big = max(range(3), key=lambda k: I[k])
    rest = sum(I) - I[big]
    if I[big] - rest > 1e-12 * I[big]:  # beyond sectional_mass_matrix's own round-off allowance
        I[big] = rest
    return inn.mass_per_length_kg_m, inn.cg_offset_y_m, inn.cg_offset_z_m, *I


def _beam_layer(lay) -> Layer:
    E, G, rho = lay.mechanics()
    return Layer(E, G, rho, lay.thickness_m, lay.width_m)


def element_sections(case: Case) -> ElementSections:
    """Sectional stiffness and mass of every element, with the piezo layers' offsets z_p.

    A segment given by stiffness and inertia keeps them; a layup segment gets the section of its
    layers about their composite neutral axis. Piezo layers of a harvester whose structure is
    'added' add their stiffness and mass to the elements they cover: about the given reference
    axis at ``z_offset_m`` (stiffness/inertia segments), or stacked on the layup, the element's
    section and neutral axis then including them. On a layup segment z_p is measured from the
    element's neutral axis. Raises :class:`CaseError` naming the field.
    """
    segs = case.beam.segments
    ne = case.beam.n_elements
    seg_of = np.repeat(np.arange(len(segs)), [s.n_elements for s in segs])
    covering: list[list] = [[] for _ in range(ne)]  # (harvester, layer index, layer, added)
    resolved = []
    for i, h in enumerate(case.harvesters):
        added = h.resolved_structure() == "added"
        resolved.append(
            tuple(ResolvedLayer(l.e31(), l.eps33(), l.thickness_m, l.width_m, l.z_offset_m) for l in h.layers)
        )
        els = range(ne) if h.elements == "all" else h.elements
        for e in els:
            on_layup = segs[seg_of[e]].layup is not None
            for j, lay in enumerate(h.layers):
                if on_layup and lay.z_offset_m is not None:
                    raise CaseError(
                        f"harvesters[{i}].layers[{j}].z_offset_m: element {e} is on a layup segment, where "
                        f"the offset is computed from the neutral axis; remove z_offset_m (stack: top or "
                        f"bottom places the layer)"
                    )
                if not on_layup and lay.z_offset_m is None:
                    raise CaseError(
                        f"harvesters[{i}].layers[{j}].z_offset_m: missing; element {e} is on a segment given "
                        f"by stiffness and inertia, so the layer's offset from the reference axis is needed"
                    )
                covering[e].append((i, j, lay, added))
    base: dict[int, tuple] = {}
    out = []
    for e in range(ne):
        si = int(seg_of[e])
        seg = segs[si]
        if si not in base:
            if seg.layup is not None:
                sec = seg.layup.section()
                base[si] = (sec.stiffness_matrix(), sec.mass_matrix(), sec)
            else:
                try:
                    K = seg.stiffness.matrix()
                except ValueError as err:
                    raise CaseError(f"beam.segments[{si}].stiffness: {err}") from None
                base[si] = (K, sectional_mass_matrix(*_inertia_args(seg.inertia)), None)
        K, Ms, sec = base[si]
        zs: dict = {}
        uniform = not any(added for *_, added in covering[e])
        if seg.layup is not None and covering[e]:
            top = [c for c in covering[e] if c[2].stack == "top"]
            bottom = [c for c in covering[e] if c[2].stack == "bottom"]
            own = seg.layup.beam_layers()
            entries = [(c, _beam_layer(c[2]) if c[3] else None, c[2].thickness_m) for c in reversed(bottom)]
            entries += [(None, l, l.thickness_m) for l in own]
            entries += [(c, _beam_layer(c[2]) if c[3] else None, c[2].thickness_m) for c in top]
            z0 = seg.layup.z_bottom_m - sum(c[2].thickness_m for c in bottom)
            bounds = stack_bounds([t for *_, t in entries], z0)
            act = [(l, b) for (_, l, _), b in zip(entries, bounds) if l is not None]
            if not uniform:
                ls, bs = [a[0] for a in act], [a[1] for a in act]
                sec = section_about(ls, bs, neutral_axis(ls, bs))
                K, Ms = sec.stiffness_matrix(), sec.mass_matrix()
            for (c, _, _), (zb, zt) in zip(entries, bounds):
                if c is not None:
                    zs[(c[0], c[1])] = 0.5 * (zb + zt) - sec.neutral_axis_z_m
        elif covering[e]:
            K, Ms = K.copy(), Ms.copy()
            for i, j, lay, added in covering[e]:
                zs[(i, j)] = lay.z_offset_m
                if added:
                    dK, dM = layer_increment(_beam_layer(lay), lay.z_offset_m)
                    K += dK
                    Ms += dM
        out.append(ElementSection(K, Ms, uniform, sec, zs))
    z_by = tuple(
        tuple(
            {e: out[e].piezo_z_m[(i, j)] for e in range(ne) if (i, j) in out[e].piezo_z_m} for j in range(len(h.layers))
        )
        for i, h in enumerate(case.harvesters)
    )
    return ElementSections(tuple(out), tuple(resolved), z_by)


def build_model(case: Case) -> Model:
    """The discretized model of ``case``, validated again first (``model_copy`` skips validation).

    Raises :class:`CaseError` for a case the schema rejects or that cannot be discretized.
    """
    return _build_model(revalidate(case))


def _build_model(case: Case) -> Model:
    """:func:`build_model` of an already validated case."""
    mb = ModelBuilder()
    secs = element_sections(case)
    first = 0
    for seg in case.beam.segments:
        rot = None
        if seg.sweep_deg or seg.dihedral_deg or seg.twist_deg:
            rot = rotation_matrix(np.radians(seg.sweep_deg), np.radians(seg.dihedral_deg), np.radians(seg.twist_deg))
        own = secs.elements[first : first + seg.n_elements]
        first += seg.n_elements
        if all(es.uniform for es in own):  # one segment of equal elements, as given
            mb.add_segment(
                seg.n_elements,
                seg.length_m,
                own[0].K,
                own[0].Ms,
                seg.damping_s,
                seg.initial_strain,
                rot,
                seg.mass_damping_1_s,
            )
            continue
        le = seg.length_m / seg.n_elements  # covered elements differ: one element at a time
        for k, es in enumerate(own):
            mb.add_segment(
                1, le, es.K, es.Ms, seg.damping_s, seg.initial_strain, rot if k == 0 else None, seg.mass_damping_1_s
            )
    ne = mb.n_elements
    for pm in case.beam.point_masses:
        node = 3 * ne - 1 if pm.node == "tip" else internal_node(pm.node)
        inertia = None if pm.inertia is None else pm.inertia.tensor()
        mb.add_point_mass(node, point_mass_matrix(pm.mass_kg, pm.offset_m, inertia))
    L = case.loads
    mb.set_gravity(L.gravity_m_s2)
    if L.base_excitation is not None:
        mb.set_base_acceleration(L.base_excitation.direction, to_signal(L.base_excitation.acceleration_m_s2))
    for p in L.point:
        node = 3 * ne - 1 if p.node == "tip" else internal_node(p.node)
        mb.add_point_load(node, p.force_N, p.moment_Nm, p.frame == "follower", to_signal(p.time))
    for d in L.distributed:
        els = range(ne) if d.elements == "all" else d.elements
        mb.add_distributed_load(els, d.force_N_m, d.moment_Nm_m, d.frame == "follower", to_signal(d.time))
    # harvesters -> named harvester instances (B, C)
    lengths = np.asarray(mb.lengths)
    instances: dict[str, tuple] = {}
    groups: dict[str, list[str]] = {}
    for i, h in enumerate(case.harvesters):
        els = list(range(ne)) if h.elements == "all" else list(h.elements)
        try:
            if h.per_element:
                names = []
                for e in els:
                    nm = f"{h.name}[{e}]"
                    instances[nm] = (
                        *harvester_port(
                            secs.layers[i],
                            [e],
                            lengths,
                            ne,
                            h.layer_connection,
                            secs.z_offsets_m[i],
                            h.extension_coupling,
                        ),
                        (e,),
                    )
                    names.append(nm)
                groups[h.name] = names
            else:
                instances[h.name] = (
                    *harvester_port(
                        secs.layers[i], els, lengths, ne, h.layer_connection, secs.z_offsets_m[i], h.extension_coupling
                    ),
                    tuple(els),
                )
                groups[h.name] = [h.name]
        except ValueError as err:
            raise CaseError(f"harvesters[{i}]: {err}") from None
    port_of: dict[str, int] = {}
    connected: set[str] = set()
    for ci, c in enumerate(case.circuits):
        if not isinstance(c, Circuit):
            _add_network(mb, ci, c, groups, instances, connected, port_of, to_signal)
            continue
        hs = list(groups) if c.harvesters == "all" else list(c.harvesters)
        inst = [n for h in hs for n in groups[h]]
        connected.update(inst)
        if c.wiring == "parallel":
            B = sum(instances[n][0] for n in inst)
            C = sum(instances[n][1] for n in inst)
            nm = f"circuit{ci}"
            ports = [mb.add_port(nm, B, C, harvesters=inst)]
        else:
            ports = [mb.add_port(n, instances[n][0], instances[n][1], harvesters=(n,)) for n in inst]
        for n, p in zip(inst, ports * (len(inst) if len(ports) == 1 else 1)):
            port_of[n] = p
        if c.kind == "resistor":
            if c.wiring == "series":
                mb.connect_load(ports, c.resistance_ohm, "series")
            else:
                for p in ports:
                    mb.connect_load([p], c.resistance_ohm)
        elif c.kind == "short":
            for p in ports:
                mb.short(p)
        elif c.kind == "open":
            pass
        elif c.kind == "rl_shunt":
            for p in ports:
                mb.connect_rl(p, c.resistance_ohm, c.inductance_H)
        elif c.kind == "voltage":
            sig = to_signal(c.voltage_V)
            for p in ports:
                mb.prescribe_voltage(p, sig)
        elif c.kind == "rate_feedback":
            for p in ports:
                mb.rate_feedback(p, c.gain_ohm, float("inf") if c.saturation_V is None else c.saturation_V)
    # harvesters not connected to any circuit are open-circuited (they still stiffen the beam)
    for n, (B, C, _) in instances.items():
        if n not in connected:
            port_of[n] = mb.add_port(n, B, C, harvesters=(n,))
    mb.meta["port_of_harvester"] = port_of
    _beam_damping(case, mb)
    if case.gust is not None:
        _check_gust_band(case, mb)
    if case.aerodynamics is not None:
        a = case.aerodynamics
        gust = None
        ahead = None
        if case.gust is not None:
            gust, gt, gw, gmeta = gust_signal(case)
            mb.meta["gust_t_s"] = gt
            mb.meta["gust_w_m_s"] = gw
            mb.meta.update(gmeta)
        # frozen turbulence: a strip further forward (+y) meets the gust earlier
        semichord = 0.5 * a.chord_m
        d = a.reference_axis_from_le_m - semichord  # distance of the midchord ahead of the reference axis
        if case.gust is not None:
            from .kernels import nodal_states

            pre = mb.build()
            x = pre.layout.zeros()
            x[pre.layout.strain] = pre.arrays.beam.eps0
            H, _ = nodal_states(x, pre.layout.zeros(), pre.arrays)
            y_mid = H[1::3, 0, 1]  # the strips' positions along the flight direction, undeformed
            ahead = y_mid.max() - y_mid
        theta = np.radians(-a.zero_lift_aoa_deg)
        cla = a.lift_slope_per_rad
        if a.spanwise is not None or a.tip_loss is not None or a.lift_slope_correction is not None:
            semichord, d, theta, cla = _spanwise_strips(a, np.asarray(mb.lengths, float))
        mb.set_aerodynamics(
            a.density(),
            a.speed_m_s,
            semichord,
            d,
            a.n_inflow_states,
            np.radians(a.root_aoa_deg),
            theta,
            cla,
            gust,
            ahead,
            a.drag_cd0,
            a.drag_cd2_per_rad2,
        )
    return mb.build()


def _spanwise_strips(a, lengths: np.ndarray):
    """Per-strip semichord, midchord offset, zero-lift line angle and lift slope (the 3-D
    corrections applied) from the aerodynamics section's spanwise tables, tip loss and lift-slope
    correction (:mod:`piezowing.aero.corrections`; strips at the elements' mid nodes, at arc
    lengths from the root along the undeformed reference axis)."""
    from .aero.corrections import strip_lift_factors

    sw = a.spanwise

    def field(name, scalar):
        t = None if sw is None else getattr(sw, name)
        if t is None:
            return lambda s: np.full(np.shape(s), float(scalar))
        return t.at

    s_mid = np.cumsum(lengths) - 0.5 * lengths
    span = float(np.sum(lengths))
    chord, a0 = field("chord_m", a.chord_m), field("lift_slope_per_rad", a.lift_slope_per_rad)
    c = chord(s_mid)
    xref = field("reference_axis_from_le_m", a.reference_axis_from_le_m)(s_mid)
    bad = np.flatnonzero(xref > c)
    if bad.size:
        e = int(bad[0])
        raise CaseError(
            f"aerodynamics.spanwise.reference_axis_from_le_m: at the strip of element {e} (s = "
            f"{s_mid[e]:.4g} m) the reference axis, {xref[e]:.4g} m behind the leading edge, lies behind "
            f"the trailing edge (chord {c[e]:.4g} m)"
        )
    theta = np.radians(-field("zero_lift_aoa_deg", a.zero_lift_aoa_deg)(s_mid))
    corr = a.lift_slope_correction
    kappa = strip_lift_factors(
        s_mid,
        lengths,
        chord,
        a0,
        span,
        tip_loss_k=None if a.tip_loss is None else a.tip_loss.k,
        correction=None if corr is None else corr.kind,
        aspect_ratio=None if corr is None else corr.aspect_ratio,
        n_terms=40 if corr is None else corr.n_terms,
    )
    return 0.5 * c, xref - 0.5 * c, theta, a0(s_mid) * kappa


def _add_network(mb: ModelBuilder, ci: int, c, groups, instances, connected, port_of, to_signal) -> None:
    """A circuit network (``kind: network``, or a convenience form that expands into one) into the
    builder: each harvester element becomes one port (its harvesters' instances in parallel),
    named ``network.element``. Errors name ``circuits[ci]`` and the element."""
    net = c.network(list(groups)) if isinstance(c, FullBridgeCircuit) else c
    els = []
    for el in net.elements:
        port = -1
        if el.kind == "harvester":
            inst = [n for h in el.harvesters for n in groups[h]]
            connected.update(inst)
            port = mb.add_port(
                f"{net.name}.{el.name}",
                sum(instances[n][0] for n in inst),
                sum(instances[n][1] for n in inst),
                harvesters=inst,
            )
            for n in inst:
                port_of[n] = port
        sig = to_signal(el.current_A) if el.kind == "current_source" else None
        els.append(
            NetElement(
                el.name,
                el.kind,
                tuple(el.nodes),
                tuple(float(x) for x in el.parameters()),
                port,
                sig,
                getattr(el, "control", None),
                getattr(el, "opens_on", None),
            )
        )
    try:
        mb.add_network(net.name, list(net.nodes), els)
    except ValueError as err:
        raise CaseError(f"circuits[{ci}] ({c.kind}): {err}") from None
