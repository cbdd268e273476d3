"""LIGGGHTS input files of a stalk model: the `read_data` file (atoms of the stalk and of the
plate, supports or tools beside it, bonds and bond coefficients) and `fix rigid`'s body file for
rigid slices.  Split from geometry/stalk.py, which builds the models; this module only writes them."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from bionic.geometry.stalk import StalkModel, machine_independent, machine_independent_positions


@dataclass(frozen=True)
class ExtraAtom:
    """A sphere that is not part of the stalk (bump of a plate, support, indenter)."""

    type: int
    molecule: int
    position_m: tuple[float, float, float]
    diameter_m: float
    density_kg_per_m3: float


def _num(value: float) -> str:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"non-finite number {value} in a data file")
    return repr(value)


def stalk_data_file(
    model: StalkModel,
    box_m: tuple[float, float, float, float, float, float],
    n_atom_types: int,
    stalk_type: int = 1,
    stalk_molecule: int = 1,
    extra_atoms: Sequence[ExtraAtom] = (),
    anchor_type: int | None = None,
) -> str:
    """A `read_data` file for ``atom_style hybrid granular molecular`` (Atoms: id type x y z
    diameter density molID) with Bonds and Bond Coeffs (``bond_style harmonic`` must be set
    before `read_data`).  Stalk atoms get ids 1..N in model order, extra atoms follow.
    Every atom must lie inside the box (the engine silently drops atoms outside it).

    Rigid slices: slice s is molecule ``stalk_molecule + s`` (one rigid body each; the caller
    keeps the other molecules' ids clear of them) and the anchors are of ``anchor_type``."""
    xlo, xhi, ylo, yhi, zlo, zhi = (float(v) for v in box_m)
    if not (xlo < xhi and ylo < yhi and zlo < zhi):
        raise ValueError(f"box {box_m}: each lower bound must be below the upper bound")
    if model.rigid is not None:
        if anchor_type is None:
            raise ValueError("a model of rigid slices needs an anchor_type")
        stalk_types = np.where(model.rigid.anchor_of_atom, anchor_type, stalk_type).tolist()
        stalk_mols = (stalk_molecule + model.slice_of_atom).tolist()
    else:
        stalk_types = [stalk_type] * model.n_atoms
        stalk_mols = [stalk_molecule] * model.n_atoms
    types = [*stalk_types, *(e.type for e in extra_atoms)]
    if min(types) < 1 or max(types) > n_atom_types:
        raise ValueError(f"atom types {sorted(set(types))}: must be within 1..{n_atom_types}")
    # one array of every atom's x y z diameter density (plain floats below: the same repr as _num)
    values = np.vstack(
        [
            np.column_stack([model.positions_m, model.diameters_m, model.densities_kg_per_m3]).astype(float),
            np.array([[*e.position_m, e.diameter_m, e.density_kg_per_m3] for e in extra_atoms], dtype=float).reshape(
                -1, 5
            ),
        ]
    )
    values[:, :3] = machine_independent_positions(values[:, :3])  # the bumps' too (see the model's)
    type_mol = list(zip(stalk_types, stalk_mols)) + [(e.type, e.molecule) for e in extra_atoms]
    if not np.isfinite(values).all():
        raise ValueError(f"non-finite number {values[~np.isfinite(values)][0]} in a data file")
    pos = values[:, :3]
    inside = (
        (pos[:, 0] > xlo)
        & (pos[:, 0] < xhi)
        & (pos[:, 1] > ylo)
        & (pos[:, 1] < yhi)
        & (pos[:, 2] > zlo)
        & (pos[:, 2] < zhi)
    )
    if not inside.all():
        first = int(np.flatnonzero(~inside)[0])
        raise ValueError(f"atom {first + 1} at {pos[first].tolist()} lies outside the box {box_m}")
    lines = [
        "LIGGGHTS data file written by bionic (bonded-sphere stalk)",
        "",
        f"{len(values)} atoms",
        f"{len(model.bonds)} bonds",
        f"{n_atom_types} atom types",
        f"{len(model.bond_coeffs)} bond types",
        "",
        f"{_num(xlo)} {_num(xhi)} xlo xhi",
        f"{_num(ylo)} {_num(yhi)} ylo yhi",
        f"{_num(zlo)} {_num(zhi)} zlo zhi",
        "",
        "Bond Coeffs",
        "",
    ]
    lines += [f"{t} {_num(k)} {_num(r0)}" for t, (k, r0) in enumerate(model.bond_coeffs, start=1)]
    lines += ["", "Atoms", ""]
    lines += [
        f"{index} {atype} {x!r} {y!r} {z!r} {d!r} {rho!r} {mol}"
        for index, ((atype, mol), (x, y, z, d, rho)) in enumerate(zip(type_mol, values.tolist()), start=1)
    ]
    lines += ["", "Bonds", ""]
    lines += [
        f"{index} {int(btype)} {int(i) + 1} {int(j) + 1}"
        for index, (btype, i, j) in enumerate(np.asarray(model.bonds).reshape(-1, 3).tolist(), start=1)
    ]
    return "\n".join(lines) + "\n"


def rigid_body_file(model: StalkModel, first_molecule: int) -> str:
    """The ``infile`` of `fix rigid molecule` for rigid slices: per body (molecule
    ``first_molecule + s``) its mass, mass centre and the 6 moments of inertia in the global
    frame (ixx iyy izz ixy ixz iyz), so every slice has a cylinder slice's inertia rather than
    the sum of its overlapping spheres' (fix_rigid.txt: overlaps are ignored otherwise)."""
    if model.rigid is None:
        raise ValueError("a rigid-body file needs a model of rigid slices")
    tensor = model.rigid.inertia_tensor_kg_m2(model.axis_direction)
    inertia = [
        machine_independent(v)
        for v in (tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2])
    ]
    mass = machine_independent(float(model.masses_kg().sum()) / model.n_slices)
    lines = ["# rigid slices of the stalk: ID mass xcm ycm zcm ixx iyy izz ixy ixz iyz (written by bionic)"]
    lines.append(str(model.n_slices))
    for s, centre in enumerate(model.slice_centres_m()):
        values = " ".join(_num(v) for v in (mass, *centre, *inertia))
        lines.append(f"{first_molecule + s} {values}")
    return "\n".join(lines) + "\n"
