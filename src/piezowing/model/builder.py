"""A discretized model: the builder that turns physical inputs into the per-domain parameter
structures (:mod:`piezowing.model.parameters`) and the state layout.

The builder is the one place where physical descriptions (segments, loads, harvesters,
circuits, aerodynamic strips) become arrays; the compiled kernels never see Python objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..aero.inflow import inflow_matrices
from ..loads.signals import Constant, Signal, pack_signals
from ..piezo.circuits import PORT_CIRCUIT, PORT_NETWORK, PORT_PRESCRIBED
from ..piezo import network as net
from .layout import StateLayout
from .parameters import AeroParams, BeamParams, CircuitParams, LoadParams, SignalTable, SystemArrays, no_aerodynamics


@dataclass
class Port:
    """An electrical port: one harvester (or a parallel group) with its coupling and capacitance."""

    name: str
    B: np.ndarray  # (4 ne,) coupling vector, C m (flat-bending entries)
    Cp_F: float
    kind: int = PORT_NETWORK
    signal: int = -1
    harvesters: tuple = ()
    feedback_gain_ohm: float = 0.0
    feedback_saturation_V: float = float("inf")


@dataclass(frozen=True)
class NetElement:
    """An element of a circuit network (:mod:`piezowing.piezo.network`): ``kind`` a key of
    :data:`~piezowing.piezo.network.ELEMENT_KINDS`, ``nodes`` its two node names (a, b; current
    counted from a through the element to b), ``par`` its parameters in the order of
    ``el_par`` (SI), ``port`` the harvester port (kind ``harvester``), ``signal`` the current of a
    current source (A)."""

    name: str
    kind: str
    nodes: tuple
    par: tuple = ()
    port: int = -1
    signal: Signal | None = None
    control: str | None = None  # switch: the harvester or current source whose current zero closes it
    opens_on: str | None = None  # switch: the element whose voltage zero opens it (None: its own current zero)


@dataclass
class Model:
    arrays: SystemArrays
    node_s_m: np.ndarray  # arc length of each node
    element_of_node: np.ndarray
    ports: list
    circuits: list
    n_elements: int
    signals: list = field(default_factory=list)
    meta: dict = field(default_factory=dict)

    @property
    def layout(self) -> StateLayout:
        """Where every unknown lives (the same object the kernels read as ``arrays.layout``)."""
        return self.arrays.layout

    @property
    def n_strain(self) -> int:
        return 4 * self.n_elements

    @property
    def n_ports(self) -> int:
        return len(self.ports)

    @property
    def tip_node(self) -> int:
        return 3 * self.n_elements - 1


class ModelBuilder:
    """Incrementally assembles a model. Lengths in m, forces in N, moments in N m."""

    def __init__(self):
        self.lengths: list[float] = []
        self.joints: list[np.ndarray] = []
        self.K: list[np.ndarray] = []
        self.C: list[np.ndarray] = []
        self.Ms: list[np.ndarray] = []
        self.eps0: list[np.ndarray] = []
        self.alpha: list[float] = []
        self.gravity = np.zeros(3)
        self.base_dir = np.zeros(3)
        self.base_sig = -1
        self.point: list = []
        self.dist: list = []
        self.pm: list = []
        self.signals: list[Signal] = []
        self.ports: list[Port] = []
        self.G_entries: list = []
        self.rl: list = []
        self.networks: list = []  # (name, node names, [NetElement], graph, initial voltages, signals)
        self.h_root = np.zeros((4, 3))
        self.h_root[1:] = np.eye(3)
        self.meta: dict = {}
        self.aero = None

    # structure -------------------------------------------------------------------------
    def add_segment(
        self,
        n_elements: int,
        length_m: float,
        stiffness: np.ndarray,
        mass_sec: np.ndarray,
        damping_s: float = 0.0,
        eps0=None,
        rotation: np.ndarray | None = None,
        mass_damping_1_s: float = 0.0,
    ) -> range:
        """Append ``n_elements`` equal elements; ``rotation`` is applied at the segment's start.

        Damping: ``C = damping_s * K`` (stiffness-proportional) plus a mass-proportional force
        ``mass_damping_1_s * M hdot`` on the motion relative to the root frame (air damping).
        """
        if n_elements < 1:
            raise ValueError("n_elements must be >= 1")
        if not length_m > 0:
            raise ValueError("segment length must be positive")
        K = np.asarray(stiffness, float)
        if K.shape != (4, 4):
            raise ValueError("stiffness must be 4x4")
        first = len(self.lengths)
        e0 = np.zeros(4) if eps0 is None else np.asarray(eps0, float)
        for i in range(n_elements):
            self.lengths.append(length_m / n_elements)
            G = np.eye(4)
            if i == 0 and rotation is not None:
                G[1:, 1:] = np.asarray(rotation, float)
            self.joints.append(G)
            self.K.append(K)
            self.C.append(damping_s * K)
            self.alpha.append(float(mass_damping_1_s))
            self.Ms.append(np.asarray(mass_sec, float))
            self.eps0.append(e0)
        return range(first, first + n_elements)

    @property
    def n_elements(self) -> int:
        return len(self.lengths)

    def signal(self, s: Signal | None) -> int:
        if s is None:
            return -1
        self.signals.append(s)
        return len(self.signals) - 1

    # loads ----------------------------------------------------------------------------
    def set_gravity(self, g_m_s2) -> None:
        self.gravity = np.asarray(g_m_s2, float)

    def set_base_acceleration(self, direction, signal: Signal) -> None:
        """Root translates with acceleration ``direction * signal(t)`` (m/s^2)."""
        self.base_dir = np.asarray(direction, float)
        self.base_sig = self.signal(signal)

    def add_point_load(
        self, node: int, force_N=(0, 0, 0), moment_Nm=(0, 0, 0), follower=False, signal: Signal | None = None
    ) -> None:
        self.point.append(
            (node, np.r_[np.asarray(force_N, float), np.asarray(moment_Nm, float)], int(follower), self.signal(signal))
        )

    def add_point_mass(self, node: int, pseudo_inertia: np.ndarray) -> None:
        """A rigid body attached at internal node ``node``, given by its 4 x 4 pseudo-inertia about
        the node in the node's frame (:func:`piezowing.beam.mass.point_mass_matrix`)."""
        Mp = np.asarray(pseudo_inertia, float)
        if (
            Mp.shape != (4, 4)
            or not np.all(np.isfinite(Mp))
            or not np.allclose(Mp, Mp.T, rtol=0, atol=1e-14 * abs(Mp).max())
        ):
            raise ValueError("point mass: the pseudo-inertia must be a finite symmetric 4 x 4 matrix")
        if not Mp[0, 0] > 0:
            raise ValueError("point mass: the mass must be positive")
        self.pm.append((int(node), 0.5 * (Mp + Mp.T)))

    def add_distributed_load(
        self, elements, force_N_m=(0, 0, 0), moment_Nm_m=(0, 0, 0), follower=False, signal: Signal | None = None
    ) -> None:
        sig = self.signal(signal)
        vec = np.r_[np.asarray(force_N_m, float), np.asarray(moment_Nm_m, float)]
        for e in elements:
            self.dist.append((int(e), vec, int(follower), sig))

    # electrical ------------------------------------------------------------------------
    def add_port(self, name: str, B: np.ndarray, Cp_F: float, harvesters=()) -> int:
        if not Cp_F > 0:
            raise ValueError(f"port {name!r}: capacitance must be positive")
        self.ports.append(Port(name, np.asarray(B, float), float(Cp_F), harvesters=tuple(harvesters)))
        return len(self.ports) - 1

    def connect_load(self, ports: list[int], resistance_ohm: float, wiring: str = "series") -> None:
        """Resistive load across one port, or across several wired in series."""
        if not resistance_ohm > 0:
            raise ValueError("resistance must be positive")
        if wiring != "series":
            raise ValueError("ports wired in parallel are merged into one port before connecting a load")
        for p in ports:
            for q in ports:
                self.G_entries.append((p, q, 1.0 / resistance_ohm))

    def connect_rl(self, port: int, resistance_ohm: float, inductance_H: float) -> None:
        if not (resistance_ohm >= 0 and inductance_H > 0):
            raise ValueError("R-L shunt needs R >= 0 and L > 0")
        self.rl.append((port, float(resistance_ohm), float(inductance_H)))

    def prescribe_voltage(self, port: int, signal: Signal) -> None:
        self.ports[port].kind = PORT_PRESCRIBED
        self.ports[port].signal = self.signal(signal)

    def short(self, port: int) -> None:
        self.prescribe_voltage(port, Constant(0.0))

    def rate_feedback(self, port: int, gain_ohm: float, saturation_V: float = float("inf")) -> None:
        """Drive ``port`` by an amplifier fed back from the port's own current: ``v = -g B . epsdot``
        (collocated rate feedback, :func:`piezowing.piezo.circuits.feedback_voltage`)."""
        if not (gain_ohm > 0 and np.isfinite(gain_ohm)):
            raise ValueError(f"rate feedback: the gain must be positive and finite, got {gain_ohm!r} Ohm")
        if not saturation_V > 0:
            raise ValueError(f"rate feedback: the saturation voltage must be positive, got {saturation_V!r} V")
        self.prescribe_voltage(port, Constant(0.0))
        self.ports[port].feedback_gain_ohm = float(gain_ohm)
        self.ports[port].feedback_saturation_V = float(saturation_V)

    def add_network(self, name: str, nodes, elements) -> None:
        """A circuit network: named ``nodes`` (ground, named ``ground``, is implicit) and its
        :class:`NetElement` list. Checked here (a ``ValueError`` naming the element or node): known
        kinds and nodes, parameters in range, each harvester port in one circuit only, the graph
        (:func:`~piezowing.piezo.network.check_topology`) and the initial voltages."""
        nodes = [str(n) for n in nodes]
        for n in nodes:
            if n in net.GROUND_NAMES:
                raise net.NetworkError(
                    f"network {name!r}: node {n!r} is the ground, which every network has; do not list it in nodes"
                )
        if len(set(nodes)) != len(nodes):
            raise net.NetworkError(f"network {name!r}: a node is listed twice in {nodes}")
        seen = set()
        graph = []
        for el in elements:
            if el.name in seen:
                raise net.NetworkError(f"network {name!r}: element name {el.name!r} is used twice")
            seen.add(el.name)
            if el.kind not in net.ELEMENT_KINDS:
                raise net.NetworkError(
                    f"network {name!r}, element {el.name!r}: unknown kind {el.kind!r} "
                    f"(one of {sorted(net.ELEMENT_KINDS)})"
                )
            if len(el.nodes) != 2:
                raise net.NetworkError(f"network {name!r}, element {el.name!r}: needs two nodes, got {list(el.nodes)}")
            idx = []
            for nd in el.nodes:
                if str(nd) in net.GROUND_NAMES:
                    idx.append(-1)
                elif str(nd) in nodes:
                    idx.append(nodes.index(str(nd)))
                else:
                    raise net.NetworkError(
                        f"network {name!r}, element {el.name!r}: node {nd!r} is not a node of the "
                        f"network (nodes: {nodes} and ground)"
                    )
            _check_element_par(name, el)
            if el.kind == "harvester":
                if not 0 <= el.port < len(self.ports):
                    raise net.NetworkError(f"network {name!r}, element {el.name!r}: port {el.port} does not exist")
                pt = self.ports[el.port]
                busy = (
                    pt.kind != PORT_NETWORK
                    or any(p == el.port or q == el.port for p, q, _ in self.G_entries)
                    or any(r[0] == el.port for r in self.rl)
                )
                if busy:
                    raise net.NetworkError(
                        f"network {name!r}, element {el.name!r}: port {pt.name!r} is already "
                        f"connected to another circuit"
                    )
                pt.kind = PORT_CIRCUIT
            graph.append((el.name, net.ELEMENT_KINDS[el.kind], idx[0], idx[1]))
        kinds = {el.name: el.kind for el in elements}
        for el in elements:
            if el.kind != "switch":
                continue
            if el.control is None:
                raise net.NetworkError(
                    f"network {name!r}, element {el.name!r}: a switch needs its control (the harvester or "
                    f"current source whose current zero closes it)"
                )
            if kinds.get(el.control) not in ("harvester", "current_source"):
                what = "is not an element of the network" if el.control not in kinds else f"is a {kinds[el.control]}"
                raise net.NetworkError(
                    f"network {name!r}, element {el.name!r}: its control {el.control!r} {what}; it must "
                    f"name a harvester or a current source of the network"
                )
            if el.opens_on is not None and el.opens_on not in kinds:
                raise net.NetworkError(
                    f"network {name!r}, element {el.name!r}: opens_on {el.opens_on!r} is not an element of the network"
                )
        net.check_topology(name, nodes, graph)
        cons = [
            (el.name, a, b, float(el.par[1]) if el.kind == "capacitor" else 0.0)
            for el, (_, _, a, b) in zip(elements, graph)
            if el.kind in ("capacitor", "harvester")
        ]
        v0 = net.initial_node_voltages(name, nodes, cons)
        sig = [self.signal(el.signal) if el.kind == "current_source" else -1 for el in elements]
        self.networks.append((name, nodes, list(elements), graph, v0, sig))

    # aerodynamics -------------------------------------------------------------------------
    def set_aerodynamics(
        self,
        density_kg_m3: float,
        speed_m_s: float,
        semichord_m,
        midchord_ahead_m,
        n_inflow: int = 6,
        root_aoa_rad: float = 0.0,
        zero_lift_line_rad=0.0,
        lift_slope_per_rad=2 * np.pi,
        gust=None,
        strip_ahead_m=None,
        drag_cd0=0.0,
        drag_cd2_per_rad2=0.0,
    ) -> None:
        """Peters finite-state strips on every element (per-element arrays or scalars).

        ``strip_ahead_m``: each strip's distance behind the most forward one along the flight
        direction (m); a frozen gust reaches it ``strip_ahead_m / speed`` later (default 0).
        ``drag_cd0``, ``drag_cd2_per_rad2``: the profile drag polar cd = cd0 + cd2 alpha_eff^2
        (default 0: no profile drag; see :func:`~piezowing.aero.strips.strip_loads_into`)."""
        if not density_kg_m3 > 0:
            raise ValueError("air density must be positive")
        if not speed_m_s >= 0:
            raise ValueError("freestream speed must be non-negative")
        self.aero = dict(
            rho=float(density_kg_m3),
            U=float(speed_m_s),
            b=semichord_m,
            d=midchord_ahead_m,
            N=int(n_inflow),
            alpha=float(root_aoa_rad),
            theta=zero_lift_line_rad,
            cla=lift_slope_per_rad,
            gust=gust,
            ahead=strip_ahead_m,
            cd0=drag_cd0,
            cd2=drag_cd2_per_rad2,
        )

    # ----------------------------------------------------------------------------------------
    def build(self) -> Model:
        ne = self.n_elements
        if ne == 0:
            raise ValueError("the beam has no elements")
        ns = 4 * ne
        nport = len(self.ports)
        for p in self.ports:
            if p.B.shape != (ns,):
                raise ValueError(f"port {p.name!r}: coupling vector has {p.B.shape} entries, expected {ns}")
        for node, _ in self.pm:
            if not 0 <= node < 3 * ne:
                raise ValueError(f"point mass at internal node {node}: outside 0..{3 * ne - 1}")
        G = np.zeros((nport, nport))
        for p, q, g in self.G_entries:
            G[p, q] += g
        port_rl = -np.ones(nport, dtype=np.int64)
        for k, (p, _, _) in enumerate(self.rl):
            if port_rl[p] >= 0:
                raise ValueError(f"port {self.ports[p].name!r} has two R-L branches")
            port_rl[p] = k
        if self.aero is not None and self.aero["gust"] is not None and "gust_index" not in self.aero:
            self.aero["gust_index"] = self.signal(self.aero["gust"])
        kind, par, tt, tv = pack_signals(self.signals)
        i64 = lambda xs: np.asarray(xs, dtype=np.int64).reshape(-1)  # noqa: E731
        pl = self.point
        dl = self.dist
        beam = BeamParams(
            lengths=np.asarray(self.lengths, float),
            joints=np.asarray(self.joints, float),
            h_root=self.h_root.copy(),
            stiffness=np.asarray(self.K, float),
            damping=np.asarray(self.C, float),
            eps0=np.concatenate(self.eps0),
            mass_sec=np.asarray(self.Ms, float),
            mass_damping=np.asarray(self.alpha, float),
            pm_node=i64([p[0] for p in self.pm]),
            pm_mass=np.asarray([p[1] for p in self.pm], float).reshape(-1, 4, 4),
        )
        loads = LoadParams(
            gravity=self.gravity.copy(),
            base_dir=self.base_dir.copy(),
            base_sig=int(self.base_sig),
            pl_node=i64([p[0] for p in pl]),
            pl_vec=np.asarray([p[1] for p in pl], float).reshape(-1, 6),
            pl_follower=i64([p[2] for p in pl]),
            pl_sig=i64([p[3] for p in pl]),
            dl_elem=i64([d[0] for d in dl]),
            dl_vec=np.asarray([d[1] for d in dl], float).reshape(-1, 6),
            dl_follower=i64([d[2] for d in dl]),
            dl_sig=i64([d[3] for d in dl]),
        )
        circuit = CircuitParams(
            port_B=np.asarray([p.B for p in self.ports], float).reshape(nport, ns),
            port_Cp=np.asarray([p.Cp_F for p in self.ports], float),
            port_G=G,
            port_kind=i64([p.kind for p in self.ports]),
            port_sig=i64([p.signal for p in self.ports]),
            port_rl=port_rl,
            port_fb_gain=np.asarray([p.feedback_gain_ohm for p in self.ports], float),
            port_fb_vmax=np.asarray([p.feedback_saturation_V for p in self.ports], float),
            rl_R=np.asarray([r[1] for r in self.rl], float),
            rl_L=np.asarray([r[2] for r in self.rl], float),
            rl_port=i64([r[0] for r in self.rl]),
            el_kind=i64([]),
            el_a=i64([]),
            el_b=i64([]),
            el_ref=i64([]),
            el_par=np.zeros((0, 4)),
            node_v0=np.zeros(0),
            sw_state=np.zeros(0),
        )
        circuit = circuit._replace(**_network_arrays(self.networks))
        n_node = sum(len(nw[1]) for nw in self.networks)
        n_ind = int(np.count_nonzero(circuit.el_kind == net.EL_INDUCTOR))
        aero = _aero_params(self.aero, ne)
        layout = StateLayout.build(ne, nport, len(self.rl), aero.strip_b.shape[0], aero.infl_b.shape[0], n_node, n_ind)
        sa = SystemArrays(layout, beam, loads, SignalTable(kind, par, tt, tv), circuit, aero)
        L = np.asarray(self.lengths)
        starts = np.concatenate([[0.0], np.cumsum(L)[:-1]])
        node_s = (starts[:, None] + L[:, None] * np.array([0.0, 0.5, 1.0])[None, :]).reshape(-1)
        meta = dict(self.meta)
        if self.networks:
            meta["networks"] = network_descriptions(self.networks)
        return Model(
            sa, node_s, np.repeat(np.arange(ne), 3), list(self.ports), list(self.rl), ne, list(self.signals), meta
        )


_PAR_NAMES = {
    "resistor": ("resistance_ohm",),
    "capacitor": ("capacitance_F", "initial_voltage_V"),
    "inductor": ("inductance_H",),
    "diode": ("forward_voltage_V", "on_resistance_ohm", "off_conductance_S", "smoothing_V"),
    "constant_power_load": ("power_W", "cutoff_V", "smoothing_V"),
    "harvester": (),
    "current_source": (),
    "switch": ("on_resistance_ohm", "off_conductance_S"),
}
#: per kind and parameter: (lower bound, bound included)
_PAR_BOUNDS = {
    "resistance_ohm": (0.0, False),
    "capacitance_F": (0.0, False),
    "initial_voltage_V": (-np.inf, True),
    "inductance_H": (0.0, False),
    "forward_voltage_V": (0.0, True),
    "on_resistance_ohm": (0.0, False),
    "off_conductance_S": (0.0, True),
    "smoothing_V": (0.0, False),
    "power_W": (0.0, True),
    "cutoff_V": (0.0, False),
}


def _check_element_par(name, el) -> None:
    names = _PAR_NAMES[el.kind]
    if len(el.par) != len(names):
        raise net.NetworkError(
            f"network {name!r}, element {el.name!r}: a {el.kind} takes {len(names)} parameters "
            f"{names}, got {len(el.par)}"
        )
    for nm, val in zip(names, el.par):
        lo, incl = _PAR_BOUNDS[nm]
        ok = np.isfinite(val) and (val >= lo if incl else val > lo)
        if not ok:
            rel = ">=" if incl else ">"
            raise net.NetworkError(
                f"network {name!r}, element {el.name!r}: {nm} must be finite and {rel} {lo:g}, got {val!r}"
            )
    if el.kind == "diode" and not el.par[0] >= el.par[3]:
        raise net.NetworkError(
            f"network {name!r}, element {el.name!r}: forward_voltage_V ({el.par[0]:g}) must be at "
            f"least smoothing_V ({el.par[3]:g}): the rounded corner would conduct at 0 V"
        )
    if el.kind == "constant_power_load" and not el.par[2] < el.par[1]:
        raise net.NetworkError(
            f"network {name!r}, element {el.name!r}: smoothing_V ({el.par[2]:g}) must be below cutoff_V ({el.par[1]:g})"
        )
    if el.kind == "switch" and not el.par[1] > 0:
        raise net.NetworkError(
            f"network {name!r}, element {el.name!r}: off_conductance_S must be > 0 (an open switch "
            f"leaks, which keeps the nodes behind it on a DC path to ground), got {el.par[1]!r}"
        )
    if el.kind != "switch" and (el.control is not None or el.opens_on is not None):
        raise net.NetworkError(f"network {name!r}, element {el.name!r}: only a switch takes a control")
    if el.kind == "current_source" and el.signal is None:
        raise net.NetworkError(f"network {name!r}, element {el.name!r}: a current source needs its current signal")


def _network_arrays(networks) -> dict:
    """The networks' fields of :class:`CircuitParams` (nodes numbered network after network)."""
    kind, ea, eb, ref, par = [], [], [], [], []
    v0 = []
    n_ind = 0
    off = 0
    k0 = 0
    for _, nodes, elements, graph, e0, sig in networks:
        names = {el.name: k0 + i for i, el in enumerate(elements)}
        k0 += len(elements)
        for el, (_, k, a, b), s in zip(elements, graph, sig):
            kind.append(k)
            ea.append(a + off if a >= 0 else -1)
            eb.append(b + off if b >= 0 else -1)
            row = np.zeros(4)
            row[: len(el.par)] = el.par
            if k == net.EL_SWITCH:
                row[2] = names[el.opens_on] if el.opens_on is not None else -1
            par.append(row)
            if k == net.EL_SWITCH:
                ref.append(names[el.control])
            elif k == net.EL_INDUCTOR:
                ref.append(n_ind)
                n_ind += 1
            elif k == net.EL_PORT:
                ref.append(el.port)
            elif k == net.EL_CURRENT:
                ref.append(s)
            else:
                ref.append(-1)
        v0.extend(e0)
        off += len(nodes)
    i64 = lambda xs: np.asarray(xs, dtype=np.int64).reshape(-1)  # noqa: E731
    return dict(
        el_kind=i64(kind),
        el_a=i64(ea),
        el_b=i64(eb),
        el_ref=i64(ref),
        el_par=np.asarray(par, float).reshape(-1, 4),
        node_v0=np.asarray(v0, float),
        sw_state=np.zeros(len(kind)),
    )


def network_descriptions(networks) -> list[dict]:
    """Names of the networks' nodes and elements with their global indices (for results):
    ``[{name, nodes: [(node, index)], elements: [(element, kind, index, a, b)]}]``."""
    out = []
    off = 0
    k = 0
    for name, nodes, elements, _, _, _ in networks:
        out.append(
            {
                "name": name,
                "nodes": [(n, off + i) for i, n in enumerate(nodes)],
                "elements": [(el.name, el.kind, k + j, el.nodes[0], el.nodes[1]) for j, el in enumerate(elements)],
            }
        )
        off += len(nodes)
        k += len(elements)
    return out


def _per_element(val, ne, name):
    arr = np.broadcast_to(np.asarray(val, float), (ne,)).astype(float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def _aero_params(a: dict | None, ne: int) -> AeroParams:
    """The strips' parameters from the builder's aerodynamic settings (None: no aerodynamics)."""
    if a is None:
        return no_aerodynamics()
    m = inflow_matrices(a["N"])
    b = _per_element(a["b"], ne, "semichord")
    if np.any(b <= 0):
        raise ValueError("semichord must be positive")
    ahead = np.zeros(ne) if a["ahead"] is None else _per_element(a["ahead"], ne, "strip distance behind the first")
    if np.any(ahead < 0):
        raise ValueError("strip distances behind the most forward strip must be >= 0")
    cd0 = _per_element(a.get("cd0", 0.0), ne, "profile drag cd0")
    cd2 = _per_element(a.get("cd2", 0.0), ne, "profile drag cd2")
    if np.any(cd0 < 0) or np.any(cd2 < 0):
        raise ValueError("profile drag coefficients cd0 and cd2 must be >= 0")
    return AeroParams(
        rho=a["rho"],
        U=a["U"],
        alpha=a["alpha"],
        infl_A=np.array(m.A),
        infl_b=np.array(m.b),
        infl_c=np.array(m.c),
        strip_b=b,
        strip_d=_per_element(a["d"], ne, "midchord offset"),
        strip_theta=_per_element(a["theta"], ne, "zero-lift line angle"),
        strip_k=_per_element(a["cla"], ne, "lift slope") / (2 * np.pi),
        strip_ahead=ahead,
        strip_cd0=cd0,
        strip_cd2=cd2,
        gust_sig=int(a.get("gust_index", -1)),
        gust_on=int(a["gust"] is not None),
    )
