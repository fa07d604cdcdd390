"""Per-domain parameter structures of a discretized model, and their composition.

Each physics domain reads its own small structure: the beam (:class:`BeamParams`), the external
loads (:class:`LoadParams`) and the time signals that scale them (:class:`SignalTable`), the
piezoelectric ports and their circuits (:class:`CircuitParams`), the aerodynamic strips and the
gust (:class:`AeroParams`). :class:`SystemArrays` composes them with the state layout
(:class:`~piezowing.model.layout.StateLayout`). All are NamedTuples of float64 / int64 arrays and
scalars (SI units), which Numba compiles as structures; the builder
(:mod:`piezowing.model.builder`) is the one place that makes them.

A parameter that an analysis varies (flight speed, air density) is changed through
:func:`with_flight_condition`, which keeps everything that depends on it consistent.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .layout import StateLayout


class BeamParams(NamedTuple):
    """The strain-based beam: ``ne`` elements, 3 nodes each (see :mod:`piezowing.beam.kinematics`)."""

    lengths: np.ndarray  # (ne,) element lengths, m
    joints: np.ndarray  # (ne, 4, 4) fixed joint rotations blockdiag(1, Q_e) at each element's start
    h_root: np.ndarray  # (4, 3) root position and frame, resolved in the body frame B
    stiffness: np.ndarray  # (ne, 4, 4) sectional stiffness K per unit length (N m^2, N ...)
    damping: np.ndarray  # (ne, 4, 4) sectional damping C per unit length (K times seconds)
    eps0: np.ndarray  # (4 ne,) initial (stress-free) strains
    mass_sec: np.ndarray  # (ne, 4, 4) sectional mass matrix per unit length, kg/m ...
    mass_damping: np.ndarray  # (ne,) mass-proportional damping alpha (1/s): force alpha M hdot
    pm_node: np.ndarray  # (npm,) int internal node of each point mass (:func:`piezowing.beam.mass.point_mass_matrix`)
    pm_mass: np.ndarray  # (npm, 4, 4) its pseudo-inertia int [1, x]^T [1, x] dm in the node's frame (kg, kg m, kg m^2)


class SignalTable(NamedTuple):
    """Time signals packed for the kernels (:func:`piezowing.loads.signals.signal`)."""

    kind: np.ndarray  # (nsig,) int: SIG_CONST, SIG_SINE or SIG_TABLE
    par: np.ndarray  # (nsig, 4) parameters (tables: start and end index into t / v)
    t: np.ndarray  # concatenated table times, s
    v: np.ndarray  # concatenated table values


class LoadParams(NamedTuple):
    """External loads: gravity, base acceleration, point and distributed loads."""

    gravity: np.ndarray  # (3,) m/s^2 in B
    base_dir: np.ndarray  # (3,) base acceleration direction (m/s^2 per unit signal)
    base_sig: int  # signal of the base acceleration (-1: constant 1)
    pl_node: np.ndarray  # (npl,) int internal node index
    pl_vec: np.ndarray  # (npl, 6) force (N), moment (N m)
    pl_follower: np.ndarray  # (npl,) int 0/1: components in the local frame
    pl_sig: np.ndarray  # (npl,) int signal index (-1: constant 1)
    dl_elem: np.ndarray  # (ndl,) int element index
    dl_vec: np.ndarray  # (ndl, 6) force (N/m), moment (N m/m)
    dl_follower: np.ndarray  # (ndl,) int 0/1
    dl_sig: np.ndarray  # (ndl,) int


class CircuitParams(NamedTuple):
    """Piezoelectric ports and the circuits across them (:mod:`piezowing.piezo.circuits`)."""

    port_B: np.ndarray  # (np, 4 ne) coupling vectors, C per unit strain
    port_Cp: np.ndarray  # (np,) capacitance, F
    port_G: np.ndarray  # (np, np) conductance of the resistive network, S
    port_kind: np.ndarray  # (np,) int PORT_NETWORK or PORT_PRESCRIBED
    port_sig: np.ndarray  # (np,) int prescribed-voltage signal
    port_rl: np.ndarray  # (np,) int index of the port's R-L branch, or -1
    # rate feedback on a prescribed port (:func:`piezowing.piezo.circuits.feedback_voltage`)
    port_fb_gain: np.ndarray  # (np,) gain, Ohm: volts per ampere of the port's current B_p . epsdot (0: none)
    port_fb_vmax: np.ndarray  # (np,) saturation, V (inf: none)
    rl_R: np.ndarray  # (nrl,) resistance, Ohm
    rl_L: np.ndarray  # (nrl,) inductance, H
    rl_port: np.ndarray  # (nrl,) int port of each branch
    # circuit networks (:mod:`piezowing.piezo.network`): every network's elements in one list,
    # node indices into the layout's node block (-1: ground)
    el_kind: np.ndarray  # (nel,) int EL_RESISTOR, EL_CAPACITOR, ... (piezowing.piezo.network)
    el_a: np.ndarray  # (nel,) int first node (anode, + terminal; current counted from a to b)
    el_b: np.ndarray  # (nel,) int second node
    el_ref: np.ndarray  # (nel,) int inductor: its current's index in the ind block; port: the port; source: signal
    el_par: np.ndarray  # (nel, 4) parameters (piezowing.piezo.network: the meaning per kind), SI
    node_v0: np.ndarray  # (n_node,) initial node voltages, V (from the capacitors' initial voltages)
    # the switches' initial states (piezowing.piezo.network, "Switch"), a run's start: no run
    # changes them (the step loop evaluates with its own states, MarchState.sw; a new field here
    # joins the list in piezowing.solvers.genalpha.with_switch_states)
    sw_state: np.ndarray  # (nel,) 1.0 closed, 0.0 open (switches; unused for other elements)


class AeroParams(NamedTuple):
    """Strip aerodynamics with Peters inflow, and the gust (:mod:`piezowing.aero.strips`).

    No aerodynamics: empty strip arrays. Strip ``e`` sits at the mid node of element ``e``.
    """

    rho: float  # air density, kg/m^3
    U: float  # freestream speed, m/s (the air moves along -B_y)
    alpha: float  # root angle of attack of the freestream, rad
    infl_A: np.ndarray  # (N, N) Peters inflow matrices
    infl_b: np.ndarray  # (N,)
    infl_c: np.ndarray  # (N,)
    strip_b: np.ndarray  # (n_strip,) semichord, m
    strip_d: np.ndarray  # (n_strip,) midchord ahead of the reference axis, m
    strip_theta: np.ndarray  # (n_strip,) zero-lift line angle above w_y, rad
    strip_k: np.ndarray  # (n_strip,) lift-slope ratio cl_alpha / (2 pi)
    strip_ahead: np.ndarray  # (n_strip,) distance behind the most forward strip, m (gust arrival delay * U)
    strip_cd0: np.ndarray  # (n_strip,) profile drag coefficient at zero lift, cd = cd0 + cd2 alpha_eff^2
    strip_cd2: np.ndarray  # (n_strip,) quadratic term of the profile drag polar, 1/rad^2
    gust_sig: int  # signal index of the vertical gust velocity (m/s), -1 none
    gust_on: int  # 1 with a gust


class SystemArrays(NamedTuple):
    """A discretized model as the kernels see it: the state layout and each domain's parameters."""

    layout: StateLayout
    beam: BeamParams
    loads: LoadParams
    signals: SignalTable
    circuit: CircuitParams
    aero: AeroParams


def no_aerodynamics() -> AeroParams:
    """The parameters of a model without aerodynamics."""
    z = np.zeros(0)
    return AeroParams(
        0.0,
        0.0,
        0.0,
        np.zeros((0, 0)),
        z,
        z.copy(),
        z.copy(),
        z.copy(),
        z.copy(),
        z.copy(),
        z.copy(),
        z.copy(),
        z.copy(),
        -1,
        0,
    )


def with_flight_condition(
    sa: SystemArrays, speed_m_s: float | None = None, density_kg_m3: float | None = None
) -> SystemArrays:
    """The model flown at another speed and/or air density (everything else unchanged).

    The gust's arrival delay at each strip follows from the speed in the kernel (distance
    ``strip_ahead`` over ``U``), so nothing derived goes stale.
    """
    if sa.aero.strip_b.shape[0] == 0:
        raise ValueError("with_flight_condition: the model has no aerodynamics")
    aero = sa.aero
    if speed_m_s is not None:
        if not (speed_m_s >= 0 and math.isfinite(speed_m_s)):
            raise ValueError(f"speed_m_s must be a non-negative finite speed, got {speed_m_s!r}")
        aero = aero._replace(U=float(speed_m_s))
    if density_kg_m3 is not None:
        if not (density_kg_m3 > 0 and math.isfinite(density_kg_m3)):
            raise ValueError(f"density_kg_m3 must be positive and finite, got {density_kg_m3!r}")
        aero = aero._replace(rho=float(density_kg_m3))
    return sa._replace(aero=aero)


def with_base_acceleration(sa: SystemArrays, direction=(0.0, 0.0, 0.0)) -> SystemArrays:
    """The model with gravity off and a constant unit base acceleration along ``direction``
    (m/s^2; zeros: no base motion), the rest of the loads unchanged (linear load studies)."""
    d = np.asarray(direction, float)
    if d.shape != (3,) or not np.all(np.isfinite(d)):
        raise ValueError(f"direction must be 3 finite numbers, got {direction!r}")
    return sa._replace(loads=sa.loads._replace(gravity=np.zeros(3), base_dir=d.copy(), base_sig=-1))


def without_distributed_loads(sa: SystemArrays) -> SystemArrays:
    """The model with its distributed loads removed (point loads, gravity and the rest kept)."""
    ld = sa.loads
    return sa._replace(
        loads=ld._replace(
            dl_elem=ld.dl_elem[:0].copy(),
            dl_vec=ld.dl_vec[:0].copy(),
            dl_follower=ld.dl_follower[:0].copy(),
            dl_sig=ld.dl_sig[:0].copy(),
        )
    )


def without_aerodynamics(sa: SystemArrays) -> SystemArrays:
    """The model in vacuo: no aerodynamic strips and no inflow states (the inflow block, last in
    the layout, is dropped; every other block keeps its offsets)."""
    lay = sa.layout
    return sa._replace(
        aero=no_aerodynamics(),
        layout=StateLayout.build(lay.n_elements, lay.n_port, lay.n_rl, 0, 0, lay.n_node, lay.n_ind),
    )
