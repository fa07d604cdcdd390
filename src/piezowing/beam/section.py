"""Cross-section data of the strain-based beam (docs/theory.md)."""

from __future__ import annotations

import numpy as np


def sectional_mass_matrix(mass_per_length_kg_m: float, cg_y_m: float = 0.0, cg_z_m: float = 0.0,
                          Ixx_kg_m: float = 0.0, Iyy_kg_m: float = 0.0, Izz_kg_m: float = 0.0,
                          Iyz_kg_m: float = 0.0) -> np.ndarray:
    """The 4x4 ``M_s = int [1, x, y, z]^T [1, x, y, z] dm`` per unit length.

    ``Ixx, Iyy, Izz`` are the sectional mass moments of inertia per unit length about the local
    axes (torsion, flat bending, chordwise bending); the second moments follow from
    ``J = tr(I)/2 * 1 - I``, i.e. ``int x^2 = (Iyy + Izz - Ixx)/2`` etc. ``Iyz`` is the product of
    inertia ``int y z dm``. Offsets of the centre of mass are along ``w_y`` and ``w_z``.
    """
    m = float(mass_per_length_kg_m)
    if m <= 0:
        raise ValueError(f"mass_per_length_kg_m must be positive, got {m}")
    jxx = 0.5 * (Iyy_kg_m + Izz_kg_m - Ixx_kg_m)
    jyy = 0.5 * (Ixx_kg_m + Izz_kg_m - Iyy_kg_m)
    jzz = 0.5 * (Ixx_kg_m + Iyy_kg_m - Izz_kg_m)
    tol = 1e-12 * max(Ixx_kg_m, Iyy_kg_m, Izz_kg_m, 1e-30)
    for name, val in (("int x^2 dm", jxx), ("int y^2 dm", jyy), ("int z^2 dm", jzz)):
        if val < -tol:
            raise ValueError(
                f"inertias Ixx={Ixx_kg_m}, Iyy={Iyy_kg_m}, Izz={Izz_kg_m} violate the triangle inequality "
                f"({name} = {val:.3e} < 0)")
    Ms = np.zeros((4, 4))
    Ms[0, 0] = m
    Ms[0, 2] = Ms[2, 0] = m * cg_y_m
    Ms[0, 3] = Ms[3, 0] = m * cg_z_m
    Ms[1, 1] = max(jxx, 0.0)
    Ms[2, 2] = max(jyy, 0.0)
    Ms[3, 3] = max(jzz, 0.0)
    Ms[2, 3] = Ms[3, 2] = Iyz_kg_m
    return Ms


def rotation_matrix(sweep_rad: float = 0.0, dihedral_rad: float = 0.0, twist_rad: float = 0.0) -> np.ndarray:
    """Joint rotation Q (rows = new frame vectors in the old frame).

    Applied in the order twist (about w_x), dihedral (about w_y... positive tip up) and sweep
    (about w_z, positive aft, i.e. away from the leading edge w_y).
    """
    def rx(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])

    def ry(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])

    def rz(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])

    # dihedral: rotate w_x toward +w_z (negative rotation about w_y); sweep: w_x toward -w_y
    return rx(twist_rad) @ ry(dihedral_rad) @ rz(-sweep_rad)
