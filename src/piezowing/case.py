"""Case files: validated, documented inputs (YAML), SI units in every field name.

A case describes *what* to simulate: the beam (segments of uniform elements), loads, piezoelectric
harvesters and the circuits they drive, and one analysis (static, modal, dynamic, frequency response or flutter). Every model
forbids unknown keys, so a typo is an error naming the field, never a silently ignored input.
"""

from __future__ import annotations

import difflib
import json
import math
import re
import types
from pathlib import Path
from typing import Annotated, ClassVar, Literal, Union, get_args, get_origin

import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from .solvers.settings import NewtonSettings

#: A finite float: NaN and +-inf are rejected where the field is read.
Finite = Annotated[float, Field(allow_inf_nan=False)]
Vec3 = tuple[Finite, Finite, Finite]


def _unit_direction(v):
    n = math.sqrt(sum(x * x for x in v))
    if not n > 0:
        raise ValueError("direction must be a non-zero vector")
    return tuple(x / n for x in v)


#: a direction: any non-zero vector, normalized on input
Direction = Annotated[Vec3, AfterValidator(_unit_direction)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


def _finite(v, name="value"):
    if isinstance(v, (int, float)) and not math.isfinite(v):
        raise ValueError(f"{name} must be finite")
    return v


# --------------------------------------------------------------------------------------------
# time functions
# --------------------------------------------------------------------------------------------
class ConstantTime(_Strict):
    """u(t) = value."""

    kind: Literal["constant"] = "constant"
    value: float = Field(1.0, description="constant value (units of the quantity it scales)", allow_inf_nan=False)


class SineTime(_Strict):
    """u(t) = offset + amplitude sin(2 pi frequency_Hz t + phase_rad)."""

    kind: Literal["sine"] = "sine"
    amplitude: float = Field(1.0, allow_inf_nan=False, description="amplitude")
    frequency_Hz: float = Field(..., ge=0.0, allow_inf_nan=False, description="frequency (Hz)")
    phase_rad: float = Field(0.0, allow_inf_nan=False, description="phase (rad)")
    offset: float = Field(0.0, allow_inf_nan=False, description="constant offset")


class TableTime(_Strict):
    """Piecewise-linear u(t) through the points (t_s, value); held constant outside."""

    kind: Literal["table"] = "table"
    t_s: list[float] = Field(..., min_length=2, description="strictly increasing times (s)")
    value: list[float] = Field(..., min_length=2, description="values at t_s")

    @model_validator(mode="after")
    def _check(self):
        if len(self.t_s) != len(self.value):
            raise ValueError(f"value: has {len(self.value)} entries but t_s has {len(self.t_s)}")
        if any(b <= a for a, b in zip(self.t_s, self.t_s[1:])):
            raise ValueError("t_s: must be strictly increasing")
        if not all(math.isfinite(x) for x in self.t_s + self.value):
            raise ValueError("t_s, value: table entries must be finite")
        return self


TimeFunction = Annotated[Union[ConstantTime, SineTime, TableTime], Field(discriminator="kind")]


# --------------------------------------------------------------------------------------------
# beam
# --------------------------------------------------------------------------------------------
class Stiffness(_Strict):
    """Sectional stiffness (seed Table 2 order: extension, torsion, flat bending, chordwise)."""

    K11_N: float = Field(..., gt=0, allow_inf_nan=False, description="extensional stiffness EA (N)")
    K22_Nm2: float = Field(..., gt=0, allow_inf_nan=False, description="torsional stiffness GJ (N m^2)")
    K33_Nm2: float = Field(..., gt=0, allow_inf_nan=False, description="out-of-plane (flat) bending stiffness (N m^2)")
    K44_Nm2: float = Field(..., gt=0, allow_inf_nan=False, description="in-plane (chordwise) bending stiffness (N m^2)")
    couplings: dict[str, float] = Field(
        default_factory=dict,
        description="off-diagonal entries by name, e.g. {K23: 10.0} (units N m^2 for curvature pairs, N m for K1j)",
    )

    @field_validator("couplings")
    @classmethod
    def _names(cls, v):
        for k, val in v.items():
            if (
                len(k) != 3
                or k[0] != "K"
                or not k[1:].isdigit()
                or k[1] == k[2]
                or not ("1" <= k[1] <= "4")
                or not ("1" <= k[2] <= "4")
            ):
                raise ValueError(f"coupling name {k!r} must be 'Kij' with i != j in 1..4")
            _finite(val, k)
        return v

    def matrix(self):
        import numpy as np

        K = np.diag([self.K11_N, self.K22_Nm2, self.K33_Nm2, self.K44_Nm2]).astype(float)
        for k, val in self.couplings.items():
            i, j = int(k[1]) - 1, int(k[2]) - 1
            K[i, j] = K[j, i] = val
        if np.min(np.linalg.eigvalsh(K)) <= 0:
            raise ValueError("stiffness matrix with couplings is not positive definite")
        return K


class Inertia(_Strict):
    """Sectional mass properties per unit length, about the beam reference axis.

    Section axes: x along the beam, y chordwise (towards the leading edge, w_y), z out of the
    plane (w_z). Per unit length: Iyy = int z^2 dm (flat bending), Izz = int y^2 dm (chordwise
    bending), Ixx = int (y^2 + z^2) dm = Iyy + Izz (torsion), all about the reference axis, not
    about the centre of mass. A thin slice has Ixx = Iyy + Izz exactly (int x^2 dm = 0); a
    relative round-off of up to 1e-9 either side is accepted. Example: an aluminium strip
    30 mm x 2 mm (2700 kg/m^3) about its centroid has m = 0.162 kg/m, Iyy = m t^2/12 =
    5.4e-8 kg m, Izz = m b^2/12 = 1.215e-5 kg m, Ixx = 1.2204e-5 kg m.
    """

    mass_per_length_kg_m: float = Field(..., gt=0, allow_inf_nan=False, description="mass per unit length (kg/m)")
    cg_offset_y_m: float = Field(
        0.0, allow_inf_nan=False, description="centre of mass ahead of the reference axis, along w_y (m)"
    )
    cg_offset_z_m: float = Field(
        0.0, allow_inf_nan=False, description="centre of mass above the reference axis, along w_z (m)"
    )
    Ixx_kg_m: float = Field(
        ...,
        ge=0,
        allow_inf_nan=False,
        description="torsional mass moment of inertia per length about the reference axis, "
        "int (y^2 + z^2) dm = Iyy + Izz for a thin slice (kg m)",
    )
    Iyy_kg_m: float = Field(
        ...,
        ge=0,
        allow_inf_nan=False,
        description="flat-bending mass moment of inertia per length, int z^2 dm about the reference axis (kg m)",
    )
    Izz_kg_m: float = Field(
        ...,
        ge=0,
        allow_inf_nan=False,
        description="chordwise-bending mass moment of inertia per length, int y^2 dm about the reference axis (kg m)",
    )

    #: relative tolerance of the triangle inequality (a flat plate sits on its edge, Ixx = Iyy + Izz)
    TRIANGLE_RTOL: ClassVar[float] = 1e-9

    @model_validator(mode="after")
    def _triangle(self):
        a, b, c = self.Ixx_kg_m, self.Iyy_kg_m, self.Izz_kg_m
        tol = self.TRIANGLE_RTOL * max(a, b, c, 1e-300)
        for big, x, y, nb, nx, ny in (
            (a, b, c, "Ixx_kg_m", "Iyy_kg_m", "Izz_kg_m"),
            (b, a, c, "Iyy_kg_m", "Ixx_kg_m", "Izz_kg_m"),
            (c, a, b, "Izz_kg_m", "Ixx_kg_m", "Iyy_kg_m"),
        ):
            excess = big - (x + y)
            if excess > tol:
                raise ValueError(
                    f"{nb} = {big:.10g} exceeds {nx} + {ny} = {x + y:.10g} by {excess:.3g} kg m "
                    f"({excess / max(a, b, c):.3g} relative; tolerance {self.TRIANGLE_RTOL:g}): an inertia tensor "
                    f"needs {nb} <= {nx} + {ny} (Ixx = Iyy + Izz for a thin section)"
                )
        return self


# --------------------------------------------------------------------------------------------
# sections from materials and a layup (beam/layup.py, materials.py)
# --------------------------------------------------------------------------------------------
class _MaterialFields(_Strict):
    """Mechanical constants of a layer: a library material and/or explicit values (which win)."""

    material: str | None = Field(
        None,
        description="name of a library material (piezowing.materials: aluminium-6061-T6, steel, brass, "
        "PZT-5A, PZT-5H, PVDF, MFC-P2); explicit fields below override its values",
    )
    E_Pa: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="Young's modulus along the beam (Pa); for a piezo layer the short-circuit 1/s11E",
    )
    G_Pa: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="shear modulus (Pa), for the torsional stiffness; or give poisson_ratio",
    )
    poisson_ratio: float | None = Field(None, gt=-1, lt=0.5, description="Poisson ratio: G = E / (2 (1 + nu))")
    density_kg_m3: float | None = Field(None, gt=0, allow_inf_nan=False, description="density (kg/m^3)")

    def library_material(self):
        """The :class:`piezowing.materials.Material` named by ``material`` (None when not named)."""
        if self.material is None:
            return None
        from .materials import material

        return material(self.material)

    @model_validator(mode="after")
    def _material(self):
        if self.G_Pa is not None and self.poisson_ratio is not None:
            raise ValueError("give G_Pa or poisson_ratio, not both")
        try:
            self.library_material()
        except KeyError as err:
            raise ValueError(f"material: {err.args[0]}") from None
        return self

    def mechanics(self) -> tuple[float | None, float | None, float | None]:
        """(E_Pa, G_Pa, density_kg_m3) from the explicit fields and the material (None where unknown)."""
        mat = self.library_material()
        E = self.E_Pa if self.E_Pa is not None else (mat.E_Pa if mat else None)
        if self.G_Pa is not None:
            G = self.G_Pa
        elif E is not None and self.poisson_ratio is not None:
            G = E / (2.0 * (1.0 + self.poisson_ratio))
        elif mat is not None and self.E_Pa is None:
            G = mat.G_Pa
        elif mat is not None:
            G = E / (2.0 * (1.0 + mat.poisson_ratio))
        else:
            G = None
        rho = self.density_kg_m3 if self.density_kg_m3 is not None else (mat.density_kg_m3 if mat else None)
        return E, G, rho

    def missing_mechanics(self) -> list[str]:
        """Names of the mechanical fields that are neither given nor known from a material."""
        E, G, rho = self.mechanics()
        return [n for n, v in (("E_Pa", E), ("G_Pa or poisson_ratio", G), ("density_kg_m3", rho)) if v is None]

    def has_mechanics(self) -> bool:
        return not self.missing_mechanics()


class LayupLayer(_MaterialFields):
    """One layer of a layup section, centred on the reference axis in y (chordwise)."""

    thickness_m: float = Field(..., gt=0, allow_inf_nan=False, description="layer thickness t (m), along w_z")
    width_m: float = Field(..., gt=0, allow_inf_nan=False, description="layer width b (m), along w_y, centred")

    @model_validator(mode="after")
    def _complete(self):
        missing = self.missing_mechanics()
        if missing:
            raise ValueError(f"layer mechanics unknown: give {', '.join(missing)} or a material")
        return self


class Layup(_Strict):
    """A section described by its layers (beam/layup.py, docs/theory.md "Sections from a layup").

    The beam reference axis of a layup section is its composite neutral axis (modulus-weighted
    centroid in z), so extension and flat bending decouple; EA, GJ (thin strip, b >> t), EI_flat,
    EI_chord, the mass, the centre of mass offset and Ixx, Iyy, Izz are computed about it.
    Piezoelectric layers of harvesters on the segment are stacked on top of (or below) these
    layers (``PiezoLayer.stack``).
    """

    layers: list[LayupLayer] = Field(..., min_length=1, max_length=100, description="the layers, bottom to top")
    z_bottom_m: float = Field(
        0.0,
        allow_inf_nan=False,
        description="height of the stack's bottom face in the drawing frame (m); it only "
        "shifts reported heights: the reference axis is the neutral axis",
    )

    def beam_layers(self):
        """The layers as :class:`piezowing.beam.layup.Layer` objects, bottom to top."""
        from .beam.layup import Layer

        return [Layer(*l.mechanics(), l.thickness_m, l.width_m) for l in self.layers]

    def section(self):
        """The :class:`piezowing.beam.layup.Section` of the layers alone, about their neutral axis."""
        from .beam.layup import composite_section

        return composite_section(self.beam_layers(), self.z_bottom_m)


class Segment(_Strict):
    """A straight run of equal elements with uniform properties."""

    length_m: float = Field(..., gt=0, allow_inf_nan=False, description="segment length along the reference line (m)")
    n_elements: int = Field(..., ge=1, le=2000, description="number of equal elements")
    stiffness: Stiffness | None = Field(None, description="sectional stiffness; with inertia, or give layup instead")
    inertia: Inertia | None = Field(
        None, description="sectional mass properties; with stiffness, or give layup instead"
    )
    layup: Layup | None = Field(
        None,
        description="the section as layers of materials (stiffness and inertia computed about the composite "
        "neutral axis); instead of stiffness and inertia",
    )
    damping_s: float = Field(
        0.0, ge=0, allow_inf_nan=False, description="stiffness-proportional damping coefficient mu (C = mu K), s"
    )
    mass_damping_1_s: float = Field(
        0.0, ge=0, allow_inf_nan=False, description="mass-proportional damping alpha (force alpha * M * velocity), 1/s"
    )
    initial_strain: tuple[Finite, Finite, Finite, Finite] = Field(
        (0.0, 0.0, 0.0, 0.0),
        description="unstressed strain (eps_x, kappa_x 1/m, kappa_y 1/m, kappa_z 1/m): pre-twist, pre-curvature",
    )
    sweep_deg: float = Field(
        0.0, ge=-89, le=89, description="sweep (aft positive) of the joint at the segment start (deg)"
    )
    dihedral_deg: float = Field(0.0, ge=-89, le=89, description="dihedral (up positive) at the segment start (deg)")
    twist_deg: float = Field(
        0.0, ge=-180, le=180, description="fixed twist about the beam axis at the segment start (deg)"
    )

    @model_validator(mode="after")
    def _section(self):
        if self.layup is not None:
            given = [n for n in ("stiffness", "inertia") if getattr(self, n) is not None]
            if given:
                raise ValueError(f"give layup or stiffness and inertia, not both (also given: {', '.join(given)})")
        else:
            missing = [n for n in ("stiffness", "inertia") if getattr(self, n) is None]
            if missing:
                raise ValueError(f"missing {' and '.join(missing)}: give stiffness and inertia, or a layup")
        return self


class RayleighRatios(_Strict):
    """Damping given as modal damping ratios, converted to Rayleigh damping of the whole beam.

    ``C = alpha M + mu K`` damps a mode of circular frequency omega by
    ``zeta(omega) = alpha / (2 omega) + mu omega / 2``; the two coefficients are solved from the
    ratios at two frequencies: the in-vacuo short-circuit modes ``modes`` (1-based, about the
    undeformed state, computed at build time) or ``frequencies_hz`` given directly. One ratio at
    one frequency gives stiffness-proportional damping only (alpha = 0, mu = 2 zeta / omega:
    higher modes are damped more, in proportion to their frequency).
    """

    kind: Literal["rayleigh_ratios"] = "rayleigh_ratios"
    modes: list[int] | None = Field(
        None,
        min_length=1,
        max_length=2,
        description="1-based numbers of the in-vacuo short-circuit modes (undeformed state) the ratios apply to",
    )
    frequencies_hz: list[Finite] | None = Field(
        None, min_length=1, max_length=2, description="frequencies (Hz) the ratios apply to, instead of modes"
    )
    ratios: list[Finite] = Field(
        ..., min_length=1, max_length=2, description="damping ratios zeta (fraction of critical, e.g. 0.01 for 1 %)"
    )

    @model_validator(mode="after")
    def _check(self):
        if (self.modes is None) == (self.frequencies_hz is None):
            raise ValueError("modes, frequencies_hz: give exactly one of modes and frequencies_hz")
        where = "modes" if self.modes is not None else "frequencies_hz"
        at = self.modes if self.modes is not None else self.frequencies_hz
        if len(at) != len(self.ratios):
            raise ValueError(f"ratios: {len(self.ratios)} ratios for {len(at)} {where}; give one ratio per entry")
        if self.modes is not None and any(m < 1 for m in self.modes):
            raise ValueError(f"modes: mode numbers start at 1, got {self.modes}")
        if self.frequencies_hz is not None and any(not f > 0 for f in self.frequencies_hz):
            raise ValueError(f"frequencies_hz: must be > 0, got {self.frequencies_hz}")
        if len(at) == 2 and not at[0] < at[1]:
            raise ValueError(f"{where}: the two entries must be increasing, got {list(at)}")
        if any(not 0 <= z < 1 for z in self.ratios):
            raise ValueError(f"ratios: each damping ratio must lie in [0, 1), got {self.ratios}")
        return self


class BodyInertia(_Strict):
    """Inertia tensor of an attached body about its own centre of mass, in the node's frame
    (x along the beam, y along w_y towards the leading edge, z along w_z). Off-diagonal entries
    are the tensor's: ``Ixy = -int x y dm``. Example: a solid steel cube of side 10 mm (7.85 g)
    has Ixx = Iyy = Izz = m a^2 / 6 = 1.308e-7 kg m^2."""

    Ixx_kg_m2: float = Field(
        0.0, ge=0, allow_inf_nan=False, description="moment of inertia about x, int (y^2 + z^2) dm (kg m^2)"
    )
    Iyy_kg_m2: float = Field(
        0.0, ge=0, allow_inf_nan=False, description="moment of inertia about y, int (x^2 + z^2) dm (kg m^2)"
    )
    Izz_kg_m2: float = Field(
        0.0, ge=0, allow_inf_nan=False, description="moment of inertia about z, int (x^2 + y^2) dm (kg m^2)"
    )
    Ixy_kg_m2: float = Field(0.0, allow_inf_nan=False, description="tensor entry -int x y dm (kg m^2)")
    Ixz_kg_m2: float = Field(0.0, allow_inf_nan=False, description="tensor entry -int x z dm (kg m^2)")
    Iyz_kg_m2: float = Field(0.0, allow_inf_nan=False, description="tensor entry -int y z dm (kg m^2)")

    def tensor(self):
        """The 3x3 tensor (kg m^2)."""
        import numpy as np

        return np.array(
            [
                [self.Ixx_kg_m2, self.Ixy_kg_m2, self.Ixz_kg_m2],
                [self.Ixy_kg_m2, self.Iyy_kg_m2, self.Iyz_kg_m2],
                [self.Ixz_kg_m2, self.Iyz_kg_m2, self.Izz_kg_m2],
            ]
        )

    @model_validator(mode="after")
    def _physical(self):
        import numpy as np

        I = self.tensor()
        scale = max(abs(I).max(), 1e-300)
        lam = np.linalg.eigvalsh(I)
        if lam[0] < -1e-12 * scale:
            raise ValueError(
                f"the inertia tensor is not positive semi-definite (principal moments "
                f"{', '.join(f'{x:.4g}' for x in lam)} kg m^2)"
            )
        if lam[2] - (lam[0] + lam[1]) > 1e-9 * scale:
            raise ValueError(
                f"the principal moments {', '.join(f'{x:.4g}' for x in lam)} kg m^2 violate the triangle "
                f"inequality I_3 <= I_1 + I_2 that every body satisfies"
            )
        return self


class PointMass(_Strict):
    """A rigid body attached to a node: a tip mass, a store, an engine. It enters the mass, gravity,
    the inertial load of base excitation and the kinetic energy."""

    name: str = Field("", description="label (optional)")
    node: Union[Literal["tip"], int] = Field(
        "tip", description="'tip', or the index of the node it is attached to (1 .. 2 ne; 0 is the clamped root)"
    )
    mass_kg: float = Field(..., gt=0, allow_inf_nan=False, description="mass (kg)")
    offset_m: Vec3 = Field(
        (0.0, 0.0, 0.0),
        description="centre of mass from the node in the node's frame: x along "
        "the beam, y along w_y (leading edge), z along w_z (m)",
    )
    inertia: BodyInertia | None = Field(
        None, description="inertia tensor about the body's centre of mass; omitted: a point mass"
    )


class Beam(_Strict):
    """Clamped at the root (node 0); segments follow each other from root to tip."""

    segments: list[Segment] = Field(..., min_length=1)
    damping: RayleighRatios | None = Field(
        None,
        description="damping of the whole beam as modal damping ratios (replaces the segments' "
        "damping_s and mass_damping_1_s)",
    )
    point_masses: list[PointMass] = Field(
        default_factory=list, description="rigid bodies attached to nodes (tip masses, stores)"
    )

    @model_validator(mode="after")
    def _point_mass_nodes(self):
        n_nodes = 2 * self.n_elements + 1
        for i, pm in enumerate(self.point_masses):
            if pm.node == "tip":
                continue
            if pm.node == 0:
                raise ValueError(
                    f"point_masses.{i}.node: node 0 is the clamped root, where a body does not move; "
                    f"attach it to a node 1 .. {n_nodes - 1}"
                )
            if not 0 < pm.node < n_nodes:
                raise ValueError(
                    f"point_masses.{i}.node: {pm.node} is outside 1..{n_nodes - 1} (the beam has {n_nodes} nodes)"
                )
        return self

    @model_validator(mode="after")
    def _one_damping(self):
        if self.damping is None:
            return self
        for i, seg in enumerate(self.segments):
            given = [f for f in ("damping_s", "mass_damping_1_s") if getattr(seg, f) != 0.0]
            if given:
                raise ValueError(
                    f"damping: beam.damping replaces the segments' damping_s and mass_damping_1_s, "
                    f"but segments.{i} also gives {' and '.join(given)}; remove one of the two"
                )
        return self

    @property
    def n_elements(self) -> int:
        return sum(s.n_elements for s in self.segments)

    @property
    def length_m(self) -> float:
        return sum(s.length_m for s in self.segments)


# --------------------------------------------------------------------------------------------
# loads
# --------------------------------------------------------------------------------------------
class PointLoad(_Strict):
    """A force and moment at a node. ``node``: 'tip', or the index of a node (0 = root, 2 ne = tip)."""

    node: Union[Literal["tip"], int] = "tip"
    force_N: Vec3 = (0.0, 0.0, 0.0)
    moment_Nm: Vec3 = (0.0, 0.0, 0.0)
    frame: Literal["inertial", "follower"] = Field(
        "inertial",
        description="'inertial': components in the root frame B (dead load); 'follower': in the local beam frame",
    )
    time: TimeFunction | None = Field(None, description="multiplier u(t); constant 1 when omitted")


class DistributedLoad(_Strict):
    """Force and moment per unit length over elements ('all' or a list of element indices from 0)."""

    elements: Union[Literal["all"], list[int]] = "all"
    force_N_m: Vec3 = (0.0, 0.0, 0.0)
    moment_Nm_m: Vec3 = (0.0, 0.0, 0.0)
    frame: Literal["inertial", "follower"] = "inertial"
    time: TimeFunction | None = None


class BaseExcitation(_Strict):
    """Prescribed translation of the clamped root: acceleration = direction * acceleration_m_s2(t)."""

    direction: Direction = (0.0, 0.0, 1.0)
    acceleration_m_s2: TimeFunction


class Loads(_Strict):
    gravity_m_s2: Vec3 = Field(
        (0.0, 0.0, 0.0), description="gravity vector in the root frame (m/s^2), e.g. [0, 0, -9.80665]"
    )
    point: list[PointLoad] = Field(default_factory=list)
    distributed: list[DistributedLoad] = Field(default_factory=list)
    base_excitation: BaseExcitation | None = None


# --------------------------------------------------------------------------------------------
# piezoelectric harvesters and circuits
# --------------------------------------------------------------------------------------------
class PiezoLayer(_MaterialFields):
    """One piezoelectric layer (plane-stress beam constants).

    Piezoelectric constants, in either form (exactly one of each pair; a piezoelectric
    ``material`` supplies whatever is not given): the coupling as ``e31_C_m2`` or as the
    datasheet ``d31_m_V`` (converted with e31 = d31 / s11E); the permittivity as the clamped
    ``eps33_F_m`` (eps33^S) or the stress-free ``eps33T_F_m`` / ``eps33T_relative`` (converted
    with eps33^S = eps33^T - d31^2 / s11E; docs/theory.md, "Piezoelectric constants"). The
    compliance s11E is ``s11E_m2_N``, else 1 / ``E_Pa``, else the material's.

    Position: on a segment given by stiffness and inertia, ``z_offset_m`` (from the reference
    axis) is required. On a layup segment it is computed: the layer is stacked on the top (or
    bottom, ``stack``) face of the layup and its offset measured from the composite neutral axis.
    Mechanics (``material`` or ``E_Pa``, ``density_kg_m3``) let the harvester add the layer's
    stiffness and mass to the elements it covers (``Harvester.structure``).
    """

    e31_C_m2: float | None = Field(
        None, allow_inf_nan=False, description="transverse piezoelectric coupling e31 (C/m^2); or give d31_m_V"
    )
    d31_m_V: float | None = Field(
        None,
        allow_inf_nan=False,
        description="piezoelectric strain constant d31 (m/V = C/N); converted to e31 = d31 / s11E",
    )
    s11E_m2_N: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="short-circuit compliance s11E (m^2/N) for the d31 and eps33T conversions "
        "(default 1/E_Pa, or the material's)",
    )
    eps33_F_m: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="permittivity at constant strain eps33^S (F/m); or give eps33T_F_m or eps33T_relative",
    )
    eps33T_F_m: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="stress-free permittivity eps33^T (F/m) of the datasheet; converted to "
        "eps33^S = eps33T - d31^2 / s11E",
    )
    eps33T_relative: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="stress-free relative permittivity eps33^T / eps0 (eps0 = "
        "8.8541878128e-12 F/m); converted like eps33T_F_m",
    )
    poling_sign: Literal[1, -1] = Field(
        1,
        description="effective sign of e31 in the harvester's wiring: the layer's poling direction times the "
        "orientation of its electrodes in the circuit. A bimorph's lower layer has -1 in both standard "
        "wirings: series with oppositely poled layers, and parallel (centre electrode) with same-poled layers",
    )
    thickness_m: float = Field(..., gt=0, allow_inf_nan=False, description="layer thickness t_p (m)")
    width_m: float = Field(..., gt=0, allow_inf_nan=False, description="layer width b_p (m)")
    z_offset_m: float | None = Field(
        None,
        allow_inf_nan=False,
        description="distance z_p from the reference axis to the layer mid-plane, along w_z (m); required on segments "
        "given by stiffness and inertia, not given on layup segments (computed from the neutral axis)",
    )
    stack: Literal["top", "bottom"] = Field(
        "top",
        description="on a layup segment: stacked on the top face (outwards, in the order listed) or the bottom face",
    )

    def _compliance(self) -> float | None:
        if self.s11E_m2_N is not None:
            return self.s11E_m2_N
        if self.E_Pa is not None:
            return 1.0 / self.E_Pa
        mat = self.library_material()
        if mat is not None:
            return mat.s11E_m2_N if mat.s11E_m2_N is not None else 1.0 / mat.E_Pa
        return None

    def _d31(self) -> float | None:
        if self.d31_m_V is not None:
            return self.d31_m_V
        if self.e31_C_m2 is not None:
            s = self._compliance()
            return None if s is None else self.e31_C_m2 * s
        mat = self.library_material()
        return mat.d31_m_V if mat is not None else None

    def e31(self) -> float:
        """The plane-stress e31 (C/m^2), poling sign applied."""
        from .piezo.constants import e31_from_d31

        if self.e31_C_m2 is not None:
            return self.poling_sign * self.e31_C_m2
        return self.poling_sign * e31_from_d31(self._d31(), s11E_m2_N=self._compliance())

    def eps33(self) -> float:
        """The clamped permittivity eps33^S (F/m)."""
        from .piezo.constants import eps33S_from_eps33T, permittivity_from_relative

        if self.eps33_F_m is not None:
            return self.eps33_F_m
        if self.eps33T_F_m is not None:
            epsT = self.eps33T_F_m
        elif self.eps33T_relative is not None:
            epsT = permittivity_from_relative(self.eps33T_relative)
        else:
            epsT = self.library_material().eps33T_F_m
        return eps33S_from_eps33T(epsT, self._d31(), s11E_m2_N=self._compliance())

    @model_validator(mode="after")
    def _constants(self):
        mat = self.library_material()
        piezo_mat = mat is not None and mat.is_piezoelectric
        if self.e31_C_m2 is not None and self.d31_m_V is not None:
            raise ValueError("give e31_C_m2 or d31_m_V, not both")
        if self.e31_C_m2 is None and self.d31_m_V is None and not piezo_mat:
            raise ValueError("e31_C_m2: missing; give e31_C_m2 (C/m^2) or d31_m_V (m/V), or a piezoelectric material")
        eps_given = [n for n in ("eps33_F_m", "eps33T_F_m", "eps33T_relative") if getattr(self, n) is not None]
        if len(eps_given) > 1:
            raise ValueError(f"give one of eps33_F_m, eps33T_F_m and eps33T_relative, not {' and '.join(eps_given)}")
        if not eps_given and not piezo_mat:
            raise ValueError(
                "eps33_F_m: missing; give eps33_F_m (eps33^S, F/m), eps33T_F_m or eps33T_relative, "
                "or a piezoelectric material"
            )
        needs_s = self.d31_m_V is not None or (self.e31_C_m2 is None) or self.eps33_F_m is None
        if needs_s and self._compliance() is None:
            what = "d31_m_V" if self.d31_m_V is not None else eps_given[0] if eps_given else "the material's constants"
            raise ValueError(f"s11E_m2_N: the conversion of {what} needs the compliance: give s11E_m2_N or E_Pa")
        if self.eps33_F_m is None and self._d31() is None:
            raise ValueError(
                f"{eps_given[0] if eps_given else 'eps33T'}: converting to eps33^S needs d31 (give "
                f"d31_m_V, or e31_C_m2 with s11E_m2_N or E_Pa)"
            )
        try:
            self.e31()
            self.eps33()
        except ValueError as err:
            raise ValueError(f"{eps_given[0] if eps_given else 'material'}: {err}") from None
        return self


class Harvester(_Strict):
    """Piezoelectric layers bonded over elements.

    ``per_element: true`` makes one independent harvester on every listed element (as in the
    seed paper), named ``name[i]``; otherwise one continuous patch over all listed elements.
    Several layers of one harvester are wired in ``parallel`` (couplings and capacitances add)
    or in ``series`` (one charge through all: capacitances in series; the layers must have equal
    capacitances and couplings).

    Bimorphs (two equal layers at z = +h and -h about the reference axis; their strains are
    opposite in bending): series connection of oppositely poled layers is ``layer_connection:
    series`` with ``poling_sign: -1`` on the lower layer (B of one layer, C_p / 2); parallel
    connection of same-poled layers through a centre electrode is ``layer_connection: parallel``
    with ``poling_sign: -1`` on the lower layer (the centre electrode reverses its field: 2 B,
    2 C_p). Both give the same maximum power, the series one at four times the optimal load.
    """

    name: str = Field(..., min_length=1, pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*$")
    elements: Union[Literal["all"], list[int]] = "all"
    per_element: bool = True
    layers: list[PiezoLayer] = Field(..., min_length=1)
    layer_connection: Literal["parallel", "series"] = "parallel"
    extension_coupling: bool = Field(
        False,
        description="also couple the layers' share of the axial strain (B_eps = -e31 b_p s_p on eps_x); "
        "false: the flat-bending curvature only (the seed paper's Eq. 8). Needed where the beam "
        "stretches or the section couples extension and bending (a layer added off the axis of a "
        "section given by its stiffness)",
    )
    structure: Literal["unchanged", "added"] | None = Field(
        None,
        description="'unchanged': the layers add no stiffness or mass (the seed paper's reading; the given "
        "section already includes them, or they are negligible); 'added': their EA, EI, GJ and mass "
        "are added to the elements they cover (about the given reference axis, or stacked on a "
        "layup); default: 'added' when every layer has mechanics (material, or E_Pa and "
        "density_kg_m3), 'unchanged' when none has",
    )

    @model_validator(mode="after")
    def _structure(self):
        with_mech = [l.has_mechanics() for l in self.layers]
        if self.structure == "added" and not all(with_mech):
            j = with_mech.index(False)
            raise ValueError(
                f"structure 'added': layers[{j}] has no mechanics: give "
                f"{', '.join(self.layers[j].missing_mechanics())} or a material"
            )
        if self.structure is None and any(with_mech) and not all(with_mech):
            raise ValueError(
                "structure: some layers have mechanics (material, E_Pa) and some not; say structure: "
                "'added' (giving every layer's mechanics) or 'unchanged'"
            )
        return self

    def resolved_structure(self) -> str:
        """'added' or 'unchanged' (the default resolved, see ``structure``)."""
        if self.structure is not None:
            return self.structure
        return "added" if all(l.has_mechanics() for l in self.layers) else "unchanged"


class Circuit(_Strict):
    """What the harvesters drive.

    kind: ``resistor`` (resistance_ohm), ``short``, ``open``, ``rl_shunt`` (resistance_ohm and
    inductance_H in series, across each harvester), ``voltage`` (prescribed voltage_V(t), actuation),
    ``rate_feedback`` (active damping: an amplifier drives each harvester with
    ``-gain_ohm x`` its own current ``B . epsdot``, saturated smoothly at ``saturation_V``; the
    energy it spends is the sources' work of the results).
    wiring: ``individual`` (one circuit per harvester), ``series`` or ``parallel`` (all listed
    harvesters into one load).
    """

    kind: Literal["resistor", "short", "open", "rl_shunt", "voltage", "rate_feedback"]
    harvesters: Union[Literal["all"], list[str]] = "all"
    wiring: Literal["individual", "series", "parallel"] = "individual"
    resistance_ohm: float | None = Field(None, gt=0, allow_inf_nan=False)
    inductance_H: float | None = Field(None, gt=0, allow_inf_nan=False)
    voltage_V: TimeFunction | None = None
    gain_ohm: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="rate_feedback: volts applied per ampere of the harvester's current B . epsdot (Ohm)",
    )
    saturation_V: float | None = Field(
        None, gt=0, allow_inf_nan=False, description="rate_feedback: the amplifier's voltage limit (V; none: linear)"
    )

    @model_validator(mode="after")
    def _fields(self):
        if self.kind in ("resistor", "rl_shunt") and self.resistance_ohm is None:
            raise ValueError(f"resistance_ohm: a {self.kind} circuit needs resistance_ohm")
        if self.kind == "rl_shunt" and self.inductance_H is None:
            raise ValueError("inductance_H: an rl_shunt circuit needs inductance_H")
        if self.kind == "voltage" and self.voltage_V is None:
            raise ValueError("voltage_V: a voltage circuit needs voltage_V")
        if self.kind == "rate_feedback" and self.gain_ohm is None:
            raise ValueError("gain_ohm: a rate_feedback circuit needs gain_ohm (volts per ampere of current)")
        if self.kind != "rate_feedback" and (self.gain_ohm is not None or self.saturation_V is not None):
            raise ValueError(f"gain_ohm, saturation_V: only for rate_feedback circuits, not {self.kind}")
        if self.kind == "rate_feedback" and self.wiring == "series":
            raise ValueError("wiring: rate feedback drives each harvester or a parallel group, not a series string")
        if self.kind == "rl_shunt" and self.wiring != "individual":
            raise ValueError("wiring: rl_shunt circuits are per harvester: wiring must be 'individual'")
        if self.kind == "voltage" and self.wiring == "series":
            raise ValueError(
                "wiring: a prescribed voltage applies per harvester or to a parallel group, not to a series string"
            )
        return self


class Diode(_Strict):
    """A regularized ideal diode (docs/theory.md, "Circuit networks"): a forward drop
    ``forward_voltage_V`` in series with ``on_resistance_ohm`` when it conducts, a leakage
    ``off_conductance_S`` when it blocks, joined by a rounded (quadratic) corner of half-width
    ``smoothing_V``."""

    forward_voltage_V: float = Field(
        0.3,
        gt=0,
        allow_inf_nan=False,
        description="forward voltage drop V_f (V), e.g. 0.2-0.4 for a Schottky diode, 0.6-0.7 for silicon",
    )
    on_resistance_ohm: float = Field(
        1.0, gt=0, allow_inf_nan=False, description="series resistance R_on when conducting (ohm)"
    )
    off_conductance_S: float = Field(
        1e-9, ge=0, allow_inf_nan=False, description="leakage conductance G_off when blocking (S)"
    )
    smoothing_V: float = Field(
        1e-6,
        gt=0,
        allow_inf_nan=False,
        description="half-width V_s of the rounded corner at V_f (V); at most forward_voltage_V. "
        "Below ~1e-4 V it no longer changes the result (docs/validation.md), and "
        "a corner wider than R_on times the diode's current slows Newton's "
        "iteration (the diode then operates inside it)",
    )

    @model_validator(mode="after")
    def _corner(self):
        if self.smoothing_V > self.forward_voltage_V:
            raise ValueError(
                f"smoothing_V: {self.smoothing_V:g} V exceeds forward_voltage_V ({self.forward_voltage_V:g} V): "
                f"the rounded corner would conduct at 0 V"
            )
        return self

    def parameters(self) -> tuple:
        """(V_f, R_on, G_off, V_s), the network element's parameters."""
        return (self.forward_voltage_V, self.on_resistance_ohm, self.off_conductance_S, self.smoothing_V)


_NODE_NAME = r"^[A-Za-z0-9_][A-Za-z0-9_\-\.]*$"


class NetworkElement(_Strict):
    """An element of a circuit network between ``nodes: [a, b]`` (names of the network's nodes,
    or ``ground``); its current is counted from ``a`` through the element to ``b``.

    kind: ``resistor`` (resistance_ohm), ``capacitor`` (capacitance_F, initial_voltage_V = v_a -
    v_b at the start), ``inductor`` (inductance_H, starts at 0 A), ``diode`` (anode ``a``, cathode
    ``b``; diode), ``harvester`` (harvesters: the listed harvesters, every instance of each, wired
    in parallel into one port with + terminal ``a``: its piezoelectric current source and its
    capacitance), ``current_source`` (current_A(t) driven from ``b`` through it into ``a``),
    ``constant_power_load`` (power_W drawn above cutoff_V, nothing below; a DC-DC converter with
    an under-voltage lock-out, smoothed over smoothing_V, no hysteresis).
    """

    name: str = Field(..., min_length=1, pattern=r"^[A-Za-z_][A-Za-z0-9_\-\.]*$")
    kind: Literal[
        "resistor", "capacitor", "inductor", "diode", "harvester", "current_source", "constant_power_load", "switch"
    ]
    nodes: tuple[str, str]
    resistance_ohm: float | None = Field(None, gt=0, allow_inf_nan=False)
    capacitance_F: float | None = Field(None, gt=0, allow_inf_nan=False)
    initial_voltage_V: float = Field(0.0, allow_inf_nan=False, description="capacitor: v_a - v_b at the start (V)")
    inductance_H: float | None = Field(None, gt=0, allow_inf_nan=False)
    diode: Diode | None = None
    harvesters: list[str] | None = Field(None, min_length=1)
    current_A: TimeFunction | None = None
    power_W: float | None = Field(None, ge=0, allow_inf_nan=False)
    cutoff_V: float | None = Field(None, gt=0, allow_inf_nan=False)
    smoothing_V: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="constant-power load: half-width of the cut-off's transition "
        "(V, below cutoff_V; default cutoff_V / 20)",
    )

    on_resistance_ohm: float | None = Field(
        None, gt=0, allow_inf_nan=False, description="switch: resistance R_on when closed (ohm)"
    )
    off_conductance_S: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="switch: conductance G_off when open (S; default 1e-9); it keeps the nodes behind the "
        "switch on a DC path",
    )
    control: str | None = Field(
        None,
        description="switch: the harvester or current source of the network whose current zero (an "
        "extremum of its charge: of the strain that drives it) closes the switch",
    )
    opens_on: str | None = Field(
        None,
        description="switch: the element whose voltage zero opens the switch (an SECE flyback's "
        "inductor); default: the switch's own current zero (half an L-C oscillation, SSHI)",
    )

    #: the fields each kind takes (the others must be left out)
    _FIELDS: ClassVar[dict] = {
        "resistor": ("resistance_ohm",),
        "capacitor": ("capacitance_F", "initial_voltage_V"),
        "inductor": ("inductance_H",),
        "diode": ("diode",),
        "harvester": ("harvesters",),
        "current_source": ("current_A",),
        "constant_power_load": ("power_W", "cutoff_V", "smoothing_V"),
        "switch": ("on_resistance_ohm", "off_conductance_S", "control", "opens_on"),
    }
    _OPTIONAL: ClassVar[tuple] = ("initial_voltage_V", "diode", "smoothing_V", "off_conductance_S", "opens_on")

    @model_validator(mode="after")
    def _fields(self):
        own = self._FIELDS[self.kind]
        for fld in (
            "resistance_ohm",
            "capacitance_F",
            "inductance_H",
            "diode",
            "harvesters",
            "current_A",
            "power_W",
            "cutoff_V",
            "smoothing_V",
            "on_resistance_ohm",
            "off_conductance_S",
            "control",
            "opens_on",
        ):
            val = getattr(self, fld)
            if fld in own and val is None and fld not in self._OPTIONAL:
                raise ValueError(f"{fld}: element {self.name!r} ({self.kind}) needs {fld}")
            if fld not in own and val is not None:
                raise ValueError(
                    f"{fld}: element {self.name!r} is a {self.kind}, which takes no {fld} "
                    f"(it takes {', '.join(own) or 'no parameters'})"
                )
        if self.kind != "capacitor" and self.initial_voltage_V != 0.0:
            raise ValueError(f"initial_voltage_V: element {self.name!r} is a {self.kind}; only capacitors take one")
        if self.kind == "constant_power_load" and self.smoothing_V is not None and not self.smoothing_V < self.cutoff_V:
            raise ValueError(f"smoothing_V: {self.smoothing_V:g} V must be below cutoff_V ({self.cutoff_V:g} V)")
        if self.nodes[0] == self.nodes[1]:
            raise ValueError(f"nodes: element {self.name!r} connects node {self.nodes[0]!r} to itself")
        return self

    def is_nonlinear(self) -> bool:
        """Its current is not linear in its voltage (a linear analysis cannot take it)."""
        return self.kind in ("diode", "constant_power_load", "switch")

    def parameters(self) -> tuple:
        """Its parameters in the order of the model builder's network elements (SI)."""
        if self.kind == "resistor":
            return (self.resistance_ohm,)
        if self.kind == "capacitor":
            return (self.capacitance_F, self.initial_voltage_V)
        if self.kind == "inductor":
            return (self.inductance_H,)
        if self.kind == "diode":
            return (self.diode or Diode.model_validate({})).parameters()
        if self.kind == "constant_power_load":
            cutoff = float(self.cutoff_V or 0.0)  # required for this kind (validated)
            return (self.power_W, cutoff, self.smoothing_V if self.smoothing_V is not None else cutoff / 20)
        if self.kind == "switch":
            return (self.on_resistance_ohm, self.off_conductance_S if self.off_conductance_S is not None else 1e-9)
        return ()


class NetworkCircuit(_Strict):
    """A circuit network: named ``nodes`` (ground, ``ground``, is implicit and not listed) and
    ``elements`` between them, solved with the wing by modified nodal analysis (docs/theory.md,
    "Circuit networks"). Every node needs a DC path to ground (through resistors, inductors,
    diodes or constant-power loads) and every sub-network a connection to ground.

    Example (a half-wave rectifier charging a capacitor)::

        - kind: network
          name: halfwave
          nodes: [p, dc]
          elements:
            - {name: piezo, kind: harvester, harvesters: [patch], nodes: [p, ground]}
            - {name: D1, kind: diode, nodes: [p, dc], diode: {forward_voltage_V: 0.3}}
            - {name: D2, kind: diode, nodes: [ground, p]}
            - {name: Cs, kind: capacitor, capacitance_F: 1.0e-5, nodes: [dc, ground]}
            - {name: RL, kind: resistor, resistance_ohm: 1.0e5, nodes: [dc, ground]}
    """

    kind: Literal["network"]
    name: str = Field(
        "network",
        min_length=1,
        pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*$",
        description="the network's name (results name its nodes and elements name.node, name.element)",
    )
    nodes: list[Annotated[str, Field(pattern=_NODE_NAME)]] = Field(..., min_length=1)
    elements: list[NetworkElement] = Field(..., min_length=1)

    @model_validator(mode="after")
    def _names(self):
        for n in self.nodes:
            if n in ("ground", "gnd", "0"):
                raise ValueError(f"nodes: {n!r} is the ground, which every network has; do not list it")
        if len(set(self.nodes)) != len(self.nodes):
            raise ValueError(f"nodes: a node is listed twice in {self.nodes}")
        known = set(self.nodes) | {"ground", "gnd", "0"}
        seen = set()
        for i, el in enumerate(self.elements):
            if el.name in seen:
                raise ValueError(f"elements[{i}].name: element name {el.name!r} is used twice")
            seen.add(el.name)
            if el.kind == "switch":
                kinds = {e.name: e.kind for e in self.elements}
                for fld in ("control", "opens_on"):
                    ref = getattr(el, fld)
                    if ref is None:
                        continue
                    if ref not in kinds:
                        raise ValueError(
                            f"elements[{i}].{fld}: switch {el.name!r} names {ref!r}, which is not an element "
                            f"of the network{_did_you_mean(ref, set(kinds))} (elements: {sorted(kinds)})"
                        )
                    if fld == "control" and kinds[ref] not in ("harvester", "current_source"):
                        raise ValueError(
                            f"elements[{i}].control: switch {el.name!r} is controlled by {ref!r}, a {kinds[ref]}; "
                            f"it must name a harvester or a current source (its current's zero closes the switch)"
                        )
            for nd in el.nodes:
                if nd not in known:
                    raise ValueError(
                        f"elements[{i}].nodes: element {el.name!r} connects to node {nd!r}, which is not "
                        f"a node of the network{_did_you_mean(nd, known)} (nodes: {self.nodes} and ground)"
                    )
        return self

    def harvester_names(self) -> list[str]:
        return [h for el in self.elements if el.kind == "harvester" for h in el.harvesters]

    def network(self) -> "NetworkCircuit":
        return self


class FullBridgeCircuit(_Strict):
    """The standard DC interface: the listed harvesters (wired in parallel into one port) across
    a full-bridge rectifier of four diodes that charges a storage capacitor feeding a DC load.

    It expands into a network (``kind: network``) named ``name`` with nodes ``p``, ``n`` (the
    harvester's terminals) and ``dc`` (the storage), elements ``piezo`` (p, n), diodes ``D1``
    (p -> dc), ``D2`` (n -> dc), ``D3`` (ground -> p), ``D4`` (ground -> n), ``storage`` (dc,
    ground) and ``load`` (dc, ground): a resistor ``load_resistance_ohm`` or a constant-power
    load ``load_power_W`` with ``load_cutoff_V``.
    """

    kind: Literal["full_bridge"]
    name: str = Field("bridge", min_length=1, pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*$")
    harvesters: Union[Literal["all"], list[str]] = "all"
    storage_capacitance_F: float = Field(
        ..., gt=0, allow_inf_nan=False, description="storage (smoothing) capacitor (F)"
    )
    storage_initial_voltage_V: float = Field(0.0, allow_inf_nan=False, description="its voltage at the start (V)")
    load_resistance_ohm: float | None = Field(None, gt=0, allow_inf_nan=False, description="resistive DC load (ohm)")
    load_power_W: float | None = Field(
        None, ge=0, allow_inf_nan=False, description="or a constant-power DC load (W), drawn above load_cutoff_V"
    )
    load_cutoff_V: float | None = Field(
        None, gt=0, allow_inf_nan=False, description="the constant-power load's under-voltage cut-off (V)"
    )
    diode: Diode = Field(default_factory=Diode)

    @model_validator(mode="after")
    def _load(self):
        if (self.load_resistance_ohm is None) == (self.load_power_W is None):
            raise ValueError("load_resistance_ohm, load_power_W: give exactly one DC load")
        if (self.load_power_W is None) != (self.load_cutoff_V is None):
            raise ValueError("load_cutoff_V: a constant-power load needs load_power_W and load_cutoff_V")
        return self

    def network(self, harvester_names: list[str] | None = None) -> NetworkCircuit:
        """The network this bridge expands into (``harvester_names``: the case's, for ``all``)."""
        hs = list(harvester_names or []) if self.harvesters == "all" else list(self.harvesters)
        d = self.diode.model_dump()
        els = [
            dict(name="piezo", kind="harvester", harvesters=hs, nodes=("p", "n")),
            dict(name="D1", kind="diode", nodes=("p", "dc"), diode=d),
            dict(name="D2", kind="diode", nodes=("n", "dc"), diode=d),
            dict(name="D3", kind="diode", nodes=("ground", "p"), diode=d),
            dict(name="D4", kind="diode", nodes=("ground", "n"), diode=d),
            dict(
                name="storage",
                kind="capacitor",
                nodes=("dc", "ground"),
                capacitance_F=self.storage_capacitance_F,
                initial_voltage_V=self.storage_initial_voltage_V,
            ),
        ]
        if self.load_resistance_ohm is not None:
            els.append(
                dict(name="load", kind="resistor", nodes=("dc", "ground"), resistance_ohm=self.load_resistance_ohm)
            )
        else:
            els.append(
                dict(
                    name="load",
                    kind="constant_power_load",
                    nodes=("dc", "ground"),
                    power_W=self.load_power_W,
                    cutoff_V=self.load_cutoff_V,
                )
            )
        return NetworkCircuit(kind="network", name=self.name, nodes=["p", "n", "dc"], elements=els)


class SSHICircuit(FullBridgeCircuit):
    """Synchronized switch harvesting on an inductor (SSHI): the full bridge of
    ``kind: full_bridge`` (its nodes, diodes, storage and load) with a switch ``S`` and an
    inductor ``L`` that close at each extremum of the harvester's charge (its piezoelectric
    current's zero: a displacement extremum) and open after half an electrical oscillation,
    when their current is back to zero (docs/theory.md, "Switches and SSHI").

    ``parallel_sshi`` (Guyomar et al. 2005): ``S`` (p, m) and ``L`` (m, n) across the harvester,
    which inverts its voltage at each extremum. ``series_sshi`` (Lefeuvre et al. 2006): ``S``
    and ``L`` in series between the harvester's + terminal and the bridge, the harvester (p, n)
    and the bridge's inputs ``q``, ``n``: the bridge conducts only while the switch is closed.
    """

    kind: Literal["parallel_sshi", "series_sshi"]
    name: str = Field("sshi", min_length=1, pattern=r"^[A-Za-z_][A-Za-z0-9_\-]*$")
    inductance_H: float = Field(..., gt=0, allow_inf_nan=False, description="the switch's inductor L (H)")
    switch_on_resistance_ohm: float = Field(
        1.0, gt=0, allow_inf_nan=False, description="the switch's resistance when closed R_on (ohm)"
    )
    switch_off_conductance_S: float = Field(
        1e-9, gt=0, allow_inf_nan=False, description="the switch's conductance when open G_off (S)"
    )

    def network(self, harvester_names: list[str] | None = None) -> NetworkCircuit:
        """The network this interface expands into (``harvester_names``: the case's, for ``all``)."""
        base = FullBridgeCircuit.network(self, harvester_names)
        els = [el.model_dump(exclude_none=True) for el in base.elements]
        sw = dict(
            name="S",
            kind="switch",
            on_resistance_ohm=self.switch_on_resistance_ohm,
            off_conductance_S=self.switch_off_conductance_S,
            control="piezo",
        )
        if self.kind == "parallel_sshi":
            els += [
                dict(sw, nodes=("p", "m")),
                dict(name="L", kind="inductor", nodes=("m", "n"), inductance_H=self.inductance_H),
            ]
            nodes = ["p", "n", "m", "dc"]
        else:
            for el in els:
                if el["name"] in ("D1", "D3"):
                    el["nodes"] = tuple("q" if nd == "p" else nd for nd in el["nodes"])
            els += [
                dict(sw, nodes=("p", "m")),
                dict(name="L", kind="inductor", nodes=("m", "q"), inductance_H=self.inductance_H),
            ]
            nodes = ["p", "n", "m", "q", "dc"]
        return NetworkCircuit(kind="network", name=self.name, nodes=nodes, elements=els)


AnyCircuit = Annotated[Union[Circuit, NetworkCircuit, FullBridgeCircuit, SSHICircuit], Field(discriminator="kind")]


def circuit_harvester_names(c, all_names) -> list[str]:
    """The harvesters (case names) circuit ``c`` connects."""
    if isinstance(c, NetworkCircuit):
        return c.harvester_names()
    return list(all_names) if c.harvesters == "all" else list(c.harvesters)


# --------------------------------------------------------------------------------------------
# aerodynamics and gusts
# --------------------------------------------------------------------------------------------
class SpanTable(_Strict):
    """A distribution over the span: ``value`` at the arc lengths ``span_m`` along the undeformed
    reference axis from the root (strictly increasing), interpolated linearly at each strip's mid
    node and held constant beyond the first and last entries."""

    span_m: list[Finite] = Field(
        ..., min_length=2, max_length=10000, description="arc lengths from the root (m), strictly increasing, >= 0"
    )
    value: list[Finite] = Field(..., min_length=2, max_length=10000, description="the values at span_m")

    @model_validator(mode="after")
    def _monotone(self):
        if len(self.span_m) != len(self.value):
            raise ValueError(f"value: {len(self.value)} values for {len(self.span_m)} span_m entries")
        if self.span_m[0] < 0:
            raise ValueError(f"span_m: must be >= 0, got {self.span_m[0]}")
        if any(b <= a for a, b in zip(self.span_m, self.span_m[1:])):
            raise ValueError("span_m: must be strictly increasing (a monotone table over the span)")
        return self

    def at(self, s):
        """The values at arc lengths ``s`` (m)."""
        import numpy as np

        return np.interp(np.asarray(s, float), self.span_m, self.value)


class SpanwiseAerodynamics(_Strict):
    """Spanwise distributions of the strips' section properties (each replaces the scalar of the
    aerodynamics section; unset: the scalar everywhere)."""

    lift_slope_per_rad: SpanTable | None = Field(None, description="2-D lift-curve slope a0 over the span (1/rad)")
    zero_lift_aoa_deg: SpanTable | None = Field(
        None, description="zero-lift angle over the span (deg; twist enters here)"
    )
    chord_m: SpanTable | None = Field(None, description="chord over the span (m)")
    reference_axis_from_le_m: SpanTable | None = Field(
        None, description="distance of the beam reference axis behind the leading edge over the span (m)"
    )

    @model_validator(mode="after")
    def _ranges(self):
        checks = {
            "lift_slope_per_rad": (lambda x: 0 < x <= 10, "in (0, 10] 1/rad"),
            "zero_lift_aoa_deg": (lambda x: -20 <= x <= 20, "in [-20, 20] deg"),
            "chord_m": (lambda x: x > 0, "> 0 m"),
            "reference_axis_from_le_m": (lambda x: x >= 0, ">= 0 m"),
        }
        for name, (ok, what) in checks.items():
            t = getattr(self, name)
            if t is not None:
                bad = [x for x in t.value if not ok(x)]
                if bad:
                    raise ValueError(f"{name}.value: every value must be {what}, got {bad[0]}")
        return self


class TipLoss(_Strict):
    """Prandtl-type tip loss on the circulatory lift: ``F(s) = (2/pi) arccos(exp(-k (L - s) / c(s)))``,
    ``L`` the span (arc length of the tip), ``c`` the local chord (docs/theory.md, section 7)."""

    kind: Literal["prandtl"] = "prandtl"
    k: float = Field(
        2.0,
        gt=0,
        le=100,
        allow_inf_nan=False,
        description="decay rate per chord of the tip loss (2.0 fits Prandtl's lifting line of a "
        "rectangular wing of aspect ratio 4-8 to ~2 %)",
    )


class LiftSlopeCorrection(_Strict):
    """The wing's lift slope for its aspect ratio (steady 3-D lift; docs/theory.md, section 7)."""

    kind: Literal["helmbold", "elliptic", "lifting_line"] = Field(
        ...,
        description="helmbold: a = a0 / (sqrt(1 + (a0/(pi AR))^2) + a0/(pi AR)); elliptic: a = a0 / (1 + "
        "a0/(pi AR)); lifting_line: per-strip factors from Prandtl's lifting line (Glauert's "
        "series) of the wing's planform, which also gives the spanwise loading",
    )
    aspect_ratio: float | None = Field(
        None,
        gt=0,
        le=1000,
        allow_inf_nan=False,
        description="full-wing aspect ratio (default: (2 L)^2 / (2 S), the half-wing mirrored at the root, S its area)",
    )
    n_terms: int = Field(40, ge=4, le=400, description="lifting_line: odd Fourier terms of Glauert's series")


class Aerodynamics(_Strict):
    """Peters 2-D finite-state inflow strips, one per element (seed Eqs. 15-16)."""

    speed_m_s: float = Field(
        ..., ge=0, allow_inf_nan=False, description="freestream speed U (m/s); the air moves along -y"
    )
    density_kg_m3: float | None = Field(None, gt=0, allow_inf_nan=False, description="air density; or give altitude_m")
    altitude_m: float | None = Field(
        None,
        ge=0,
        le=32000,
        allow_inf_nan=False,
        description="ISA 1976 geopotential altitude for the density (m); 0 is sea level",
    )
    root_aoa_deg: float = Field(0.0, ge=-30, le=30, description="angle of attack of the freestream at the root (deg)")
    chord_m: float = Field(..., gt=0, allow_inf_nan=False, description="chord (m)")
    reference_axis_from_le_m: float = Field(
        ..., ge=0, allow_inf_nan=False, description="distance of the beam reference axis behind the leading edge (m)"
    )
    zero_lift_aoa_deg: float = Field(
        0.0, ge=-20, le=20, description="zero-lift angle of the airfoil (deg), 0 for NACA0012"
    )
    lift_slope_per_rad: float = Field(2 * math.pi, gt=0, le=10, description="lift-curve slope (1/rad)")
    n_inflow_states: int = Field(6, ge=1, le=10, description="inflow states per strip (Peters; 6-8 usual, <= 10)")
    drag_cd0: float = Field(
        0.0,
        ge=0,
        le=2,
        allow_inf_nan=False,
        description="profile drag coefficient at zero lift: a drag 1/2 rho |V|^2 chord cd per unit "
        "span along the local relative airflow, cd = drag_cd0 + drag_cd2_per_rad2 "
        "alpha_eff^2 (0: no profile drag; the induced drag of the inflow model is "
        "always included)",
    )
    drag_cd2_per_rad2: float = Field(
        0.0,
        ge=0,
        le=100,
        allow_inf_nan=False,
        description="quadratic term of the profile drag polar (1/rad^2), alpha_eff the "
        "effective angle of attack from the zero-lift line",
    )
    spanwise: SpanwiseAerodynamics | None = Field(
        None,
        description="spanwise tables of lift slope, zero-lift angle, chord and reference axis (default: the "
        "scalars above everywhere)",
    )
    tip_loss: TipLoss | None = Field(None, description="tip loss on the circulatory lift (default: none)")
    lift_slope_correction: LiftSlopeCorrection | None = Field(
        None, description="3-D lift slope for the aspect ratio (default: none, 2-D strips)"
    )

    @model_validator(mode="after")
    def _density(self):
        if (self.density_kg_m3 is None) == (self.altitude_m is None):
            raise ValueError("density_kg_m3, altitude_m: give exactly one of density_kg_m3 and altitude_m")
        if self.reference_axis_from_le_m > self.chord_m:
            raise ValueError(
                f"reference_axis_from_le_m: {self.reference_axis_from_le_m} m lies behind the trailing edge "
                f"(chord_m = {self.chord_m})"
            )
        if (
            self.tip_loss is not None
            and self.lift_slope_correction is not None
            and self.lift_slope_correction.kind == "lifting_line"
        ):
            raise ValueError(
                "tip_loss: the lifting_line correction already gives the spanwise loading; "
                "do not combine it with a tip loss"
            )
        return self

    def density(self) -> float:
        if self.density_kg_m3 is not None:
            return self.density_kg_m3
        from .aero.atmosphere import isa

        return float(isa(self.altitude_m).density_kg_m3)


class ContinuousGust(_Strict):
    """Random vertical turbulence generated in the time domain (seed Eqs. 17-21)."""

    kind: Literal["dryden", "von_karman"] = "dryden"
    standard: Literal["MIL-F-8785C", "MIL-HDBK-1797"] = "MIL-F-8785C"
    intensity: Literal["weak", "moderate", "strong", "very_strong"] | None = Field(
        None, description="seed Eq. 19 level (sigma_w = 0.1 w20); or give sigma_w_m_s"
    )
    sigma_w_m_s: float | None = Field(None, gt=0, allow_inf_nan=False)
    scale_length_m: float | None = Field(
        None, gt=0, allow_inf_nan=False, description="default: seed Eq. 18 from the altitude"
    )
    altitude_m: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="altitude for the scale length (default: aerodynamics.altitude_m); "
        "> 0: the seed's L_w = H vanishes at 0 m",
    )
    band_hz: tuple[Finite, Finite] = Field((0.1, 6.0), description="band limit (Hz); the seed truncates at 6 Hz")
    seed: int = Field(0, ge=0, description="random seed: the same seed gives the same realization")
    method: Literal["filter", "spectral"] = "filter"
    start_s: float = Field(
        1.0, ge=0, allow_inf_nan=False, description="time at which the wing enters the turbulence (s)"
    )
    entry_taper_s: float = Field(
        0.1, ge=0, allow_inf_nan=False, description="half-cosine fade-in of the turbulence after start_s (s)"
    )
    dt_s: float | None = Field(
        None, gt=0, allow_inf_nan=False, description="sampling step of the gust history (default: the analysis dt)"
    )

    @model_validator(mode="after")
    def _fields(self):
        if (self.intensity is None) == (self.sigma_w_m_s is None):
            raise ValueError("intensity, sigma_w_m_s: give exactly one of intensity and sigma_w_m_s")
        if not 0 <= self.band_hz[0] < self.band_hz[1]:
            raise ValueError(f"band_hz: must be (low, high) with 0 <= low < high, got {list(self.band_hz)}")
        return self


class OneMinusCosineGust(_Strict):
    kind: Literal["one_minus_cosine"] = "one_minus_cosine"
    amplitude_m_s: float = Field(..., allow_inf_nan=False, description="peak vertical gust velocity (m/s)")
    length_m: float = Field(..., gt=0, allow_inf_nan=False, description="full gust length (m), twice the gust gradient")
    start_s: float = Field(
        0.0, ge=0, allow_inf_nan=False, description="time at which the gust reaches the reference point (s)"
    )


class TableGust(_Strict):
    kind: Literal["table"] = "table"
    file: str = Field(..., description="CSV with columns time_s, w_m_s (relative to the case file)")


Gust = Annotated[Union[ContinuousGust, OneMinusCosineGust, TableGust], Field(discriminator="kind")]


# --------------------------------------------------------------------------------------------
# analyses
# --------------------------------------------------------------------------------------------
class StaticAnalysis(_Strict):
    kind: Literal["static"] = "static"
    load_steps: int = Field(1, ge=1, le=10000, description="initial number of load increments (halved on failure)")
    rtol: float = Field(1e-10, gt=0, lt=1, description="residual tolerance relative to the load vector")
    max_iter: int = Field(30, ge=1, le=500)


class ModalAnalysis(_Strict):
    kind: Literal["modal"] = "modal"
    n_modes: int = Field(10, ge=1, le=1000)
    about: Literal["undeformed", "static"] = Field(
        "static", description="linearize about the undeformed state or the static equilibrium under the loads"
    )
    circuit: Literal["short", "open"] = Field("short", description="electrical boundary condition of all harvesters")


class FrequencyRange(_Strict):
    """``n`` frequencies from ``start`` to ``stop`` (both included), spaced linearly or logarithmically."""

    start: float = Field(..., gt=0, allow_inf_nan=False, description="first frequency (Hz)")
    stop: float = Field(..., gt=0, allow_inf_nan=False, description="last frequency (Hz)")
    n: int = Field(200, ge=2, le=100000, description="number of frequencies")
    spacing: Literal["linear", "log"] = Field("log", description="'linear' or 'log' (geometric) spacing")

    @model_validator(mode="after")
    def _order(self):
        if not self.start < self.stop:
            raise ValueError(f"stop: must be greater than start ({self.start} Hz), got {self.stop} Hz")
        return self

    def values(self):
        import numpy as np

        if self.spacing == "log":
            return np.geomspace(self.start, self.stop, self.n)
        return np.linspace(self.start, self.stop, self.n)


class BaseAccelerationInput(_Strict):
    """Harmonic translation of the clamped root: responses per unit base acceleration (per m/s^2)."""

    kind: Literal["base_acceleration"] = "base_acceleration"
    direction: Direction = Field(
        (0.0, 0.0, 1.0), description="direction of the base acceleration in the root frame (normalized)"
    )


class TipForceInput(_Strict):
    """Harmonic force at the tip node (inertial direction, a dead load): responses per newton."""

    kind: Literal["tip_force"] = "tip_force"
    direction: Direction = Field(
        (0.0, 0.0, 1.0), description="direction of the tip force in the root frame (normalized)"
    )


FrequencyInput = Annotated[Union[BaseAccelerationInput, TipForceInput], Field(discriminator="kind")]


#: frequencies as a range or a list; the shape of the input picks the member, so an error names one of them
FrequencyList = Annotated[
    Union[Annotated[FrequencyRange, Tag("range")], Annotated[list[Finite], Tag("list")]],
    Discriminator(lambda v: "list" if isinstance(v, (list, tuple)) else "range"),
]


class FrequencyResponseAnalysis(_Strict):
    """Linear frequency response of the harvesters about the undeformed state or the static equilibrium.

    The case's beam, harvesters and circuits are linearized (``M dA + C dV + K dX = -b u``) and
    solved for harmonic inputs ``u e^{i omega t}`` at every frequency. The result has dimensions
    ``frequency`` (Hz), ``port`` and, with ``resistances_ohm``, ``resistance`` (ohm; every
    harvester port's resistor is replaced by each value in turn; the case's circuits must all be
    resistors). Complex responses are stored as amplitude and phase: ``voltage_amplitude`` (V per
    m/s^2, or V per N for a tip force), ``voltage_phase_rad``, ``current_amplitude``,
    ``current_phase_rad``, the time-averaged power ``power`` (``Re(v conj(i)) / 2``, W per
    (m/s^2)^2 or per N^2) and its sum over ports ``total_power``, and
    ``tip_displacement_amplitude`` / ``_phase_rad`` (xyz; m per m/s^2 relative to the moving
    root, or m per N). ``optimal_resistance_ohm`` (frequency) is the resistance of the largest
    total power at each frequency (parabola through the three best grid points in log R, log P);
    the attrs ``peak_frequency_hz``, ``peak_total_power`` and ``optimal_resistance_ohm_at_peak``
    give the frequency and resistance of the largest total power over the whole grid.

    Worked example (``piezowing run my_frf.yaml -o frf.nc``, or ``piezowing frf
    qp40n_shaker_25hz_10kohm --from 20 --to 60 --resistances 1e3,1e4,1e5,1e6 -o frf.nc``)::

        analysis:
          kind: frequency_response
          frequency_hz: {start: 20, stop: 60, n: 400, spacing: log}
          input: {kind: base_acceleration, direction: [0, 0, 1]}
          resistances_ohm: [1.0e+3, 1.0e+4, 3.0e+4, 1.0e+5, 1.0e+6]
          about: undeformed

    For a 1 g input multiply voltages by g = 9.80665 m/s^2 and powers by g^2 (the plots show
    |V|/g and P/g^2).
    """

    kind: Literal["frequency_response"] = "frequency_response"
    frequency_hz: FrequencyList = Field(
        ..., description="frequencies (Hz): {start, stop, n, spacing} or a list of at least 2 positive values"
    )
    input: FrequencyInput = Field(
        default_factory=BaseAccelerationInput,
        description="the harmonic input: base_acceleration or tip_force, with its direction",
    )
    resistances_ohm: list[Finite] | None = Field(
        None,
        min_length=1,
        max_length=1000,
        description="load resistances (ohm) that replace every harvester port's resistor in turn (resistor circuits only)",
    )
    about: Literal["undeformed", "static"] = Field(
        "static", description="linearize about the undeformed state or the static equilibrium under the case's loads"
    )

    @field_validator("frequency_hz")
    @classmethod
    def _freqs(cls, v):
        if isinstance(v, list):
            if len(v) < 2:
                raise ValueError(f"give at least 2 frequencies, got {len(v)}")
            if any(not f > 0 for f in v):
                raise ValueError(f"frequencies must be > 0 Hz, got {[f for f in v if not f > 0][:5]}")
            if any(b <= a for a, b in zip(v, v[1:])):
                raise ValueError("frequencies must be strictly increasing")
        return v

    @field_validator("resistances_ohm")
    @classmethod
    def _res(cls, v):
        if v is not None:
            if any(not r > 0 for r in v):
                raise ValueError(f"resistances must be > 0 ohm, got {[r for r in v if not r > 0][:5]}")
            if len(set(v)) != len(v):
                raise ValueError("lists a resistance twice")
        return v

    def frequencies(self):
        """The frequencies (Hz) as a NumPy array."""
        import numpy as np

        if isinstance(self.frequency_hz, FrequencyRange):
            return self.frequency_hz.values()
        return np.asarray(self.frequency_hz, float)


class StepControlOptions(_Strict):
    """Error-controlled time step (dt_s is then the first step)."""

    rtol: float = Field(1e-4, gt=0, lt=1, description="relative local-error tolerance on the coordinates")
    atol_strain: float = Field(1e-7, gt=0, allow_inf_nan=False, description="absolute local-error tolerance on strains")
    dt_min_s: float = Field(1e-7, gt=0, allow_inf_nan=False, description="smallest step (s)")
    dt_max_s: float = Field(1e-1, gt=0, allow_inf_nan=False, description="largest step (s)")
    output_interval_s: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="store the output every this many seconds, interpolated between the accepted steps "
        "(cubic Hermite in the coordinates and rates); none: every accepted step",
    )

    @model_validator(mode="after")
    def _range(self):
        if self.dt_min_s > self.dt_max_s:
            raise ValueError(f"dt_min_s: ({self.dt_min_s}) exceeds dt_max_s ({self.dt_max_s})")
        return self


class SteadyStateOptions(_Strict):
    """Run until a periodic steady state: ``t_end_s`` becomes the longest the run may take.

    After every cycle of ``period_s`` the amplitude of the tip displacement (half its peak-to-peak
    range over the cycle, largest component) and the RMS of each port voltage are compared with
    the previous cycle's. The run stops at the end of the first cycle (at least ``min_cycles``)
    where, for this cycle and the one before, every measure's change, extrapolated geometrically
    to the changes still to come (``d_k / (1 - r)``, ``r = d_k / d_{k-1}``), is below ``tolerance``
    relative to the measure; for fast convergence this is the plain cycle-to-cycle change.
    """

    period_s: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="period of the steady motion (s); default: 1 / frequency of the case's one sine signal",
    )
    tolerance: float = Field(1e-3, gt=0, lt=1, description="relative change of the cycle amplitudes at which to stop")
    min_cycles: int = Field(3, ge=2, le=100000, description="fewest cycles to run before the check may stop the run")


class DynamicAnalysis(_Strict):
    kind: Literal["dynamic"] = "dynamic"
    t_end_s: float = Field(..., gt=0, allow_inf_nan=False, description="end time (s)")
    dt_s: float = Field(..., gt=0, allow_inf_nan=False, description="time step (s)")
    rho_inf: float = Field(0.9, ge=0, le=1, description="generalized-alpha spectral radius at infinite frequency")
    output_every: int = Field(1, ge=1, description="store every n-th step")
    start_from_static: bool = Field(False, description="start from the static equilibrium under the loads at t = 0")
    initial_strain: list[Finite] | None = Field(
        None, description="initial strains, 4 per element (overrides start_from_static)"
    )
    initial_strain_rate: list[Finite] | None = Field(None, description="initial strain rates, 4 per element")
    newton: NewtonSettings = Field(
        default_factory=NewtonSettings,
        description="Newton iteration of the implicit steps (the solver's own settings type)",
    )
    step_control: StepControlOptions | None = Field(
        None,
        description="error-controlled step; the accepted steps are stored, or their interpolation every "
        "step_control.output_interval_s (output_every ignored)",
    )
    steady_state: SteadyStateOptions | None = Field(
        None, description="stop at a periodic steady state (t_end_s is then the longest run); fixed step only"
    )

    @model_validator(mode="after")
    def _steps(self):
        if self.dt_s > self.t_end_s:
            raise ValueError(f"dt_s: ({self.dt_s}) exceeds t_end_s ({self.t_end_s})")
        n = self.t_end_s / self.dt_s
        if n > 5e7:
            raise ValueError(f"t_end_s: t_end_s / dt_s = {n:.3g} steps is more than the 5e7 allowed in one run")
        if self.step_control is None and abs(n - round(n)) > 1e-6 * max(n, 1.0):
            k = math.floor(n)
            raise ValueError(
                f"t_end_s: {self.t_end_s} s is not a whole number of steps dt_s = {self.dt_s} s "
                f"({n:.6g} steps); the fixed-step run ends at a multiple of dt_s: use t_end_s = "
                f"{k * self.dt_s:.12g} or {(k + 1) * self.dt_s:.12g}"
            )
        if self.steady_state is not None and self.step_control is not None:
            raise ValueError("steady_state: the steady-state check needs a fixed step; remove step_control")
        return self


class SpeedRange(_Strict):
    """An evenly spaced speed grid ``start, start + step, ...`` up to ``stop`` (included when on the grid)."""

    start: float = Field(..., ge=0, allow_inf_nan=False, description="first speed (m/s)")
    stop: float = Field(..., gt=0, allow_inf_nan=False, description="last speed (m/s), included when on the grid")
    step: float = Field(..., gt=0, allow_inf_nan=False, description="speed step (m/s)")

    @model_validator(mode="after")
    def _grid(self):
        if not self.stop > self.start:
            raise ValueError(f"stop: ({self.stop}) must exceed start ({self.start})")
        n = math.floor((self.stop - self.start) / self.step + 1e-9) + 1
        if n < 2 or n > 10000:
            raise ValueError(
                f"step: start {self.start}, stop {self.stop}, step {self.step} give {n} speeds; need 2 to 10000"
            )
        return self

    def values(self) -> list[float]:
        n = math.floor((self.stop - self.start) / self.step + 1e-9) + 1
        return [self.start + self.step * k for k in range(n)]


class FlutterAnalysis(_Strict):
    """Eigenvalue sweep over the freestream speed about the static aeroelastic equilibrium at each
    speed (structure, inflow states, circuits as in the case); flutter and divergence speeds
    refined by root finding to ``tolerance_rel`` of the speed. Each speed's equilibrium starts from
    the previous speed's (``continuation``); a speed whose solve fails is recorded
    (``equilibrium_failed``, attrs ``failed_speeds_m_s``, ``failure_reasons``) and the sweep goes
    on. A root is unstable only when its damping ratio is below ``-zeta_tol``."""

    kind: Literal["flutter"] = "flutter"
    speeds_m_s: Union[SpeedRange, list[Finite]] = Field(
        ..., description="speed grid (m/s): {start, stop, step} or a list of increasing speeds (at least 2)"
    )
    density_kg_m3: float | None = Field(
        None, gt=0, allow_inf_nan=False, description="air density of the sweep (default: the aerodynamics section's)"
    )
    altitude_m: float | None = Field(
        None,
        ge=0,
        le=32000,
        allow_inf_nan=False,
        description="ISA altitude for the density of the sweep (default: the aerodynamics section's)",
    )
    tolerance_rel: float = Field(
        1e-3,
        gt=0,
        le=0.1,
        allow_inf_nan=False,
        description="flutter and divergence speeds refined to this fraction of the speed",
    )
    min_frequency_hz: float = Field(
        0.05,
        gt=0,
        allow_inf_nan=False,
        description="roots with |Im lambda| / 2 pi at or below this are non-oscillatory (divergence)",
    )
    zeta_tol: float = Field(
        1e-4,
        ge=0,
        le=0.1,
        allow_inf_nan=False,
        description="near-neutral threshold: a root is unstable only when its damping ratio -Re/|lambda| is "
        "below -zeta_tol (values below 1e-7 act as 1e-7, the round-off floor)",
    )
    continuation: bool = Field(
        True,
        description="start each speed's static equilibrium from the previous speed's converged one (false: "
        "from the undeformed wing)",
    )

    @model_validator(mode="after")
    def _checks(self):
        if self.density_kg_m3 is not None and self.altitude_m is not None:
            raise ValueError("density_kg_m3, altitude_m: give at most one of density_kg_m3 and altitude_m")
        if isinstance(self.speeds_m_s, list):
            v = self.speeds_m_s
            if len(v) < 2 or len(v) > 10000:
                raise ValueError(f"speeds_m_s: {len(v)} speeds; need 2 to 10000")
            if min(v) < 0:
                raise ValueError(f"speeds_m_s: speeds must be >= 0, got {min(v)}")
            if any(b <= a for a, b in zip(v, v[1:])):
                raise ValueError("speeds_m_s: speeds must be strictly increasing")
        return self

    def speeds(self) -> list[float]:
        return self.speeds_m_s.values() if isinstance(self.speeds_m_s, SpeedRange) else list(self.speeds_m_s)

    def density(self) -> float | None:
        """The density the analysis sets (None: the aerodynamics section's)."""
        if self.density_kg_m3 is not None:
            return self.density_kg_m3
        if self.altitude_m is not None:
            from .aero.atmosphere import isa

            return float(isa(self.altitude_m).density_kg_m3)
        return None


#: the parameters of a flutter map: the root angle of attack (replaces the aerodynamics section's),
#: a vertical dead force at the tip (added to the case's point loads) and the air density
FLUTTER_MAP_PARAMETERS = ("root_aoa_deg", "tip_load_N", "density_kg_m3")


class FlutterMapAnalysis(FlutterAnalysis):
    """Flutter boundary in two parameters: one flutter sweep over ``speeds_m_s`` (as the flutter
    analysis) per value of ``parameter``, the first speed of each sweep starting from the
    equilibrium at the previous value's first speed. ``root_aoa_deg`` replaces the aerodynamics
    section's root angle of attack, ``tip_load_N`` adds a vertical dead force (along +z of the
    root frame; negative: downward) at the tip to the case's loads, ``density_kg_m3`` sets the air
    density of the sweeps. A value whose sweep fails at every speed is recorded
    (``sweep_failed``, attrs ``failure_reasons``) and the map goes on. The result has the flutter
    speed and frequency, the flutter mode's own onset and the divergence speed against the
    parameter, and the growth rate ``max_real`` over speed x parameter. Example::

        analysis: {
            kind: flutter_map,
            speeds_m_s: {start: 30, stop: 106, step: 4},
            parameter: root_aoa_deg,
            values: [0, 1, 2, 3],
        }
    """

    kind: Literal["flutter_map"] = "flutter_map"
    parameter: Literal["root_aoa_deg", "tip_load_N", "density_kg_m3"] = Field(
        ...,
        description="the second parameter: root angle of attack (deg), vertical dead tip force (N, along +z) "
        "or air density (kg/m^3)",
    )
    values: list[Finite] = Field(
        ..., description="the parameter's values, strictly increasing or strictly decreasing (1 to 1000)"
    )

    @model_validator(mode="after")
    def _values(self):
        v = self.values
        if len(v) < 1 or len(v) > 1000:
            raise ValueError(f"values: {len(v)} values; need 1 to 1000")
        steps = [b - a for a, b in zip(v, v[1:])]
        if steps and not (all(d > 0 for d in steps) or all(d < 0 for d in steps)):
            raise ValueError("values: the values must be strictly monotone (all increasing or all decreasing)")
        if self.parameter == "root_aoa_deg" and any(abs(x) > 30 for x in v):
            raise ValueError(f"values: angles must be in [-30, 30] deg for parameter root_aoa_deg, got {v}")
        if self.parameter == "density_kg_m3":
            if any(x <= 0 for x in v):
                raise ValueError(f"values: densities must be > 0 for parameter density_kg_m3, got {v}")
            if self.density_kg_m3 is not None or self.altitude_m is not None:
                raise ValueError(
                    "parameter: the map's parameter density_kg_m3 sets the density; remove density_kg_m3 and altitude_m"
                )
        return self


class ContinuationAnalysis(_Strict):
    """Static equilibria traced in a parameter by predictor-corrector continuation (issue 28;
    docs/theory.md, section 11): from the static equilibrium at ``range[0]`` to ``range[1]``,
    with pseudo-arc-length steps through turning points, the step halved after a failed corrector
    and grown after an easy one. The result has the dimension ``point`` with the parameter, tip
    displacement, strains, stability (``stable``, ``min_stiffness_eigenvalue``) and ``dp_ds``;
    attrs ``folds`` and ``stability_changes`` (parameter values), ``complete`` and ``status``
    (where and why it stopped). Example::

        analysis: {kind: continuation, parameter: speed_m_s, range: [20, 90], initial_step: 2}
    """

    kind: Literal["continuation"] = "continuation"
    parameter: Literal["speed_m_s", "density_kg_m3", "root_aoa_deg", "load_factor"] = Field(
        ...,
        description="the parameter traced: flight speed, air density, root angle of attack (replace the "
        "aerodynamics section's) or the load factor (gravity, applied and aerodynamic loads together)",
    )
    range: tuple[Finite, Finite] = Field(
        ..., description="[from, to] in the parameter's units; the trace starts at the static equilibrium at from"
    )
    initial_step: float = Field(..., gt=0, allow_inf_nan=False, description="first step in the parameter's units")
    min_step: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="the trace stops when the step falls below this (default initial_step/1024)",
    )
    max_step: float | None = Field(
        None, gt=0, allow_inf_nan=False, description="largest step (default 10 initial_step)"
    )
    max_points: int = Field(500, ge=2, le=100000, description="at most this many points")
    method: Literal["arclength", "natural"] = Field(
        "arclength",
        description="arclength: pseudo-arc-length corrector (passes folds); natural: at the predicted parameter",
    )
    rtol: float = Field(1e-10, gt=0, lt=1, description="residual tolerance relative to the load vector")

    @model_validator(mode="after")
    def _checks(self):
        a, b = self.range
        if a == b:
            raise ValueError(f"range: from and to must differ, got [{a}, {b}]")
        lo = {
            "speed_m_s": (0.0, None, "speeds must be >= 0 m/s"),
            "density_kg_m3": (1e-300, None, "densities must be > 0"),
            "root_aoa_deg": (-30.0, 30.0, "angles must be in [-30, 30] deg"),
            "load_factor": (0.0, None, "load factors must be >= 0"),
        }[self.parameter]
        for v in (a, b):
            if v < lo[0] or (lo[1] is not None and v > lo[1]):
                raise ValueError(f"range: {lo[2]} for parameter {self.parameter}, got {v}")
        if self.initial_step > abs(b - a):
            raise ValueError(f"initial_step: {self.initial_step} is larger than the range ({abs(b - a)})")
        if self.min_step is not None and self.min_step > self.initial_step:
            raise ValueError(f"min_step: {self.min_step} is larger than initial_step ({self.initial_step})")
        if self.max_step is not None and self.max_step < self.initial_step:
            raise ValueError(f"max_step: {self.max_step} is smaller than initial_step ({self.initial_step})")
        return self


Analysis = Annotated[
    Union[
        StaticAnalysis,
        ModalAnalysis,
        DynamicAnalysis,
        FrequencyResponseAnalysis,
        FlutterAnalysis,
        FlutterMapAnalysis,
        ContinuationAnalysis,
    ],
    Field(discriminator="kind"),
]


# --------------------------------------------------------------------------------------------
# limits
# --------------------------------------------------------------------------------------------
class Limits(_Strict):
    """Limits a static or dynamic run checks its fibre strains and piezoelectric fields against
    (docs/theory.md, "Fibre strains, fields and limits").

    Each limit is a magnitude: a run reports, per limit, the largest ratio of the checked
    quantity to it, where (element, layer) and, in a dynamic run, when it was first exceeded,
    and warns when it was. The strains are the axial fibre strains of the elastic strain
    (eps - eps0) at the extreme fibres: of each piezo layer (its four corners), and of the beam's
    section (the corners of a layup's own layers, or ``beam_fibre_z_m`` / ``beam_fibre_y_m`` on a
    segment given by stiffness and inertia, which has no geometry).
    """

    piezo_max_strain: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="largest allowed |axial strain| at a piezo layer's extreme fibre (1, strain)",
    )
    depolarization_field_V_m: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="largest allowed |electric field| across a piezo layer (V/m): the layer's voltage over its "
        "thickness, checked in either direction (the field against the poling depolarizes)",
    )
    beam_allowable_strain: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="largest allowed |axial strain| at the beam section's extreme fibre (1, strain)",
    )
    beam_fibre_z_m: float | None = Field(
        None,
        gt=0,
        allow_inf_nan=False,
        description="on segments given by stiffness and inertia: distance of the beam's extreme fibres from the "
        "reference axis along w_z (m), fibres at +-beam_fibre_z_m; layup segments use their layers",
    )
    beam_fibre_y_m: float = Field(
        0.0,
        ge=0,
        allow_inf_nan=False,
        description="with beam_fibre_z_m: chordwise distance of the extreme fibres from "
        "the reference axis along w_y (m), fibres at +-beam_fibre_y_m",
    )

    @model_validator(mode="after")
    def _some_limit(self):
        if (
            self.piezo_max_strain is None
            and self.depolarization_field_V_m is None
            and self.beam_allowable_strain is None
        ):
            raise ValueError(
                "limits: state at least one of piezo_max_strain, depolarization_field_V_m and beam_allowable_strain"
            )
        if self.beam_fibre_y_m > 0 and self.beam_fibre_z_m is None:
            raise ValueError("beam_fibre_y_m: give beam_fibre_z_m with it (the fibres are at (+-y, +-z))")
        return self


class Case(_Strict):
    """A complete piezowing case."""

    name: str = Field(..., min_length=1, description="short identifier")
    description: str = Field("", description="free text: source, assumptions")
    assumptions: dict[str, str] = Field(
        default_factory=dict, description="choices the source leaves open, with reasons"
    )
    beam: Beam
    loads: Loads = Field(default_factory=Loads)
    harvesters: list[Harvester] = Field(default_factory=list)
    circuits: list[AnyCircuit] = Field(default_factory=list)
    aerodynamics: Aerodynamics | None = None
    gust: Gust | None = None
    limits: Limits | None = Field(
        None, description="strain and field limits the run checks (static and dynamic analyses)"
    )
    analysis: Analysis

    @model_validator(mode="after")
    def _consistency(self):
        ne = self.beam.n_elements
        n_nodes = 2 * ne + 1
        for i, p in enumerate(self.loads.point):
            if p.node != "tip" and not (0 <= p.node < n_nodes):
                raise ValueError(
                    f"loads.point[{i}].node: {p.node} is outside 0..{n_nodes - 1} (the beam has {n_nodes} nodes)"
                )
        for i, d in enumerate(self.loads.distributed):
            if d.elements != "all":
                bad = [e for e in d.elements if not 0 <= e < ne]
                if bad:
                    raise ValueError(f"loads.distributed[{i}].elements: {bad} outside 0..{ne - 1}")
        names = set()
        for i, h in enumerate(self.harvesters):
            if h.name in names:
                raise ValueError(f"harvesters[{i}].name: {h.name!r} is used twice")
            names.add(h.name)
            if h.elements != "all":
                bad = [e for e in h.elements if not 0 <= e < ne]
                if bad:
                    raise ValueError(f"harvesters[{i}].elements: {bad} outside 0..{ne - 1}")
                if len(set(h.elements)) != len(h.elements):
                    raise ValueError(f"harvesters[{i}].elements: lists an element twice")
            if h.layer_connection == "series":
                # one charge through every layer: equal capacitances (geometry) here, equal
                # couplings (heights and effective poling) when the model is built
                geo = {(l.thickness_m, l.width_m) for l in h.layers}
                if len(geo) > 1:
                    raise ValueError(
                        f"harvesters[{i}].layers: layers wired in series must have equal thickness_m and "
                        f"width_m (equal capacitances), got {sorted(geo)}"
                    )
        used: set[str] = set()
        for i, c in enumerate(self.circuits):
            hs = circuit_harvester_names(c, names)
            if isinstance(c, FullBridgeCircuit) and not hs:
                raise ValueError(
                    f"circuits[{i}].harvesters: the full bridge has no harvester to rectify (the case has none)"
                )
            for hname in hs:
                if hname not in names:
                    raise ValueError(
                        f"circuits[{i}].harvesters: names {hname!r}, which is not a harvester{_did_you_mean(hname, names)}"
                    )
                if hname in used:
                    raise ValueError(
                        f"circuits[{i}].harvesters: harvester {hname!r} is already connected to another circuit"
                    )
                used.add(hname)
        if self.gust is not None and self.aerodynamics is None:
            raise ValueError("gust: a gust needs an aerodynamics section")
        if isinstance(self.gust, ContinuousGust) and self.gust.scale_length_m is None:
            alt = self.gust.altitude_m if self.gust.altitude_m is not None else self.aerodynamics.altitude_m
            if alt is None:
                raise ValueError(
                    "gust.scale_length_m: give scale_length_m or an altitude (gust.altitude_m or aerodynamics.altitude_m)"
                )
            if not alt > 0:
                raise ValueError(
                    "aerodynamics.altitude_m: the gust's scale length from the altitude (seed Eq. 18, "
                    "L_w = H below 304.8 m) vanishes at 0 m; give gust.scale_length_m or gust.altitude_m > 0 "
                    "(the ISA density at 0 m, sea level, is fine)"
                )
        lim = self.limits
        if lim is not None:
            for fld in ("piezo_max_strain", "depolarization_field_V_m"):
                if getattr(lim, fld) is not None and not self.harvesters:
                    raise ValueError(f"limits.{fld}: the case has no harvesters (no piezo layer to check)")
            if lim.beam_allowable_strain is not None and lim.beam_fibre_z_m is None:
                bare = [i for i, sg in enumerate(self.beam.segments) if sg.layup is None]
                if bare:
                    raise ValueError(
                        f"limits.beam_allowable_strain: beam.segments{bare} are given by stiffness and "
                        f"inertia, without the section's geometry: give limits.beam_fibre_z_m (the "
                        f"extreme fibre's distance from the reference axis)"
                    )
        nets = [(i, c) for i, c in enumerate(self.circuits) if not isinstance(c, Circuit)]
        if (
            nets
            and self.analysis.kind == "dynamic"
            and self.analysis.start_from_static
            and self.analysis.initial_strain is None
        ):
            raise ValueError(
                f"analysis.start_from_static: the static solver does not take circuit networks "
                f"(circuits[{nets[0][0]}], kind {nets[0][1].kind}); start from rest or from initial_strain"
            )
        if nets and self.analysis.kind != "dynamic":
            i, c = nets[0]
            net = c if isinstance(c, NetworkCircuit) else c.network(list(names))
            # a switch first: the element that makes the circuit time-variant
            nl = sorted(
                [(j, el) for j, el in enumerate(net.elements) if el.is_nonlinear()],
                key=lambda je: je[1].kind != "switch",
            )
            if nl:
                j, el = nl[0]
                where = (
                    f"circuits[{i}].elements[{j}] ({el.name!r}, a {el.kind})"
                    if isinstance(c, NetworkCircuit)
                    else f"circuits[{i}] (a {c.kind}: its {el.kind} {el.name!r})"
                )
                raise ValueError(
                    f"analysis.kind: a {self.analysis.kind} analysis linearizes the model about an "
                    f"equilibrium, and {where} has a current that is not linear in its voltage (it "
                    f"switches); run a dynamic analysis (kind: dynamic), or replace the circuit by a "
                    f"resistor for this analysis"
                )
            raise ValueError(
                f"analysis.kind: a {self.analysis.kind} analysis does not take circuit networks yet "
                f"(circuits[{i}], kind {c.kind}); run a dynamic analysis"
            )
        if self.analysis.kind in ("flutter", "flutter_map") and self.aerodynamics is None:
            raise ValueError(
                f"analysis: a {self.analysis.kind} analysis needs an aerodynamics section (speed_m_s, chord_m, ...)"
            )
        if self.analysis.kind == "dynamic":
            for fld in ("initial_strain", "initial_strain_rate"):
                val = getattr(self.analysis, fld)
                if val is not None and len(val) != 4 * ne:
                    raise ValueError(f"analysis.{fld}: {fld} has {len(val)} entries; expected 4 per element = {4 * ne}")
            ss = self.analysis.steady_state
            if ss is not None and ss.period_s is None:
                freqs = sorted(set(sine_frequencies_hz(self)))
                if len(freqs) != 1 or not freqs[0] > 0:
                    found = f"sine signals of {', '.join(f'{f:g}' for f in freqs)} Hz" if freqs else "no sine signal"
                    raise ValueError(
                        f"analysis.steady_state.period_s: give the period: the case has {found}, not one "
                        f"sine signal to take it from"
                    )
        return self

    @model_validator(mode="after")
    def _frequency_response_inputs(self):
        if self.analysis.kind == "frequency_response":
            check_frequency_response_case(self)
        return self


def check_frequency_response_case(case: "Case") -> None:
    """The cross-field checks of a frequency-response analysis (``ValueError`` naming the field)."""
    an = case.analysis
    if not case.harvesters:
        raise ValueError("analysis.kind: a frequency response needs harvesters (the case has none)")
    if an.resistances_ohm is not None:
        if not case.circuits:
            raise ValueError(
                "analysis.resistances_ohm: the case has no circuits; resistances replace the "
                "resistors of resistor circuits (add a circuit of kind 'resistor')"
            )
        bad = [f"circuits[{i}] ({c.kind})" for i, c in enumerate(case.circuits) if c.kind != "resistor"]
        if bad:
            raise ValueError(
                f"analysis.resistances_ohm: resistances replace the circuits' resistors, but "
                f"{', '.join(bad)} {'is' if len(bad) == 1 else 'are'} not a resistor"
            )


def sine_frequencies_hz(case: "Case") -> list[float]:
    """Frequencies (Hz) of the case's sine time functions: loads, base excitation, prescribed voltages."""
    funcs = [p.time for p in case.loads.point] + [d.time for d in case.loads.distributed]
    if case.loads.base_excitation is not None:
        funcs.append(case.loads.base_excitation.acceleration_m_s2)
    funcs += [getattr(c, "voltage_V", None) for c in case.circuits]
    funcs += [el.current_A for c in case.circuits if isinstance(c, NetworkCircuit) for el in c.elements]
    return [f.frequency_Hz for f in funcs if isinstance(f, SineTime) and f.amplitude != 0.0]


def steady_state_period_s(case: "Case") -> float:
    """The period of ``case.analysis.steady_state``: given, or that of the case's one sine signal."""
    ss = case.analysis.steady_state
    if ss.period_s is not None:
        return float(ss.period_s)
    return 1.0 / sine_frequencies_hz(case)[0]


class CaseError(ValueError):
    """A case file that cannot be used: the message names the field and the reason."""


#: Deepest nesting of mappings and lists accepted in a case (the schema itself needs 6 levels).
MAX_NESTING_DEPTH = 32
#: Most values (mapping entries, list items and scalars, aliases expanded) accepted in a case.
MAX_CASE_ITEMS = 10_000_000


def _closest(word: object, candidates, cutoff: float = 0.6) -> str | None:
    """The candidate closest to ``word`` (difflib ratio >= ``cutoff``), or None."""
    if not isinstance(word, str):
        return None
    match = difflib.get_close_matches(word, list(candidates), n=1, cutoff=cutoff)
    return match[0] if match else None


def _did_you_mean(word: object, candidates) -> str:
    """`` (did you mean 'x'?)`` for the closest candidate, or an empty string."""
    best = _closest(word, candidates)
    return f" (did you mean {best!r}?)" if best is not None else ""


def _unwrap(tp):
    """Strip ``Annotated`` and ``None`` from a field annotation; a union gives the tuple of its members."""
    while True:
        if get_origin(tp) is Annotated:
            tp = get_args(tp)[0]
            continue
        if get_origin(tp) in (Union, types.UnionType):
            members = [m for m in get_args(tp) if m is not type(None)]
            if len(members) == 1:
                tp = members[0]
                continue
            out: list = []
            for m in members:
                u = _unwrap(m)
                out.extend(u if isinstance(u, tuple) else [u])
            return tuple(out)
        return tp


def _is_model(tp) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _model_at(loc: tuple, root: type[BaseModel] | None = None) -> type[BaseModel] | None:
    """The model class that holds the field at ``loc`` (a pydantic error location) in a :class:`Case`
    (or in the model ``root``, e.g. a design study).

    Walks the fields of :class:`Case` along ``loc``: a str enters a field (or, in a
    discriminated union, selects the member whose ``kind`` is that tag, as pydantic's
    locations do), an int enters a list item. None when the walk leaves the models.
    """
    tp = Case if root is None else root
    for part in loc:
        tp = _unwrap(tp)
        if isinstance(tp, tuple):  # a union: the part is a tag, or a field of one member
            models = [m for m in tp if _is_model(m)]
            tagged = [m for m in models if "kind" in m.model_fields and m.model_fields["kind"].default == part]
            if tagged:
                tp = tagged[0]
                continue
            holders = [m for m in models if part in m.model_fields]
            if not holders:
                return None
            tp = holders[0]
        if isinstance(part, int):
            if get_origin(tp) in (list, tuple):
                tp = get_args(tp)[0]
                continue
            return None
        if _is_model(tp) and part in tp.model_fields:
            tp = tp.model_fields[part].annotation
        elif get_origin(tp) is dict:
            tp = get_args(tp)[1]
        else:
            return None
    tp = _unwrap(tp)
    return tp if _is_model(tp) else None


def _suggestion(e: dict, root: type[BaseModel] | None = None) -> str:
    """A close-name hint for an unknown key or an unknown ``kind`` tag; empty if there is none."""
    loc = tuple(e["loc"])
    if e["type"] == "extra_forbidden" and loc:
        holder = _model_at(loc[:-1], root)
        if holder is not None:
            return _did_you_mean(loc[-1], holder.model_fields)
    if e["type"] == "union_tag_invalid":
        ctx = e.get("ctx") or {}
        tags = re.findall(r"'([^']*)'", str(ctx.get("expected_tags", "")))
        return _did_you_mean(ctx.get("tag"), tags)
    return ""


def format_validation_error(err: ValidationError, root: type[BaseModel] | None = None) -> str:
    """One line per error: the field path, pydantic's reason and, for a mistyped name, the closest valid one
    (``root``: the validated model, a :class:`Case` by default)."""
    lines = []
    for e in err.errors():
        loc = [str(p) for p in e["loc"]]
        msg = e["msg"]
        m = _FIELD_PREFIX.match(msg) if e["type"] == "value_error" else None
        if m:
            # a cross-field check of a model names its fields first ("fld: reason", or
            # "a, b: reason"): they extend the model's location
            fields = [f.strip() for f in m.group(1).split(",")]
            where = ", ".join(".".join(loc + [f]) for f in fields)
            lines.append(f"{where}: {m.group(2)}")
            continue
        lines.append(f"{'.'.join(loc) or '(case)'}: {msg}{_suggestion(e, root)}")
    return "\n".join(lines)


#: a validator's message that starts with the fields it is about: "Value error, a.b: reason"
_FIELD_PREFIX = re.compile(r"^Value error, ([A-Za-z_][\w.\[\]]*(?:, [A-Za-z_][\w.\[\]]*)*): (.*)$", re.S)


BUILTIN_DIR = Path(__file__).parent / "cases"


def builtin_cases() -> dict[str, Path]:
    """Built-in case names mapped to their files."""
    return {p.stem: p for p in sorted(BUILTIN_DIR.glob("*.yaml"))}


def _unknown_builtin(name: str, builtins) -> str:
    return f"no built-in case named {name!r}{_did_you_mean(name, builtins)}; built-in cases: {', '.join(builtins)}"


def builtin_case_text(name: str) -> str:
    """The YAML text of the built-in case ``name``, as stored (comments kept).

    Raises :class:`CaseError` naming the closest built-in case for an unknown name.
    """
    builtins = builtin_cases()
    if name not in builtins:
        raise CaseError(_unknown_builtin(name, builtins))
    return builtins[name].read_text()


def _check_nesting(data: object, where: str) -> None:
    """Reject data nested deeper than :data:`MAX_NESTING_DEPTH`, cyclic, or larger than :data:`MAX_CASE_ITEMS`.

    Iterative (no recursion), so any depth is safe to inspect. Values shared through YAML
    aliases are visited once but counted at their expanded size, which is what validation sees.
    """
    done: dict[int, int] = {}  # id(container) -> expanded size
    on_path: set[int] = set()
    stack: list[tuple[object, bool]] = [(data, False)]
    while stack:
        obj, finished = stack.pop()
        children = list(obj.values()) if isinstance(obj, dict) else obj
        if finished:
            size = 1 + sum(done.get(id(c), 1) for c in children)
            if size > MAX_CASE_ITEMS:
                raise CaseError(f"{where}: more than {MAX_CASE_ITEMS} values (YAML aliases expanded)")
            done[id(obj)] = size
            on_path.discard(id(obj))
            continue
        if id(obj) in done:
            continue
        if id(obj) in on_path:
            raise CaseError(f"{where}: a YAML alias refers to a mapping or list that contains it")
        if len(on_path) >= MAX_NESTING_DEPTH:
            raise CaseError(f"{where}: mappings and lists nested deeper than {MAX_NESTING_DEPTH} levels")
        on_path.add(id(obj))
        stack.append((obj, True))
        stack.extend((c, False) for c in children if isinstance(c, (dict, list)) and id(c) not in done)


def case_from_dict(data: dict) -> Case:
    """Validate a dict of case fields; :class:`CaseError` lists every problem with its field path."""
    if not isinstance(data, dict):
        raise CaseError(f"a case must be a mapping of case fields, got {type(data).__name__}")
    _check_nesting(data, "case")
    try:
        return Case.model_validate(data)
    except ValidationError as err:
        raise CaseError(format_validation_error(err)) from None
    except RecursionError:
        raise CaseError("case: nested too deeply to validate") from None


def revalidate(case: Case) -> Case:
    """Validate ``case`` again, as if it were read from a file.

    ``Case.model_copy(update=...)`` and ``model_construct`` skip validation, so a case modified
    through the Python API can hold values a case file could not (a string time step, an
    infinite end time); the solvers must not see them. Raises :class:`CaseError`.
    """
    if not isinstance(case, Case):
        raise TypeError(f"expected a piezowing Case, got {type(case).__name__}")
    try:
        data = case.model_dump(warnings=False)
    except RecursionError:
        raise CaseError("case: nested too deeply to validate") from None
    return case_from_dict(data)


class _CaseLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` (plain data only, no Python tags) that rejects duplicate keys and deep nesting."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        # the composer recurses once per level: stop at a depth limit with the line, before
        # Python's recursion limit
        self._depth += 1
        try:
            if self._depth > MAX_NESTING_DEPTH + 1:
                raise yaml.composer.ComposerError(
                    None,
                    None,
                    f"mappings and lists nested deeper than {MAX_NESTING_DEPTH} levels",
                    self.peek_event().start_mark,
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            first: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # '<<' merge keys may be overridden, as YAML allows
                key = self.construct_object(key_node, deep=deep)
                try:
                    seen = first.get(key)
                except TypeError:
                    continue  # unhashable key: SafeConstructor reports it
                if seen is not None:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping",
                        node.start_mark,
                        f"duplicate key {key!r} (first given on line {seen.line + 1})",
                        key_node.start_mark,
                    )
                first[key] = key_node.start_mark
        return super().construct_mapping(node, deep=deep)


def _yaml_error_message(err: yaml.YAMLError) -> str:
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None)
    if mark is not None and problem:
        return f"line {mark.line + 1}, column {mark.column + 1}: {problem}"
    return str(err)


def parse_case_yaml(text: str, where: str = "case") -> object:
    """Parse case YAML safely: duplicate keys, deep nesting and invalid YAML are :class:`CaseError`."""
    try:
        return yaml.load(text, Loader=_CaseLoader)  # noqa: S506 (_CaseLoader is a SafeLoader)
    except yaml.YAMLError as err:
        raise CaseError(f"{where}: not valid YAML: {_yaml_error_message(err)}") from None
    except RecursionError:
        raise CaseError(f"{where}: mappings and lists nested too deeply") from None


def load_case(source: str | Path | dict) -> Case:
    """Load a case from a YAML path, a built-in case name, or a dict."""
    if isinstance(source, dict):
        return case_from_dict(source)
    if not isinstance(source, (str, Path)):
        raise TypeError(f"a case source is a path, a built-in case name or a dict, got {type(source).__name__}")
    src = str(source)
    builtins = builtin_cases()
    if src in builtins:
        path = builtins[src]
    else:
        path = Path(src)
        if not path.exists():
            raise CaseError(f"case {src!r}: no such file, and {_unknown_builtin(src, builtins)}")
    data = parse_case_yaml(path.read_text(), str(path))
    if not isinstance(data, dict):
        raise CaseError(f"{path}: the top level must be a mapping of case fields")
    return case_from_dict(data)


#: YAML text of recently written cases, by their JSON text (a sweep writes the same case, or a
#: few, over and over; the YAML representer costs ~1 ms a case)
_YAML_TEXT: dict = {}


def case_to_yaml(case: Case) -> str:
    """The case as YAML text, every field in the schema's order (a result's ``case_yaml`` attribute)."""
    data = case.model_dump(mode="json")
    key = json.dumps(data)
    text = _YAML_TEXT.get(key)
    if text is None:
        # libyaml's emitter where PyYAML has it (the same text, a few times faster)
        dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
        text = yaml.dump(data, Dumper=dumper, sort_keys=False)
        if len(_YAML_TEXT) >= 16:
            _YAML_TEXT.clear()
        _YAML_TEXT[key] = text
    return text
