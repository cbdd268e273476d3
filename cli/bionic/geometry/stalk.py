"""The flexible rice stalk as a triangulated multi-strand truss of bonded spheres.

The Debian LIGGGHTS has harmonic (central) bonds only, and a single chain of spheres has no
bending stiffness.  The stalk is therefore a truss:

* ``n`` outer strands on a circle of radius ``r_c = (d - d_s) / 2`` (spheres tangent to the
  outer diameter ``d``), optionally a core strand on the axis;
* slices every ``a`` (the slice spacing, below the sphere diameter: spheres overlap so the stalk
  is a smooth cylinder to a plate);
* axial springs along every strand, in-section springs (chords between neighbouring strands,
  spokes to the core) that keep the cross-section, and crossed face diagonals between
  neighbouring strands of neighbouring slices that carry shear.

The EDEM-style bond (normal / tangential stiffness per unit area ``k_n``, ``k_t`` [N/m^3] and
bond radius ``R_b``) is mapped to spring constants so that the truss has the bending stiffness
``EI``, the shear stiffness ``GA`` and, where the geometry allows, the axial stiffness ``EA`` of
a parallel-bonded chain with the same bond and the same slice spacing::

    EI = k_n I_b a,   EA = k_n A_b a,   GA = k_t A_b a

(``I_b``, ``A_b`` of the bond disk, or of the annulus for a hollow stalk).  For affine
deformation (plane sections, rigid cross-section) a spring of constant ``k`` whose axial
projection is ``a`` and whose length is ``l`` contributes ``a k (a/l)^2 z^2`` to ``EI`` (``z``:
its midpoint's distance from the bending axis) and ``a k (a/l)^2`` to ``EA``; a diagonal with
in-section projection ``c`` contributes ``a k (t.c)^2 / l^2`` to ``GA``.  Summing over a regular
n-gon (n >= 3 is isotropic) gives, with ``l`` the diagonal length and ``r_m = r_c cos(pi/n)``::

    GA = a k_d n c^2 / l^2
    EI = a [k_ax n r_c^2 / 2 + k_d (a/l)^2 n r_m^2]
    EA = a [n k_ax + k_core + 2 n k_d (a/l)^2]

solved in that order for ``k_d``, ``k_ax`` and ``k_core``.  The in-section springs are not
rigid, so the sections relax (the diagonals pull them in); a periodic one-slice homogenisation
(:func:`cell_stiffness`) computes the truss's exact linear EI, EA, GA and a few fixed-point steps
correct ``k_d``, ``k_ax`` (and ``k_core``) until EI and GA equal the targets.  When ``EA`` cannot
be matched (the outer strands and diagonals alone are already stiffer axially than the bond:
strand radius below about ``R_b / sqrt(2)`` for a solid bond), the core (if any) keeps a small
stiffness and the achieved ratio is reported in :class:`TrussSprings` (``EA_ratio``, ``notes``).
The full derivation is in docs/stalk-model.md.

LAMMPS ``bond_style harmonic`` has energy ``K (r - r0)^2``: the spring constant is ``2 K``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from bionic.errors import StudyError
from bionic.study.stalk import StalkSection
from bionic.units import MM

#: significant digits kept of a model constant that linear algebra derives (springs, stable
#: timestep): the BLAS kernel a CPU selects moves the last bit or two (seen: OpenBLAS's SkylakeX
#: vs Zen kernels), and these numbers reach the deck, so unrounded they would give the same study
#: a different run folder on another machine.  10 digits: far below any physical precision, and a
#: value within 2 ulp of a rounding boundary (probability ~1e-6 per value) is the only way left.
MODEL_DIGITS = 10


def machine_independent(value: float) -> float:
    """``value`` rounded to MODEL_DIGITS significant digits (identity across CPUs; see above)."""
    value = float(value)
    if not math.isfinite(value) or value == 0.0:
        return value
    return float(f"{value:.{MODEL_DIGITS - 1}e}")


#: positions are kept to a picometre for the same reason (rotations are matrix products, the
#: lattice's trigonometry is vectorised by CPU: both move the last bits of a coordinate)
POSITION_DECIMALS_M = 12


def machine_independent_positions(positions_m: np.ndarray) -> np.ndarray:
    """Coordinates rounded to 1e-12 m (``+ 0.0`` turns a rounded -0.0 into 0.0)."""
    return np.round(np.asarray(positions_m, dtype=float), POSITION_DECIMALS_M) + 0.0


#: Axial stiffness of the core strand when the axial stiffness cannot be matched, and of the core
#: ties (core to outer strands of the next slice), as a fraction of the outer axial spring.
CORE_FLOOR_FRACTION = 0.05
#: In-section springs (chords, spokes) as a multiple of the stiffest axial/diagonal spring: stiff
#: enough that the cross-section stays rigid (the derivation assumes it), see docs/stalk-model.md.
SECTION_STIFFNESS_FACTOR = 1.0

BOND_KINDS = ("axial", "core_axial", "chord", "chord2", "spoke", "core_tie", "diagonal")


# --------------------------------------------------------------------------------------------
# cross-section properties
# --------------------------------------------------------------------------------------------


def bond_section(stalk: StalkSection) -> tuple[float, float]:
    """(A_b [m^2], I_b [m^4]) of the bond: the disk of radius R_b, or for a hollow stalk the
    annulus of outer radius R_b and wall w."""
    r_out = stalk.bond.radius_mm * MM
    if stalk.section == "hollow":
        r_in = r_out - stalk.wall_thickness_mm * MM
        if r_in <= 0:
            raise StudyError(
                f"stalk.bond.radius_mm = {stalk.bond.radius_mm}: a hollow bond needs a radius above "
                f"the wall thickness ({stalk.wall_thickness_mm} mm)"
            )
    else:
        r_in = 0.0
    area = math.pi * (r_out**2 - r_in**2)
    second_moment = math.pi / 4.0 * (r_out**4 - r_in**4)
    return area, second_moment


def stalk_area_m2(stalk: StalkSection, section: str | None = None) -> float:
    """Cross-section area of the real stalk (solid disk of diameter d, or the annulus d, w)."""
    d = stalk.outer_diameter_mm * MM
    kind = section or stalk.section
    inner = d - 2 * stalk.wall_thickness_mm * MM if kind == "hollow" else 0.0
    return math.pi / 4.0 * (d**2 - inner**2)


def second_moment_m4(stalk: StalkSection, section: str | None = None) -> float:
    """I of the stalk's section: pi d^4 / 64 (solid) or pi/64 [d^4 - (d - 2w)^4] (hollow, paper Eq. 2)."""
    d = stalk.outer_diameter_mm * MM
    kind = section or stalk.section
    inner = d - 2 * stalk.wall_thickness_mm * MM if kind == "hollow" else 0.0
    return math.pi / 64.0 * (d**4 - inner**4)


def mass_per_length_kg_per_m(stalk: StalkSection) -> float:
    """Real mass per length: density times the model section's area (solid or hollow)."""
    return stalk.density_kg_per_m3 * stalk_area_m2(stalk)


def equivalent_modulus_Pa(stalk: StalkSection, modulus_section: str = "solid") -> float:
    """E_eq = EI_target / I: the modulus Eq. (2) gives for the ideal bonded chain.

    For a solid bond of radius R_b and a solid section: E_eq = k_n a (2 R_b / d)^4.  It depends
    on the slice spacing a: a calibration belongs to a discretisation (as in EDEM/PFC).
    """
    _, i_b = bond_section(stalk)
    ei = stalk.bond.normal_stiffness_N_per_m3 * i_b * stalk.slice_spacing_mm * MM
    return ei / second_moment_m4(stalk, modulus_section)


# --------------------------------------------------------------------------------------------
# spring constants of the truss
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TrussSprings:
    """Derived spring constants (N/m, spring constant = 2 K of LAMMPS harmonic), the stiffness
    targets of the equivalent parallel-bonded chain and what the truss achieves."""

    strands: int
    core: bool
    slice_spacing_m: float
    strand_radius_m: float
    chord_m: float
    diagonal_m: float
    k_axial_N_per_m: float
    k_core_N_per_m: float
    k_chord_N_per_m: float
    k_spoke_N_per_m: float
    k_core_tie_N_per_m: float
    k_diagonal_N_per_m: float
    bond_area_m2: float
    bond_second_moment_m4: float
    EI_target_N_m2: float
    EA_target_N: float
    GA_target_N: float
    EI_truss_N_m2: float
    EA_truss_N: float
    GA_truss_N: float
    EA_matched: bool
    rigid_section: dict[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        # every derived constant machine-independent (they come out of linear algebra)
        for name, value in asdict(self).items():
            if isinstance(value, float):
                object.__setattr__(self, name, machine_independent(value))
        object.__setattr__(self, "rigid_section", {k: machine_independent(v) for k, v in self.rigid_section.items()})

    @property
    def EI_ratio(self) -> float:
        return self.EI_truss_N_m2 / self.EI_target_N_m2

    @property
    def EA_ratio(self) -> float:
        return self.EA_truss_N / self.EA_target_N

    @property
    def GA_ratio(self) -> float:
        return self.GA_truss_N / self.GA_target_N

    @property
    def strand_radius_for_EA_m(self) -> float:
        """Outer-strand radius at which the outer strands alone would carry exactly EA
        (ignoring the diagonals' axial share): r_c^2 = 2 EI / EA."""
        return math.sqrt(2.0 * self.EI_target_N_m2 / self.EA_target_N)

    def as_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["notes"] = list(self.notes)
        out.update(
            EI_ratio=self.EI_ratio,
            EA_ratio=self.EA_ratio,
            GA_ratio=self.GA_ratio,
            strand_radius_for_EA_m=self.strand_radius_for_EA_m,
        )
        return out


@dataclass(frozen=True)
class SectionTopology:
    """One slice of the truss: node positions in the section (y, z), their strand numbers and
    the bond templates (kind, local node i, local node j, slice shift 0 or 1)."""

    nodes_yz: np.ndarray
    strands: np.ndarray
    bonds: tuple[tuple[str, int, int, int], ...]
    rest_lengths_m: dict[str, float]


def section_topology(n: int, core: bool, r_c: float, a: float) -> SectionTopology:
    """Node layout and bonds of one slice (core first, then the outer strands counter-clockwise;
    the section rests on a flat side: strands 1 and n are the lowest, symmetric about y = 0).
    For n >= 4 without a core, second-neighbour chords keep the polygon rigid."""
    angles = -math.pi / 2 + math.pi / n + 2 * math.pi * np.arange(n) / n
    ring = np.column_stack([r_c * np.cos(angles), r_c * np.sin(angles)])
    nodes = np.vstack([[0.0, 0.0], ring]) if core else ring
    strands = np.arange(0 if core else 1, n + 1)
    off = 1 if core else 0
    chord = 2 * r_c * math.sin(math.pi / n)
    lengths = {"axial": a, "chord": chord, "diagonal": math.hypot(a, chord)}
    bonds: list[tuple[str, int, int, int]] = []
    for j in range(n):
        nxt = (j + 1) % n
        bonds.append(("chord", off + j, off + nxt, 0))
        if core:
            bonds.append(("spoke", 0, off + j, 0))
    if not core and n >= 4:
        lengths["chord2"] = 2 * r_c * math.sin(2 * math.pi / n)
        seen: set[tuple[int, int]] = set()
        for j in range(n):
            pair = (min(j, (j + 2) % n), max(j, (j + 2) % n))
            if pair not in seen:
                seen.add(pair)
                bonds.append(("chord2", pair[0], pair[1], 0))
    for j in range(n):
        nxt = (j + 1) % n
        bonds.append(("axial", off + j, off + j, 1))
        bonds.append(("diagonal", off + j, off + nxt, 1))
        bonds.append(("diagonal", off + nxt, off + j, 1))
    if core:
        # core ties: without them the whole core strand could slide along the axis inside the
        # shell (spokes are in-plane), a zero-stiffness mechanism
        lengths.update(core_axial=a, spoke=r_c, core_tie=math.hypot(a, r_c))
        bonds.append(("core_axial", 0, 0, 1))
        for j in range(n):
            bonds.append(("core_tie", 0, off + j, 1))
            bonds.append(("core_tie", off + j, 0, 1))
    return SectionTopology(nodes, strands, tuple(bonds), lengths)


def cell_stiffness(topology: SectionTopology, a: float, k: dict[str, float]) -> tuple[float, float, float]:
    """(EI, EA, GA) of the periodic truss by homogenisation of one slice cell.

    Each macroscopic state (curvature, axial strain, shear strain) imposes the affine elongation
    of every bond; the nodes then relax by a periodic fluctuation that minimises the spring
    energy W per cell, and the stiffness is 2 W / a per unit strain squared.  This accounts for
    the in-section compliance that the rigid-section formulas neglect.
    """
    p = len(topology.nodes_yz)
    rows: list[np.ndarray] = []
    elong: dict[str, list[float]] = {"EI": [], "EA": [], "GA": []}
    ks = []
    for kind, i, j, shift in topology.bonds:
        yi, zi = topology.nodes_yz[i]
        yj, zj = topology.nodes_yz[j]
        d = np.array([shift * a, yj - yi, zj - zi])
        length = float(np.linalg.norm(d))
        e = d / length
        row = np.zeros(3 * p)
        row[3 * j : 3 * j + 3] += e
        row[3 * i : 3 * i + 3] -= e
        rows.append(row)
        ks.append(k[kind])
        z_mid = (zi + zj) / 2
        elong["EI"].append(-(d[0] ** 2) * z_mid / length)  # unit curvature about y
        elong["EA"].append(d[0] ** 2 / length)  # unit axial strain
        elong["GA"].append(d[0] * d[2] / length)  # unit shear strain (transverse z)
    # The fluctuation may not turn the sections (a uniform section rotation is a macroscopic
    # shear strain, not a fluctuation): zero mean rotation about y and z of the outer nodes.
    constraint = np.zeros((2, 3 * p))
    for node, (y, z) in enumerate(topology.nodes_yz):
        constraint[0, 3 * node] = z
        constraint[1, 3 * node] = y
    from scipy.linalg import null_space  # here, not at import: a rerun that builds no stalk never pays for it

    basis = null_space(constraint)
    b = np.array(rows) @ basis
    kd = np.diag(ks)
    stiff = b.T @ kd @ b
    out = []
    for name in ("EI", "EA", "GA"):
        delta = np.array(elong[name])
        v = np.linalg.lstsq(stiff, -b.T @ kd @ delta, rcond=None)[0]
        total = delta + b @ v
        energy = 0.5 * float(total @ kd @ total)
        out.append(2.0 * energy / a)
    return out[0], out[1], out[2]


def _layout(stalk: StalkSection) -> tuple[int, float, float, float, float, float]:
    """n, a, r_c, chord c, diagonal l, midpoint radius r_m of the face diagonals."""
    n = stalk.strands
    a = stalk.slice_spacing_mm * MM
    r_c = (stalk.outer_diameter_mm - stalk.sphere_diameter_mm) / 2 * MM
    chord = 2 * r_c * math.sin(math.pi / n)
    diagonal = math.hypot(a, chord)
    r_m = r_c * math.cos(math.pi / n)
    return n, a, r_c, chord, diagonal, r_m


def truss_springs(stalk: StalkSection) -> TrussSprings:
    """Spring constants that give the truss the EI, GA (and, if possible, EA) of the bonded chain.

    Start from the rigid-section formulas (module docstring), then correct for the in-section
    compliance with the periodic-cell homogenisation (:func:`cell_stiffness`) by a few
    fixed-point steps, so that the truss's EI and GA equal the targets to 1e-9.
    """
    n, a, r_c, chord, diag, r_m = _layout(stalk)
    area, i_b = bond_section(stalk)
    k_n = stalk.bond.normal_stiffness_N_per_m3
    k_t = stalk.bond.tangential_stiffness_N_per_m3
    ei_t, ea_t, ga_t = k_n * i_b * a, k_n * area * a, k_t * area * a
    cos2 = (a / diag) ** 2
    axial_lever = a * n * r_c**2 / 2  # EI per unit axial spring constant

    # rigid-section closed form
    k_d = ga_t * diag**2 / (a * n * chord**2)
    ei_diag = a * k_d * cos2 * n * r_m**2
    k_ax = (ei_t - ei_diag) / axial_lever
    if k_ax <= 0:
        raise StudyError(
            f"stalk.bond.tangential_stiffness_N_per_m3 = {k_t:g}: the truss's shear diagonals alone "
            f"are stiffer in bending than the bond; it must be below {k_t * ei_t / ei_diag:g} N/m^3 "
            f"for this geometry (or use a smaller slice spacing)"
        )
    rigid = {"k_axial_N_per_m": k_ax, "k_diagonal_N_per_m": k_d}
    topology = section_topology(n, stalk.core_strand, r_c, a)
    k_core = 0.0

    def constants() -> dict[str, float]:
        k_sec = SECTION_STIFFNESS_FACTOR * max(k_ax, k_d)
        return {
            "axial": k_ax,
            "diagonal": k_d,
            "chord": k_sec,
            "chord2": k_sec,
            "spoke": k_sec,
            "core_axial": k_core,
            "core_tie": CORE_FLOOR_FRACTION * k_ax,
        }

    matched = True
    for _ in range(30):
        ei, ea, ga = cell_stiffness(topology, a, constants())
        k_d *= ga_t / ga
        k_ax += (ei_t - ei) / axial_lever
        if k_ax <= 0:
            raise StudyError(
                f"stalk.bond.tangential_stiffness_N_per_m3 = {k_t:g}: with this geometry the shear "
                f"diagonals leave no room for the axial springs; lower it or the slice spacing"
            )
        if stalk.core_strand:
            need = k_core + (ea_t - ea) / a
            floor = CORE_FLOOR_FRACTION * k_ax
            matched = need >= floor
            k_core = need if matched else floor
        if abs(ei - ei_t) <= 1e-11 * ei_t and abs(ga - ga_t) <= 1e-11 * ga_t:
            break
    ei, ea, ga = cell_stiffness(topology, a, constants())
    if not stalk.core_strand:
        matched = abs(ea - ea_t) <= 1e-6 * ea_t
    notes: list[str] = []
    if not matched:
        needs = math.sqrt(2 * ei_t / ea_t)
        notes.append(
            f"axial stiffness not matched: EA_truss / EA_target = {ea / ea_t:.3f}; bending and shear "
            f"are matched. The outer strands and diagonals alone are "
            f"{'stiffer' if ea > ea_t else 'softer'} axially than the bond"
            + (
                f" (strand radius {r_c * 1e3:.3f} mm; about {needs * 1e3:.3f} mm or more, with the "
                f"diagonals' share even more, would leave room for the core strand)"
                if ea > ea_t
                else " (turn stalk.core_strand on to add axial stiffness)"
            )
        )
    k = constants()
    return TrussSprings(
        strands=n,
        core=stalk.core_strand,
        slice_spacing_m=a,
        strand_radius_m=r_c,
        chord_m=chord,
        diagonal_m=diag,
        k_axial_N_per_m=k_ax,
        k_core_N_per_m=k_core,
        k_chord_N_per_m=k["chord"],
        k_spoke_N_per_m=k["spoke"] if stalk.core_strand else 0.0,
        k_core_tie_N_per_m=k["core_tie"] if stalk.core_strand else 0.0,
        k_diagonal_N_per_m=k_d,
        bond_area_m2=area,
        bond_second_moment_m4=i_b,
        EI_target_N_m2=ei_t,
        EA_target_N=ea_t,
        GA_target_N=ga_t,
        EI_truss_N_m2=ei,
        EA_truss_N=ea,
        GA_truss_N=ga,
        EA_matched=matched,
        rigid_section=rigid,
        notes=tuple(notes),
    )


def rigid_slice_springs(stalk: StalkSection) -> TrussSprings:
    """Spring constants between the anchors of rigid slices: the rigid-section closed form.

    The anchors sit on the truss's strand circle (r_c = (d - d_s) / 2) and only the axial springs
    and the crossed face diagonals join neighbouring slices; a slice does not deform, so the
    rigid-section formulas of the module docstring are exact (no homogenisation step):
    GA = a k_d n c^2 / l^2 and EI = a [k_ax n r_c^2 / 2 + k_d (a/l)^2 n r_m^2].  EA follows
    (it is not matched, as for the coreless truss; ``EA_ratio`` reports it).
    """
    n, a, r_c, chord, diag, r_m = _layout(stalk)
    area, i_b = bond_section(stalk)
    k_t = stalk.bond.tangential_stiffness_N_per_m3
    ei_t = stalk.bond.normal_stiffness_N_per_m3 * i_b * a
    ea_t = stalk.bond.normal_stiffness_N_per_m3 * area * a
    ga_t = k_t * area * a
    cos2 = (a / diag) ** 2
    k_d = ga_t * diag**2 / (a * n * chord**2)
    ei_diag = a * k_d * cos2 * n * r_m**2
    k_ax = (ei_t - ei_diag) / (a * n * r_c**2 / 2)
    if k_ax <= 0:
        raise StudyError(
            f"stalk.bond.tangential_stiffness_N_per_m3 = {k_t:g}: the shear diagonals alone are stiffer in "
            f"bending than the bond; it must be below {k_t * ei_t / ei_diag:g} N/m^3 for this geometry"
        )
    ea = a * (n * k_ax + 2 * n * k_d * cos2)
    ga = a * k_d * n * chord**2 / diag**2
    ei = a * (k_ax * n * r_c**2 / 2 + k_d * cos2 * n * r_m**2)
    notes = (f"axial stiffness not matched: EA_truss / EA_target = {ea / ea_t:.3f}; bending and shear are matched",)
    return TrussSprings(
        strands=n,
        core=False,
        slice_spacing_m=a,
        strand_radius_m=r_c,
        chord_m=chord,
        diagonal_m=diag,
        k_axial_N_per_m=k_ax,
        k_core_N_per_m=0.0,
        k_chord_N_per_m=0.0,
        k_spoke_N_per_m=0.0,
        k_core_tie_N_per_m=0.0,
        k_diagonal_N_per_m=k_d,
        bond_area_m2=area,
        bond_second_moment_m4=i_b,
        EI_target_N_m2=ei_t,
        EA_target_N=ea_t,
        GA_target_N=ga_t,
        EI_truss_N_m2=ei,
        EA_truss_N=ea,
        GA_truss_N=ga,
        EA_matched=abs(ea - ea_t) <= 1e-6 * ea_t,
        rigid_section={"k_axial_N_per_m": k_ax, "k_diagonal_N_per_m": k_d},
        notes=notes,
    )


# --------------------------------------------------------------------------------------------
# the bonded-sphere model
# --------------------------------------------------------------------------------------------


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix about a unit axis (Rodrigues)."""
    axis = axis / np.linalg.norm(axis)
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    cross = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return c * np.eye(3) + s * cross + (1 - c) * np.outer(axis, axis)


def _xyz(values: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    """A 3-vector as a tuple of three floats (ValueError if it has another length)."""
    x, y, z = (float(v) for v in values)
    return x, y, z


#: anchor atoms' diameter as a fraction of the truss's sphere diameter: small, inside the core
#: bead, excluded from every contact; they only carry the springs
ANCHOR_DIAMETER_FRACTION = 0.1


@dataclass(frozen=True)
class RigidSlices:
    """What makes a model of rigid slices: which atoms are anchors (the rest are the core beads,
    one per slice) and each slice's exact mass and moments of inertia (a cylinder slice of the
    stalk's section, given to `fix rigid` through its ``infile``, docs/round-stalk.md)."""

    anchor_of_atom: np.ndarray
    slice_mass_kg: float
    #: about the stalk's axis, and about a transverse axis through the slice's centre
    axial_inertia_kg_m2: float
    transverse_inertia_kg_m2: float
    #: the contact radius (the core bead's): I / (m r^2) of the rolling law uses it
    contact_radius_m: float

    def inertia_tensor_kg_m2(self, axis: Sequence[float]) -> np.ndarray:
        """The slice's inertia tensor in the global frame for a stalk axis along ``axis``."""
        e = np.asarray(axis, dtype=float)
        e = e / np.linalg.norm(e)
        outer = np.outer(e, e)
        return self.transverse_inertia_kg_m2 * (np.eye(3) - outer) + self.axial_inertia_kg_m2 * outer


@dataclass(frozen=True, eq=False)
class StalkModel:
    """Spheres, bonds and bond coefficients of one stalk (SI units).

    Before any offset the axis runs along +x from -L/2 to +L/2 at y = z = 0; slice ``s``
    represents the stalk length [x_s - a/2, x_s + a/2] (so the modelled length is n_slices a).
    """

    positions_m: np.ndarray
    diameters_m: np.ndarray
    densities_kg_per_m3: np.ndarray
    bonds: np.ndarray
    bond_coeffs: list[tuple[float, float]]
    slice_of_atom: np.ndarray
    strand_of_atom: np.ndarray
    bond_kinds: tuple[str, ...] = ()
    axis_origin_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis_direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    slice_spacing_m: float = 0.0
    length_m: float = 0.0
    springs: TrussSprings | None = field(default=None, compare=False)
    #: None for the truss; the slices' rigid-body data for ``representation: rigid_slices``
    rigid: RigidSlices | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        # the same model on every machine (see machine_independent): coordinates to a picometre,
        # the bond coefficients to MODEL_DIGITS significant digits
        object.__setattr__(self, "positions_m", machine_independent_positions(self.positions_m))
        object.__setattr__(
            self, "bond_coeffs", [(machine_independent(k), machine_independent(r0)) for k, r0 in self.bond_coeffs]
        )

    @property
    def n_atoms(self) -> int:
        return int(len(self.positions_m))

    @property
    def n_slices(self) -> int:
        return int(self.slice_of_atom.max()) + 1 if self.n_atoms else 0

    def masses_kg(self) -> np.ndarray:
        return self.densities_kg_per_m3 * math.pi / 6.0 * self.diameters_m**3

    def mass_kg(self) -> float:
        """Total mass (equals the real mass per length times the modelled length)."""
        return float(self.masses_kg().sum())

    def spring_constants_N_per_m(self) -> np.ndarray:
        """Spring constant 2K of every bond, (M,)."""
        per_type = np.array([2.0 * k for k, _ in self.bond_coeffs])
        return per_type[self.bonds[:, 0] - 1]

    def stable_timestep_s(self) -> float:
        """Conservative Verlet limit of the bond network: sqrt(2 min_i m_i / sum_j k_ij).

        From u^T K u = sum k_b (e.(u_i - u_j))^2 <= 2 sum_i |u_i|^2 sum_j k_ij one gets
        omega_max^2 <= 2 max_i (sum_j k_ij / m_i); velocity Verlet is stable for dt < 2/omega_max.
        The bonds set the limit (contacts are orders of magnitude softer); the real limit
        (:meth:`max_frequency_rad_per_s`) is at most ~1.4x larger.
        """
        if self.rigid is not None:
            return self._rigid_stable_timestep_s()
        k = self.spring_constants_N_per_m()
        k_sum = np.zeros(self.n_atoms)
        np.add.at(k_sum, self.bonds[:, 1], k)
        np.add.at(k_sum, self.bonds[:, 2], k)
        bonded = k_sum > 0
        if not bonded.any():
            return math.inf
        return float(np.sqrt(2.0 * np.min(self.masses_kg()[bonded] / k_sum[bonded])))

    def slice_centres_m(self) -> np.ndarray:
        """Mass centre of every slice, (n_slices, 3)."""
        m = self.masses_kg()
        out = np.zeros((self.n_slices, 3))
        np.add.at(out, self.slice_of_atom, self.positions_m * m[:, None])
        return out / np.bincount(self.slice_of_atom, weights=m, minlength=self.n_slices)[:, None]

    def _rigid_bond_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """For every bond, the elongation per unit generalised velocity of its two bodies:
        rows (M, 2, 6) = [[-e, -(r_i x e)], [e, r_j x e]] (r from the slice's mass centre)."""
        i, j = self.bonds[:, 1], self.bonds[:, 2]
        e = self.positions_m[j] - self.positions_m[i]
        e /= np.linalg.norm(e, axis=1)[:, None]
        centres = self.slice_centres_m()
        r_i = self.positions_m[i] - centres[self.slice_of_atom[i]]
        r_j = self.positions_m[j] - centres[self.slice_of_atom[j]]
        rows = np.stack([np.hstack([-e, -np.cross(r_i, e)]), np.hstack([e, np.cross(r_j, e)])], axis=1)
        bodies = np.column_stack([self.slice_of_atom[i], self.slice_of_atom[j]])
        return rows, bodies

    def _rigid_inverse_mass(self) -> np.ndarray:
        """The 6x6 inverse mass matrix of one slice (translation, rotation about the mass centre)."""
        if self.rigid is None:
            raise RuntimeError("not a model of rigid slices")
        inv = np.zeros((6, 6))
        inv[:3, :3] = np.eye(3) / self.rigid.slice_mass_kg
        inv[3:, 3:] = np.linalg.inv(self.rigid.inertia_tensor_kg_m2(self.axis_direction))
        return inv

    def _rigid_stable_timestep_s(self) -> float:
        """Verlet limit 2 / omega_max of springs between rigid bodies, bounded from above by the
        block Gershgorin theorem: in mass-normalised coordinates (h = M_p^-1/2 g, g the bond's
        elongation row for body p, translation and turning) the stiffness has 6x6 blocks
        K_pq = sum_b k_b h_bp h_bq^T, and omega_max^2 <= max_p [lambda_max(K_pp) + sum_q!=p ||K_pq||_2]
        (Feingold-Varga, for a symmetric matrix).  Measured: within 0.3 % of the exact limit
        (the truss's cruder per-atom bound is 0.71 of its exact limit).
        """
        rows, bodies = self._rigid_bond_rows()
        inv = self._rigid_inverse_mass()
        w, v = np.linalg.eigh(inv)
        half = v @ np.diag(np.sqrt(w)) @ v.T  # M^-1/2, the same for every slice
        h = rows @ half.T  # (M, 2, 6)
        k = self.spring_constants_N_per_m()
        diag = np.zeros((self.n_slices, 6, 6))
        for side in (0, 1):
            np.add.at(diag, bodies[:, side], k[:, None, None] * h[:, side, :, None] * h[:, side, None, :])
        off: dict[tuple[int, int], np.ndarray] = {}
        for b, (p, q) in enumerate(bodies.tolist()):
            block = k[b] * np.outer(h[b, 0], h[b, 1])
            off[(p, q)] = off.get((p, q), 0.0) + block
        load = np.linalg.eigvalsh(diag)[:, -1]
        for (p, q), block in off.items():
            norm = float(np.linalg.norm(block, 2))
            load[p] += norm
            load[q] += norm
        if not (load > 0).any():
            return math.inf
        return machine_independent(2.0 / math.sqrt(load.max()))

    def rigid_stiffness_matrix(self) -> np.ndarray:
        """Linear stiffness matrix (6 n_slices square, dense) of the springs between rigid slices;
        per slice the degrees of freedom are (ux, uy, uz, rx, ry, rz) about its mass centre."""
        rows, bodies = self._rigid_bond_rows()
        k = self.spring_constants_N_per_m()
        g = np.zeros((len(k), 6 * self.n_slices))
        for side in (0, 1):
            for d in range(6):
                np.add.at(g, (np.arange(len(k)), 6 * bodies[:, side] + d), rows[:, side, d])
        return g.T @ (k[:, None] * g)

    def _rigid_max_frequency_rad_per_s(self) -> float:
        """Highest eigenfrequency of the springs between rigid slices (6 degrees of freedom each)."""
        from scipy.linalg import eigh

        stiff = self.rigid_stiffness_matrix()
        mass = np.kron(np.eye(self.n_slices), np.linalg.inv(self._rigid_inverse_mass()))
        values = eigh(stiff, mass, eigvals_only=True)
        return float(math.sqrt(max(values[-1], 0.0)))

    def stiffness_matrix(self):  # -> scipy.sparse.csr_matrix
        """Linear stiffness matrix (3N x 3N) of the spring network about its rest state."""
        from scipy import sparse

        i, j = self.bonds[:, 1], self.bonds[:, 2]
        k = self.spring_constants_N_per_m()
        e = self.positions_m[j] - self.positions_m[i]
        e /= np.linalg.norm(e, axis=1)[:, None]
        blocks = k[:, None, None] * e[:, :, None] * e[:, None, :]  # (M, 3, 3)
        rows, cols, vals = [], [], []
        for a_idx, b_idx, sign in ((i, i, 1.0), (j, j, 1.0), (i, j, -1.0), (j, i, -1.0)):
            for p in range(3):
                for q in range(3):
                    rows.append(3 * a_idx + p)
                    cols.append(3 * b_idx + q)
                    vals.append(sign * blocks[:, p, q])
        n = 3 * self.n_atoms
        return sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))

    def max_frequency_rad_per_s(self) -> float:
        """Highest angular eigenfrequency of the bond network (exact; sparse eigen-solver; for
        rigid slices the dense generalised problem of the slices' 6 degrees of freedom)."""
        if self.rigid is not None:
            return self._rigid_max_frequency_rad_per_s()
        from scipy import sparse
        from scipy.sparse.linalg import eigsh

        k = self.stiffness_matrix()
        inv_sqrt_m = sparse.diags(np.repeat(1.0 / np.sqrt(self.masses_kg()), 3))
        dyn = inv_sqrt_m @ k @ inv_sqrt_m
        if dyn.shape[0] <= 600:
            return float(math.sqrt(max(np.linalg.eigvalsh(dyn.toarray())[-1], 0.0)))
        value = eigsh(dyn, k=1, which="LA", return_eigenvectors=False, tol=1e-8)[0]
        return float(math.sqrt(max(value, 0.0)))

    def max_bond_length_m(self) -> float:
        """Longest rest length (for `communicate single cutoff C`, C above it)."""
        return float(max(r0 for _, r0 in self.bond_coeffs)) if self.bond_coeffs else 0.0

    def _moved(self, positions: np.ndarray, origin: np.ndarray, direction: np.ndarray) -> StalkModel:
        return replace(self, positions_m=positions, axis_origin_m=_xyz(origin), axis_direction=_xyz(direction))

    def translated(self, offset_m: Sequence[float]) -> StalkModel:
        """The same stalk shifted by offset_m (3 components)."""
        offset = np.asarray(offset_m, dtype=float).reshape(3)
        return self._moved(
            self.positions_m + offset, np.asarray(self.axis_origin_m) + offset, np.asarray(self.axis_direction)
        )

    def rotated_about_axis(self, angle_rad: float) -> StalkModel:
        """The cross-section turned by angle_rad about the stalk's own axis."""
        origin = np.asarray(self.axis_origin_m)
        rot = _rotation(np.asarray(self.axis_direction), angle_rad)
        return self._moved((self.positions_m - origin) @ rot.T + origin, origin, np.asarray(self.axis_direction))

    def rotated_z(self, angle_rad: float) -> StalkModel:
        """The stalk turned by angle_rad about a vertical (z) axis through its centre
        (angle pi/2 lays it along +y)."""
        origin = np.asarray(self.axis_origin_m)
        rot = _rotation(np.array([0.0, 0.0, 1.0]), angle_rad)
        direction = rot @ np.asarray(self.axis_direction)
        return self._moved((self.positions_m - origin) @ rot.T + origin, origin, direction)

    def placed(self, seed: int, turn: bool = False, shift_fraction: float = 0.5) -> StalkModel:
        """Seeded placement of a replicate: a shift along the axis, uniform in
        [-shift_fraction a, +shift_fraction a), and with ``turn`` the cross-section turned by
        pi/n for odd draws (flat side down <-> vertex down: the two orientations that are stable
        when the stalk is squeezed between two tools, as in bending; on a plate only
        flat-side-down is stable).

        seed 0 is the unperturbed stalk.  The model itself (springs, masses) never changes, so
        replicates differ only in where the discrete spheres sit relative to the tools.
        """
        if seed == 0:
            return self
        rng = np.random.default_rng(seed)
        shift = (2.0 * rng.random() - 1.0) * shift_fraction * self.slice_spacing_m
        strands = int(self.strand_of_atom.max()) if self.n_atoms else 1
        flip = bool(rng.integers(0, 2)) if turn else False
        model = self.rotated_about_axis(math.pi / max(strands, 1)) if flip else self
        return model.translated(np.asarray(self.axis_direction) * shift)

    def lowest_point_m(self) -> float:
        """Lowest z of any sphere surface (to place the stalk on a support or a plate)."""
        return float(np.min(self.positions_m[:, 2] - self.diameters_m / 2))

    def atoms_of_slice(self, slice_index: int) -> np.ndarray:
        """0-based atom indices of one slice."""
        return np.flatnonzero(self.slice_of_atom == slice_index)

    def slice_positions_m(self) -> np.ndarray:
        """Coordinate of each slice's centre along the axis direction, in the global frame
        (x for a stalk along +x, whatever its offset), (n_slices,)."""
        direction = np.asarray(self.axis_direction)
        along = self.positions_m @ direction
        out = np.zeros(self.n_slices)
        np.add.at(out, self.slice_of_atom, along)
        return out / np.bincount(self.slice_of_atom, minlength=self.n_slices)


def build_stalk(stalk: StalkSection, length_m: float) -> StalkModel:
    """The bonded-sphere truss of a stalk segment of about ``length_m`` (n = round(L / a) slices).

    Atoms are ordered slice by slice (core first, then the outer strands counter-clockwise);
    strand 0 is the core.  The section rests on a flat side (strands 1 and n lowest, symmetric
    about y = 0): the stable orientation on a plate.
    """
    if not math.isfinite(length_m) or length_m <= 0:
        raise StudyError(f"stalk length = {length_m} m: must be a positive length")
    if stalk.representation == "rigid_slices":
        return build_rigid_slices(stalk, length_m)
    a = stalk.slice_spacing_mm * MM
    d_s = stalk.sphere_diameter_mm * MM
    if a >= d_s:
        raise StudyError(
            f"stalk.slice_spacing_mm = {stalk.slice_spacing_mm}: must be below sphere_diameter_mm "
            f"({stalk.sphere_diameter_mm}) so the spheres overlap along the stalk (washboard trap)"
        )
    n_slices = int(round(length_m / a))
    if n_slices < 3:
        raise StudyError(
            f"stalk.slice_spacing_mm = {stalk.slice_spacing_mm}: a {length_m * 1e3:g} mm stalk needs "
            f"at least 3 slices (slice spacing at most {length_m / 3 * 1e3:g} mm)"
        )
    springs = truss_springs(stalk)
    topology = section_topology(springs.strands, springs.core, springs.strand_radius_m, a)
    per_slice = len(topology.nodes_yz)
    xs = (np.arange(n_slices) - (n_slices - 1) / 2) * a
    positions = np.column_stack(
        [
            np.repeat(xs, per_slice),
            np.tile(topology.nodes_yz[:, 0], n_slices),
            np.tile(topology.nodes_yz[:, 1], n_slices),
        ]
    )
    k_of = {
        "axial": springs.k_axial_N_per_m,
        "core_axial": springs.k_core_N_per_m,
        "chord": springs.k_chord_N_per_m,
        "chord2": springs.k_chord_N_per_m,
        "spoke": springs.k_spoke_N_per_m,
        "core_tie": springs.k_core_tie_N_per_m,
        "diagonal": springs.k_diagonal_N_per_m,
    }
    kinds = [kind for kind in BOND_KINDS if any(b[0] == kind for b in topology.bonds)]
    type_of = {kind: t for t, kind in enumerate(kinds, start=1)}
    bonds = [
        (type_of[kind], s * per_slice + i, (s + shift) * per_slice + j)
        for s in range(n_slices)
        for kind, i, j, shift in topology.bonds
        if s + shift < n_slices
    ]
    mass_per_sphere = mass_per_length_kg_per_m(stalk) * a / per_slice
    density = mass_per_sphere / (math.pi / 6.0 * d_s**3)
    n_atoms = len(positions)
    return StalkModel(
        positions_m=positions,
        diameters_m=np.full(n_atoms, d_s),
        densities_kg_per_m3=np.full(n_atoms, density),
        bonds=np.array(bonds, dtype=int),
        bond_coeffs=[(k_of[kind] / 2.0, topology.rest_lengths_m[kind]) for kind in kinds],
        slice_of_atom=np.repeat(np.arange(n_slices), per_slice),
        strand_of_atom=np.tile(topology.strands, n_slices),
        bond_kinds=tuple(kinds),
        slice_spacing_m=a,
        length_m=n_slices * a,
        springs=springs,
    )


def build_rigid_slices(stalk: StalkSection, length_m: float) -> StalkModel:
    """The stalk as rigid slices (``representation: rigid_slices``): per slice one core bead of
    the stalk's outer diameter on the axis (the only contact sphere: a round cross-section) and
    ``strands`` small anchor atoms on the truss's strand circle; the slice is one rigid body
    (`fix rigid molecule`, one molecule per slice) and springs join the anchors of neighbouring
    slices only (axial springs and crossed face diagonals, :func:`rigid_slice_springs`).

    Atoms are ordered slice by slice (bead first, strand 0, then the anchors counter-clockwise,
    strands 1..n, flat side down as in the truss).  The atoms' masses sum to the real mass of a
    slice; its moments of inertia are those of a cylinder slice (:class:`RigidSlices`).
    """
    a = stalk.slice_spacing_mm * MM
    n_slices = int(round(length_m / a))
    if n_slices < 3:
        raise StudyError(
            f"stalk.slice_spacing_mm = {stalk.slice_spacing_mm}: a {length_m * 1e3:g} mm stalk needs "
            f"at least 3 slices (slice spacing at most {length_m / 3 * 1e3:g} mm)"
        )
    springs = rigid_slice_springs(stalk)
    topology = section_topology(springs.strands, True, springs.strand_radius_m, a)
    inter = tuple(b for b in topology.bonds if b[3] == 1 and b[0] in ("axial", "diagonal"))
    n_nodes = len(topology.nodes_yz)  # bead (node 0, the "core") + n anchors
    d = stalk.outer_diameter_mm * MM
    d_anchor = ANCHOR_DIAMETER_FRACTION * stalk.sphere_diameter_mm * MM
    slice_mass = mass_per_length_kg_per_m(stalk) * a
    r_out = d / 2
    r_in = r_out - stalk.wall_thickness_mm * MM if stalk.section == "hollow" else 0.0
    radial = (r_out**2 + r_in**2) / 2
    axial_inertia, transverse_inertia = slice_mass * radial, slice_mass * (radial / 2 + a**2 / 12)
    # the slice's own atoms: bead, anchors, then the mass atoms that give it a cylinder slice's
    # inertia from its atoms alone (slice_mass_atoms), so `fix rigid` needs no infile and can be
    # defined again from the atoms (the sliding deck does so at every stroke reversal)
    mass_yz, masses = slice_mass_atoms(
        topology.nodes_yz[1:], r_out, d_anchor, a, slice_mass, axial_inertia, transverse_inertia
    )
    section_yz = np.vstack([topology.nodes_yz, mass_yz[:, 1:]])
    section_dx = np.r_[np.zeros(n_nodes), mass_yz[:, 0]]
    per_slice = len(section_yz)
    xs = (np.arange(n_slices) - (n_slices - 1) / 2) * a
    positions = np.column_stack(
        [
            np.repeat(xs, per_slice) + np.tile(section_dx, n_slices),
            np.tile(section_yz[:, 0], n_slices),
            np.tile(section_yz[:, 1], n_slices),
        ]
    )
    section_d = np.r_[d, np.full(per_slice - 1, d_anchor)]
    diameters = np.tile(section_d, n_slices)
    densities = np.tile(masses / (math.pi / 6.0 * section_d**3), n_slices)
    kinds = ("axial", "diagonal")
    type_of = {kind: t for t, kind in enumerate(kinds, start=1)}
    k_of = {"axial": springs.k_axial_N_per_m, "diagonal": springs.k_diagonal_N_per_m}
    bonds = [
        (type_of[kind], s * per_slice + i, (s + 1) * per_slice + j)
        for s in range(n_slices - 1)
        for kind, i, j, _ in inter
    ]
    anchor = np.tile(np.r_[False, np.ones(per_slice - 1, dtype=bool)], n_slices)
    strands = np.r_[topology.strands, np.full(per_slice - n_nodes, -1)]
    return StalkModel(
        positions_m=positions,
        diameters_m=diameters,
        densities_kg_per_m3=densities,
        bonds=np.array(bonds, dtype=int),
        bond_coeffs=[(k_of[kind] / 2.0, topology.rest_lengths_m[kind]) for kind in kinds],
        slice_of_atom=np.repeat(np.arange(n_slices), per_slice),
        strand_of_atom=np.tile(strands, n_slices),
        bond_kinds=kinds,
        slice_spacing_m=a,
        length_m=n_slices * a,
        springs=springs,
        rigid=RigidSlices(
            anchor_of_atom=anchor,
            slice_mass_kg=slice_mass,
            axial_inertia_kg_m2=axial_inertia,
            transverse_inertia_kg_m2=transverse_inertia,
            contact_radius_m=r_out,
        ),
    )


#: of a rigid slice's mass: the anchors' share (they only carry the springs)
ANCHOR_MASS_FRACTION = 1.0e-3
#: mass atoms of a rigid slice: a ring of this many inside the bead
RING_ATOMS = 3


def slice_mass_atoms(
    anchors_yz: np.ndarray,
    bead_radius_m: float,
    small_diameter_m: float,
    spacing_m: float,
    slice_mass_kg: float,
    axial_inertia_kg_m2: float,
    transverse_inertia_kg_m2: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Positions (dx, y, z relative to the slice centre) of a rigid slice's mass atoms and the
    masses of all its atoms (bead, anchors, mass atoms), such that the atoms alone have the
    slice's mass, its mass centre on the axis and a cylinder slice's inertia tensor.

    A sphere of mass m and radius r contributes 2/5 m r^2 about every axis, a point at distance
    rho from an axis m rho^2; `fix rigid` sums exactly these (overlaps ignored, fix_rigid.txt).
    The bead alone would give 2/5 m R^2 about the axis instead of m (R^2 + R_i^2) / 2, so the
    mass is shared between the bead (m_b) and a ring of RING_ATOMS (m_r) whose radius rho is
    solved for: mass, axial and transverse moment are three equations in m_b, m_r and rho^2
    (the bead's 2/5 m R^2 about every axis supplies the slice's m a^2 / 12). The anchors keep
    ANCHOR_MASS_FRACTION. A regular ring of >= 3 equal masses has no products of inertia.
    `fix rigid` costs about as much per atom as a contact does, so the split uses as few mass
    atoms as three equations allow (an earlier split with a fixed ring radius needed a ring of 4
    and a pair on the axis: 10 atoms per 3-anchor slice instead of 7, 1.2x the sliding run's
    cost: bench/bench_rigid_cost.py, 1.63x the truss against 1.35x)."""
    R, r_small = bead_radius_m, small_diameter_m / 2
    rho_max = R - r_small  # the ring's spheres stay inside the bead
    own = 0.4 * r_small**2  # a small sphere's own 2/5 r^2
    m_a = ANCHOR_MASS_FRACTION * slice_mass_kg
    anchor_r2 = float(np.mean(np.sum(np.asarray(anchors_yz) ** 2, axis=1)))
    mass = slice_mass_kg - m_a
    axial = axial_inertia_kg_m2 - m_a * (anchor_r2 + own)
    transverse = transverse_inertia_kg_m2 - m_a * (anchor_r2 / 2 + own)
    # m_b + m_r = mass, 2/5 R^2 m_b + (rho^2 + own) m_r = axial,
    # 2/5 R^2 m_b + (rho^2 / 2 + own) m_r = transverse
    m_b = (2 * transverse - axial - own * mass) / (0.4 * R**2 - own)
    m_r = mass - m_b
    rho2 = 2 * (axial - transverse) / m_r if m_r > 0 else math.inf
    if m_b <= 0 or not 0 < rho2 <= rho_max**2:
        raise StudyError(
            f"rigid slices: no positive mass split gives a slice of spacing {spacing_m / MM:g} mm and "
            f"radius {R / MM:g} mm a cylinder's inertia (its mass would have to sit "
            f"{math.sqrt(rho2) / MM if math.isfinite(rho2) and rho2 > 0 else math.inf:.3g} mm off the "
            f"axis, inside the bead at most {rho_max / MM:.3g} mm); use a smaller stalk.slice_spacing_mm "
            "or a thicker stalk.wall_thickness_mm"
        )
    rho = machine_independent(math.sqrt(rho2))
    m_b, m_r = machine_independent(m_b), machine_independent(m_r)
    angles = math.pi / RING_ATOMS * (1 + 2 * np.arange(RING_ATOMS))
    ring = np.column_stack([np.zeros(RING_ATOMS), rho * np.cos(angles), rho * np.sin(angles)])
    n_anchor = len(anchors_yz)
    return ring, np.r_[m_b, np.full(n_anchor, m_a / n_anchor), np.full(RING_ATOMS, m_r / RING_ATOMS)]


def timestep_for(model: StalkModel, safety: float, explicit_s: float | None = None) -> float:
    """The run's timestep: ``engine.timestep_s`` if given (refused above the stable limit),
    else ``engine.timestep_safety`` times the bond network's stable limit."""
    limit = model.stable_timestep_s()
    if explicit_s is not None:
        if explicit_s > limit:
            raise StudyError(
                f"engine.timestep_s = {explicit_s:g}: above the stable limit {limit:.4g} s of the "
                f"stalk's bonds (sqrt(2 m / sum k)); use at most {limit:.4g} s or leave it unset"
            )
        return float(explicit_s)
    return float(safety * limit)
