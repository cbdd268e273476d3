"""The sliding kind: one reciprocating sliding simulation, study -> plate + stalk -> RunSpec,
and a done folder -> metrics + derived tables.

Set-up (docs/sliding.md): the stalk lies along x (the plate's length), its truss section flat
side down; it is fastened to the slider, i.e. its y velocity is prescribed (+v, -v, ... one stroke
each; `fix setforce` removes the y force, whose sum is the drive force) and x, z are free.  The
constant normal load is an equal downward force on every stalk sphere (`addforce`, exact), or a
force-controlled servo load plate, or that plate frozen after settling (displacement control).
The bottom plate is a primitive plane (z = 0) with the bumps as fixed spheres (default), or the
plate's STL mesh.  The timestep comes from the stalk's bond network (`timestep_for`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal, TypeAlias

import numpy as np

from bionic.engine.run import PARAMS, RunSpec
from bionic.errors import EngineError, StudyError
from bionic.geometry.plate import (
    PLATE_STL,
    PLATE_TRIANGLES_CSV,
    PlateGeometry,
    Region,
    plate_geometry,
    plate_mesh,
    stl_bytes,
    triangle_csv,
)
from bionic.geometry.stalk import (
    StalkModel,
    build_stalk,
    timestep_for,
)
from bionic.geometry.stalk_data import ExtraAtom, stalk_data_file
from bionic.kinds.base import METRICS_FILE, Parsed, RunKind
from bionic.metrics.mechanisms import registry as mechanism_registry
from bionic.study import Study
from bionic.study.limits import check_count
from bionic.study.stalk import StalkSection
from bionic.units import MM

GRAVITY = 9.81
STALK_TYPE, BUMP_TYPE, PLATE_TYPE, LOAD_TYPE = 1, 2, 3, 4
STALK_MOL, BUMP_MOL = 1, 2
#: rigid slices (``stalk.representation: rigid_slices``): slice s is molecule FIRST_SLICE_MOL + s,
#: above the bumps' (2) and a variant's (grit: 3) molecules; the anchors get the last atom type
FIRST_SLICE_MOL = 4
#: every file of a sliding run folder (docs/sliding.md): inputs, the engine's outputs, derived
#: tables; role -> name (the template receives this as `files`)
FILES = {
    "data": "stalk.data",
    "plate_stl": PLATE_STL,
    "plate_triangles": PLATE_TRIANGLES_CSV,
    "load_plate_stl": "load_plate.stl",
    "setup": "sliding_setup.json",
    "timeseries": "timeseries.txt",
    "contacts_pair": "contacts_pair.dump",
    "contacts_wall": "contacts_wall.dump",
    "contacts_atoms": "contacts_atoms.dump",
    "finnie_vtk": "wear_finnie.vtk",
    "archard_deck": "archard_deck.txt",
    "timeseries_csv": "timeseries.csv",
    "contacts_csv": "contacts.csv",
    "spectrum_csv": "spectrum.csv",
    "wear_triangles_csv": "wear_triangles.csv",
    "wear_bodies_csv": "wear_bodies.csv",
    "metrics": METRICS_FILE,
    "trajectory": "trajectory.dump",
}
DATA_FILE = FILES["data"]
LOAD_PLATE_STL = FILES["load_plate_stl"]
SETUP_FILE = FILES["setup"]
TIMESERIES_FILE = FILES["timeseries"]
CONTACTS_PAIR = FILES["contacts_pair"]
CONTACTS_WALL = FILES["contacts_wall"]
CONTACTS_ATOMS = FILES["contacts_atoms"]
FINNIE_VTK = FILES["finnie_vtk"]
ARCHARD_DECK = FILES["archard_deck"]
TIMESERIES_CSV = FILES["timeseries_csv"]
CONTACTS_CSV = FILES["contacts_csv"]
SPECTRUM_CSV = FILES["spectrum_csv"]
WEAR_TRIANGLES_CSV = FILES["wear_triangles_csv"]
WEAR_BODIES_CSV = FILES["wear_bodies_csv"]
#: initial gap between the stalk's lowest point and the plate's highest point [m]
START_GAP_M = 1.0e-6
#: seeded replicate jitter of the stroke's start along y [m] (shift along x: +-a/2)
SEED_Y_JITTER_M = 0.25e-3
#: damping during settling: time constant m / c of the stalk's motion [s]
SETTLE_TAU_S = 2.0e-5
#: flat fill cell of the plate STL written for wear maps when the engine does not read it [m]
MAP_FLAT_CELL_M = 2.0e-3
#: servo load plate: start gap above the stalk [m], maximum speed [m/s] and gain (the engine
#: moves the plate at vel_max x kp x the relative force error)
SERVO_GAP_M = 2.0e-6
SERVO_VEL_MAX_M_PER_S = 0.2
SERVO_KP = 0.25
#: the in-deck Archard integrand (mesh path) is evaluated every this many steps (it costs as much
#: as the rest of a step when evaluated every step; the integrand is smooth over 10 steps)
ARCHARD_EVERY = 10
#: the time series' window means (forces, centre of mass) average every this many steps of a window,
#: not every step: evaluating its 14 quantities each step was ~20 % of a quick run's engine time, and
#: the signals are smooth over 10 steps (a stalk-bump contact lasts ~800 steps; metrics of the smooth
#: quick run equal to 5 digits).  Sample windows are whole multiples of ARCHARD_EVERY, so of this.
SERIES_EVERY = ARCHARD_EVERY


def swept_region(study: Study, margin_m: float = 0.0) -> Region:
    """The rectangle of the plate the stalk's axis sweeps (x: its length, y: the strokes)."""
    sl = study.sliding
    half_len = sl.stalk_length_mm * MM / 2
    y0 = sl.start_offset_mm * MM
    half_stroke = sl.stroke_mm * MM / 2
    return Region(-half_len - margin_m, half_len + margin_m, y0 - half_stroke - margin_m, y0 + half_stroke + margin_m)


def bump_reach_m(study: Study) -> float:
    """Horizontal distance from the stalk's axis (and its ends) within which a bump centre can
    touch the stalk: stalk radius + bump radius + a 0.5 mm margin (for the x jitter and bending)."""
    return (study.stalk.outer_diameter_mm + study.plate.bump_diameter_mm) * MM / 2 + 0.5 * MM


def build_plate(study: Study, kind: Literal["smooth", "bumped"] | None = None) -> PlateGeometry:
    """The plate of a study for the sliding test (bumps restricted to the swept strip if asked)."""
    return plate_geometry(
        study.plate, kind=kind or study.plate.kind, swept=swept_region(study), reach_m=bump_reach_m(study)
    )


def _check_fits(study: Study, model: StalkModel) -> None:
    sl, pl = study.sliding, study.plate
    r = study.stalk.outer_diameter_mm / 2
    reach = abs(sl.start_offset_mm) + sl.stroke_mm / 2 + r + SEED_Y_JITTER_M / MM
    if reach > pl.width_mm / 2:
        raise StudyError(
            f"sliding.stroke_mm = {sl.stroke_mm}: the stalk (diameter {2 * r} mm, stroke centre "
            f"{sl.start_offset_mm} mm) would leave the {pl.width_mm} mm wide plate; the stroke must "
            f"be at most {2 * (pl.width_mm / 2 - r - abs(sl.start_offset_mm) - SEED_Y_JITTER_M / MM):.3g} mm"
        )
    if model.length_m > pl.length_mm * MM:
        raise StudyError(
            f"sliding.stalk_length_mm = {sl.stalk_length_mm}: longer than the plate (plate.length_mm = {pl.length_mm})"
        )


def sliding_stalk_section(study: Study) -> StalkSection:
    """The stalk section used by the sliding runs: the study's (calibrated) stalk, re-discretised
    to ``sliding.slice_spacing_mm`` at constant bending, axial and shear stiffness.

    With a per-area bond stiffness the truss has EI = k_n I_b a, EA = k_n A_b a, GA = k_t A_b a
    (a: slice spacing), so a finer spacing a' keeps the same stalk when k_n and k_t are scaled by
    a / a'.  Sliding needs a finer spacing than bending: the bump contacts feel the ripple of
    the sphere chain (docs/sliding.md)."""
    st = study.stalk
    spacing = study.sliding.slice_spacing_mm
    if spacing is None or spacing == st.slice_spacing_mm:
        return st
    factor = st.slice_spacing_mm / spacing
    data = st.model_dump(mode="python")
    data["slice_spacing_mm"] = spacing
    data["bond"]["normal_stiffness_N_per_m3"] = st.bond.normal_stiffness_N_per_m3 * factor
    data["bond"]["tangential_stiffness_N_per_m3"] = st.bond.tangential_stiffness_N_per_m3 * factor
    try:
        return StalkSection.model_validate(data)
    except ValueError as exc:
        raise StudyError(f"sliding.slice_spacing_mm = {spacing}: {str(exc).splitlines()[-1]}") from None


def _columns(model: StalkModel, plate: PlateGeometry) -> list[float]:
    """Distinct x of the bumps within the stalk's length (the columns of the contact time
    fraction); empty on a smooth plate."""
    if not plate.n_bumps:
        return []
    x = model.positions_m[:, 0]
    xs = np.unique(np.round(plate.centres_xy_m[:, 0], 9))
    return [float(v) for v in xs if x.min() - 1e-9 <= v <= x.max() + 1e-9]


def _column_spacing_m(study: Study) -> float:
    """Spacing of the bump columns along the stalk (x) of the study's lattice, also on a smooth
    plate: the width of the support bins of the contact time fraction (one definition on both
    plates).  Rows along y: columns every p sqrt(3)/2; rows along x: every p / 2."""
    pl = study.plate
    pitch = (pl.bump_diameter_mm + pl.bump_spacing_mm if pl.spacing_mode == "gap" else pl.bump_spacing_mm) * MM
    return pitch * math.sqrt(3.0) / 2.0 if pl.row_direction == "y" else pitch / 2.0


def _rotation_free(study: Study) -> bool:
    return study.sliding.sphere_rotation == "free"


def _marked_atoms(model: StalkModel, d_s: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Atom ids of the lower half (1-based), indices of the bottom strand (0-based) and the id of
    the tracked atom (bottom strand, middle slice)."""
    axis_z = float(model.axis_origin_m[2])
    lowside = np.flatnonzero(model.positions_m[:, 2] <= axis_z + 1e-9) + 1
    bottom_strand = np.flatnonzero(
        model.positions_m[:, 2] - model.diameters_m / 2 <= model.lowest_point_m() + 0.25 * d_s
    )
    mid_slice = model.n_slices // 2
    candidates = bottom_strand[model.slice_of_atom[bottom_strand] == mid_slice]
    track_id = int(candidates[0] if len(candidates) else bottom_strand[0]) + 1
    return lowside, bottom_strand, track_id


# ------------------------------------------------------------------ the typed set-up
#: a value of the params or of sliding_setup.json (plain JSON)
JsonValue: TypeAlias = "None | bool | int | float | str | Sequence[JsonValue] | Mapping[str, JsonValue]"


@dataclass(frozen=True)
class StrokeSchedule:
    """Steps of a sliding run: per sample, per contact sample, per stroke, of settling and of the
    transient (whole sample windows, strokes as whole windows: no window straddles a reversal)."""

    timestep_s: float
    sample_every: int
    contact_every: int
    stroke_steps: int
    settle_steps: int
    transient_steps: int
    n_strokes: int
    speed_m_per_s: float

    @property
    def total_steps(self) -> int:
        return self.settle_steps + self.n_strokes * self.stroke_steps

    @property
    def thermo_every(self) -> int:
        return max(self.sample_every, self.total_steps // 20 // self.sample_every * self.sample_every)

    def strokes(self) -> list[dict[str, float | int]]:
        """The deck's strokes: +v, -v, ... one stroke each."""
        v = self.speed_m_per_s
        return [
            {"velocity_m_per_s": v if k % 2 == 0 else -v, "steps": self.stroke_steps} for k in range(self.n_strokes)
        ]


def stroke_schedule(study: Study, dt: float) -> StrokeSchedule:
    """The schedule of the study's sliding run at timestep ``dt`` (checked against max_steps)."""
    sl = study.sliding
    slide_time_s = sl.settle_time_s + sl.strokes * sl.stroke_mm / sl.speed_mm_per_s
    check_count(
        "sliding steps",
        slide_time_s / dt,
        study.engine.limits.max_steps,
        "engine.limits.max_steps",
        f"a timestep of {dt:.3g} s over {slide_time_s:.3g} s",
    )
    sample_every = max(1, round(1.0 / (sl.sample_rate_Hz * dt * ARCHARD_EVERY))) * ARCHARD_EVERY
    contact_every = max(sample_every, int(round(1.0 / (sl.contact_sample_rate_Hz * dt)) // sample_every * sample_every))
    speed = sl.speed_mm_per_s * MM
    stroke_windows = max(1, round(sl.stroke_mm * MM / speed / (sample_every * dt)))
    settle_steps = max(1, round(sl.settle_time_s / (sample_every * dt))) * sample_every
    transient_steps = round(sl.transient_mm * MM / speed / (sample_every * dt)) * sample_every
    return StrokeSchedule(
        dt, sample_every, contact_every, stroke_windows * sample_every, settle_steps, transient_steps, sl.strokes, speed
    )


@dataclass(frozen=True)
class PlacedStalk:
    """The stalk on the plate (model in place) and the atoms the deck and the metrics mark."""

    model: StalkModel
    section: StalkSection
    y_start_m: float
    #: atom ids (1-based) of the lower half, of the bottom strand; the tracked atom's id
    lowside_ids: tuple[int, ...]
    bottom_ids: tuple[int, ...]
    track_atom_id: int

    @property
    def sphere_diameter_m(self) -> float:
        return self.section.sphere_diameter_mm * MM

    @property
    def top_m(self) -> float:
        """Height of the stalk's highest point."""
        return float(np.max(self.model.positions_m[:, 2] + self.model.diameters_m / 2))


def placed_stalk(study: Study, seed: int, plate_top_m: float) -> PlacedStalk:
    """The stalk on the plate: bottom strand down, lowest point START_GAP_M above the plate's
    highest point, axis at y = start of the first stroke (+ seeded jitter)."""
    sl = study.sliding
    section = sliding_stalk_section(study)
    model = build_stalk(section, sl.stalk_length_mm * MM)
    y_start = sl.start_offset_mm * MM - sl.stroke_mm * MM / 2
    if seed:
        rng = np.random.default_rng(seed)
        shift_x = (rng.random() - 0.5) * model.slice_spacing_m
        y_start += (rng.random() - 0.5) * 2 * SEED_Y_JITTER_M
        model = model.translated((shift_x, 0.0, 0.0))
    model = model.translated((0.0, y_start, plate_top_m + START_GAP_M - model.lowest_point_m()))
    lowside, bottom_strand, track_id = _marked_atoms(model, section.sphere_diameter_mm * MM)
    return PlacedStalk(
        model, section, y_start, tuple(int(i) for i in lowside), tuple(int(i) + 1 for i in bottom_strand), track_id
    )


@dataclass(frozen=True)
class AtomType:
    """One more atom type (after the base four): its material and its row of every pair table
    (the values with types 1..n, then with itself).  ``k_finnie`` None: that table keeps its size
    (it is read on the mesh path only; the grit kind refuses the mesh and has always kept it)."""

    youngs_Pa: float
    poisson: float
    restitution: tuple[float, ...]
    friction: tuple[float, ...]
    rolling_friction: tuple[float, ...]
    cohesion_J_per_m3: tuple[float, ...]
    k_finnie: tuple[float, ...] | None = None


def _grown(table: tuple[float, ...], row: Sequence[float]) -> tuple[float, ...]:
    """A row-major n x n symmetric pair table grown to n + 1 with ``row`` (n partners + itself)."""
    n = len(row) - 1
    if n * n != len(table):
        raise ValueError(f"pair table of {len(table)} values: not {n} x {n}")
    old = np.asarray(table, float).reshape(n, n)
    new = np.zeros((n + 1, n + 1))
    new[:n, :n] = old
    new[n, :] = new[:, n] = np.asarray(row, float)
    return tuple(float(v) for v in new.ravel())


@dataclass(frozen=True)
class PairTables:
    """Per-type materials and row-major per-type-pair contact tables (the deck's `m1`..`m7`)."""

    youngs_Pa: tuple[float, ...]
    poisson: tuple[float, ...]
    restitution: tuple[float, ...]
    friction: tuple[float, ...]
    rolling_friction: tuple[float, ...]
    cohesion_J_per_m3: tuple[float, ...]
    k_finnie: tuple[float, ...]

    @property
    def n_types(self) -> int:
        return len(self.youngs_Pa)

    def with_type(self, extra: AtomType) -> PairTables:
        return PairTables(
            (*self.youngs_Pa, extra.youngs_Pa),
            (*self.poisson, extra.poisson),
            _grown(self.restitution, extra.restitution),
            _grown(self.friction, extra.friction),
            _grown(self.rolling_friction, extra.rolling_friction),
            _grown(self.cohesion_J_per_m3, extra.cohesion_J_per_m3),
            self.k_finnie if extra.k_finnie is None else _grown(self.k_finnie, extra.k_finnie),
        )

    def params(self) -> dict[str, JsonValue]:
        out: dict[str, JsonValue] = {
            name: list(getattr(self, name))
            for name in (
                "youngs_Pa",
                "poisson",
                "restitution",
                "friction",
                "rolling_friction",
                "cohesion_J_per_m3",
                "k_finnie",
            )
        }
        if self.n_types != len(BASE_TYPES):  # the template's default: 4 types (today's decks, same hash)
            out["n_types"] = self.n_types
        return out


#: the base deck's atom types (type i + 1): stalk, bump spheres, bottom plate, load plate
BASE_TYPES = ("stalk", "bump", "plate", "load_plate")


def _pair_table(pairs: dict[tuple[int, int], float], default: float) -> tuple[float, ...]:
    """A row-major 4 x 4 per-type-pair table (symmetric)."""
    table = [[default] * 4 for _ in range(4)]
    for (i, j), value in pairs.items():
        table[i - 1][j - 1] = table[j - 1][i - 1] = value
    return tuple(v for row in table for v in row)


def anchor_atom_type(pairs: PairTables) -> AtomType:
    """The anchors of rigid slices as one more type: the stalk's material and the stalk's row of
    every table (the deck excludes the type from every contact, so the values are never used)."""
    n = pairs.n_types

    def stalk_row(table: tuple[float, ...]) -> tuple[float, ...]:
        return (*table[:n], table[0])

    return AtomType(
        pairs.youngs_Pa[0],
        pairs.poisson[0],
        stalk_row(pairs.restitution),
        stalk_row(pairs.friction),
        stalk_row(pairs.rolling_friction),
        stalk_row(pairs.cohesion_J_per_m3),
        stalk_row(pairs.k_finnie) if len(pairs.k_finnie) == n * n else None,
    )


def base_pair_tables(study: Study) -> PairTables:
    """The four base types' materials and contact tables (stalk-steel everywhere it touches)."""
    mat, sl = study.materials, study.sliding
    mu, mu_r, e = mat.stalk_steel_friction, mat.stalk_steel_rolling_friction, mat.stalk_steel_restitution
    w = sl.cohesion_energy_density_J_per_m3
    return PairTables(
        (mat.stalk_youngs_modulus_Pa, *[mat.steel_youngs_modulus_Pa] * 3),
        (mat.stalk_poisson_ratio, *[mat.steel_poisson_ratio] * 3),
        _pair_table({}, e),
        _pair_table({(1, 2): mu, (1, 3): mu, (1, 4): mat.load_plate_friction}, mu),
        _pair_table({(1, 2): mu_r, (1, 3): mu_r, (1, 4): 0.0}, 0.0),
        _pair_table({(1, 2): w, (1, 3): w}, 0.0),
        _pair_table({}, 1.0),
    )


@dataclass(frozen=True)
class PlateFiles:
    """The plate's mesh as the run folder holds it: STL bytes, triangle table text, count."""

    stl: bytes
    triangles_csv: str
    n_triangles: int


#: plates built per process, keyed by what they are built from (a design's replicates and a rerun
#: of a finished study share one plate: its mesh is the costliest part of a spec)
_PLATES: dict[tuple[str, Region, float, int], tuple[PlateGeometry, PlateFiles]] = {}
_PLATES_KEPT = 16


def plate_and_files(study: Study) -> tuple[PlateGeometry, PlateFiles]:
    """The study's sliding plate (bumps within reach of the swept strip) and its mesh files:
    pure functions of the plate section, the strip and the limits, so built once per plate."""
    pl = study.plate
    mesh_path = pl.representation == "mesh"
    region, reach = swept_region(study), bump_reach_m(study)
    key = (pl.model_dump_json(), region, reach, study.engine.limits.max_triangles)
    found = _PLATES.get(key)
    if found is not None:
        return found
    plate = build_plate(study)
    mesh = plate_mesh(
        plate,
        pl.mesh_segments,
        flat_cell_m=pl.mesh_flat_cell_mm * MM if mesh_path else MAP_FLAT_CELL_M,
        max_triangles=study.engine.limits.max_triangles,
    )
    built = (
        plate,
        PlateFiles(stl_bytes(mesh, "bionic_plate", binary=not mesh_path), triangle_csv(mesh), mesh.n_triangles),
    )
    while len(_PLATES) >= _PLATES_KEPT:
        _PLATES.pop(next(iter(_PLATES)))
    _PLATES[key] = built
    return built


@dataclass(frozen=True)
class SlidingSetup:
    """One sliding run as objects until the deck is written: the plate, the placed stalk, the
    schedule, the pair tables and the atoms beside the stalk (bump spheres, a variant's own)."""

    study: Study
    seed: int
    plate: PlateGeometry
    plate_files: PlateFiles
    stalk: PlacedStalk
    schedule: StrokeSchedule
    pairs: PairTables
    atoms: tuple[ExtraAtom, ...]
    n_bump_atoms: int
    #: rigid slices: the anchors' atom type (the last one, after a variant's types); None: truss
    anchor_type: int | None = None

    @property
    def rigid(self) -> bool:
        return self.anchor_type is not None

    @property
    def contact_radius_m(self) -> float:
        """Radius of the stalk's contact spheres: a truss sphere's, or a rigid slice's core bead."""
        rigid = self.stalk.model.rigid
        return rigid.contact_radius_m if rigid is not None else self.stalk.sphere_diameter_m / 2

    def with_anchors(self) -> SlidingSetup:
        """Rigid slices: one more atom type for the anchors (stalk material, never in contact)."""
        pairs = self.pairs.with_type(anchor_atom_type(self.pairs))
        return replace(self, pairs=pairs, anchor_type=pairs.n_types)

    @property
    def mesh_path(self) -> bool:
        return self.study.plate.representation == "mesh"

    @property
    def sphere_bumps(self) -> bool:
        return self.plate.n_bumps > 0 and not self.mesh_path

    @property
    def load_plate_z_m(self) -> float:
        return self.stalk.top_m + SERVO_GAP_M

    @property
    def stroke_m(self) -> float:
        return self.schedule.stroke_steps * self.schedule.timestep_s * self.schedule.speed_m_per_s

    def box_m(self) -> tuple[float, float, float, float, float, float]:
        margin, plate = 5 * MM, self.plate
        return (
            -plate.length_m / 2 - margin,
            plate.length_m / 2 + margin,
            -plate.width_m / 2 - margin,
            plate.width_m / 2 + margin,
            -plate.bump_diameter_m - margin,
            self.load_plate_z_m + margin,
        )

    def with_type(self, extra: AtomType) -> SlidingSetup:
        return replace(self, pairs=self.pairs.with_type(extra))

    def with_atoms(self, atoms: Sequence[ExtraAtom]) -> SlidingSetup:
        return replace(self, atoms=(*self.atoms, *atoms))

    def shared(self) -> dict[str, JsonValue]:
        """The entries both the params and sliding_setup.json hold (written once here)."""
        sl, sch = self.study.sliding, self.schedule
        return {
            "seed": int(self.seed),
            "representation": self.study.plate.representation,
            "timestep_s": sch.timestep_s,
            "sample_every": sch.sample_every,
            "contact_every": sch.contact_every,
            "settle_steps": sch.settle_steps,
            "track_atom_id": self.stalk.track_atom_id,
            "load_N": sl.load_N,
            "load_mode": sl.load_mode,
        }

    def params(self) -> dict[str, JsonValue]:
        """The deck's params (SI numbers; the template's context besides `files`)."""
        sl, sch, model = self.study.sliding, self.schedule, self.stalk.model
        d_s, n_stalk = self.stalk.sphere_diameter_m, model.n_atoms
        params: dict[str, JsonValue] = {
            **self.shared(),
            **self.pairs.params(),
            "comm_cutoff_m": 1.2 * model.max_bond_length_m() + d_s,
            "skin_m": 0.25 * d_s,
            "gravity_m_per_s2": GRAVITY,
            "cohesion": sl.cohesion_energy_density_J_per_m3 > 0,
            "rotation_free": _rotation_free(self.study),
            "has_bump_spheres": self.sphere_bumps,
            "load_per_atom_N": sl.load_N / n_stalk,
            "load_plate_z_m": self.load_plate_z_m,
            "servo_vel_max_m_per_s": SERVO_VEL_MAX_M_PER_S,
            "servo_kp": SERVO_KP,
            "lowside_ids": list(self.stalk.lowside_ids),
            "settle_damping_N_s_per_m": float(model.mass_kg() / SETTLE_TAU_S / n_stalk),
            "strokes": sch.strokes(),
            "archard_every": ARCHARD_EVERY,
            "series_every": SERIES_EVERY,
            "thermo_every": sch.thermo_every,
            "plate_kind": self.plate.kind,  # identity / provenance only (not used by the template)
        }
        if sl.trajectory_rate_Hz > 0:  # only then: a study without a dump renders today's deck, same hash
            params["trajectory_every"] = max(1, round(1.0 / (sl.trajectory_rate_Hz * sch.timestep_s)))
        if self.anchor_type is not None:  # only then: a truss run's params and deck are those of before
            params.update(anchor_type=self.anchor_type, first_slice_molecule=FIRST_SLICE_MOL)
        return params

    def record(self) -> dict[str, JsonValue]:
        """sliding_setup.json: what the post-processing needs to know about the run."""
        study, sl, wear, sch = self.study, self.study.sliding, self.study.wear, self.schedule
        model, plate, section = self.stalk.model, self.plate, self.stalk.section
        rot = _rotation_free(study)
        record: dict[str, JsonValue] = {
            **self.shared(),
            "plate": plate.describe(),
            "bump_centres_m": plate.sphere_centres_m().tolist(),
            "bump_radius_m": plate.bump_radius_m,
            "n_stalk_atoms": model.n_atoms,
            "n_bump_atoms": self.n_bump_atoms,
            "stalk_sphere_radius_m": self.contact_radius_m,
            "stalk_mass_kg": model.mass_kg(),
            "stalk_weight_N": model.mass_kg() * GRAVITY,
            "stalk_length_m": model.length_m,
            "slice_spacing_m": model.slice_spacing_m,
            "stalk_slice_spacing_m": study.stalk.slice_spacing_mm * MM,
            "bond_normal_stiffness_N_per_m3": section.bond.normal_stiffness_N_per_m3,
            "bond_tangential_stiffness_N_per_m3": section.bond.tangential_stiffness_N_per_m3,
            "EI_N_m2": model.springs.EI_truss_N_m2 if model.springs else math.nan,
            "bottom_atom_ids": list(self.stalk.bottom_ids),
            "slice_of_atom": [int(i) for i in model.slice_of_atom],
            "contact_columns_x_m": _columns(model, plate),
            "stable_timestep_s": model.stable_timestep_s(),
            "stroke_steps": sch.stroke_steps,
            "strokes": sch.n_strokes,
            "transient_steps": sch.transient_steps,
            "speed_m_per_s": sch.speed_m_per_s,
            "stroke_m": self.stroke_m,
            "y_start_m": self.stalk.y_start_m,
            "sliding_friction": study.materials.stalk_steel_friction,
            "rolling_friction": study.materials.stalk_steel_rolling_friction if rot else 0.0,
            "sphere_rotation": sl.sphere_rotation,
            "archard_K": wear.archard_K,
            "hardness_Pa": wear.hardness_Pa,
            "test_duration_h": wear.test_duration_h,
            "finnie_weight": wear.finnie_weight,
            "steel_density_kg_per_m3": study.materials.steel_density_kg_per_m3,
            "mesh_triangles": self.plate_files.n_triangles,
            "engine_reads_plate_stl": self.mesh_path,
            # support metrics and wear mechanisms (docs/wear-mechanisms.md)
            "stalk_contact_radius_m": (wear.stalk_contact_radius_mm or study.stalk.outer_diameter_mm / 2) * MM,
            "contact_bin_width_m": _column_spacing_m(study),
        }
        if wear.mechanisms:  # only then: the default runs keep their identity
            record.update({"wear_mechanisms": list(wear.mechanisms), **mechanism_registry.setup_parameters(wear)})
        if self.rigid:
            record.update(stalk_representation="rigid_slices", first_slice_molecule=FIRST_SLICE_MOL)
        return record


def sliding_setup(study: Study, seed: int = 0) -> SlidingSetup:
    """The typed set-up of one sliding run of ``study`` (plate kind from ``study.plate.kind``).

    ``seed`` perturbs only the stalk's initial placement (a shift along its axis by up to half
    a slice spacing and of the stroke start by up to 0.25 mm), so centre replicates of a design
    differ without changing the physics.  seed 0 is the unperturbed placement."""
    plate, files = plate_and_files(study)
    stalk = placed_stalk(study, seed, plate.top_m)
    _check_fits(study, stalk.model)
    dt = timestep_for(stalk.model, study.engine.timestep_safety, study.engine.timestep_s)
    bumps: tuple[ExtraAtom, ...] = ()
    if plate.n_bumps > 0 and study.plate.representation != "mesh":
        rho = study.materials.steel_density_kg_per_m3
        bumps = tuple(
            ExtraAtom(BUMP_TYPE, BUMP_MOL, (float(x), float(y), float(z)), plate.bump_diameter_m, rho)
            for x, y, z in plate.sphere_centres_m()
        )
    return SlidingSetup(
        study, int(seed), plate, files, stalk, stroke_schedule(study, dt), base_pair_tables(study), bumps, len(bumps)
    )


@dataclass(frozen=True)
class Addition:
    """What a variant adds to the base run: params, sliding_setup.json entries, input files,
    outputs, mesh triangle counts; ``drop_params`` names base params its deck does not use."""

    params: Mapping[str, JsonValue] = field(default_factory=dict)
    setup: Mapping[str, JsonValue] = field(default_factory=dict)
    inputs: Mapping[str, str | bytes] = field(default_factory=dict)
    outputs: tuple[str, ...] = ()
    mesh_triangles: Mapping[str, int] = field(default_factory=dict)
    drop_params: tuple[str, ...] = ()

    def __add__(self, other: Addition) -> Addition:
        return Addition(
            {**self.params, **other.params},
            {**self.setup, **other.setup},
            {**self.inputs, **other.inputs},
            (*self.outputs, *other.outputs),
            {**self.mesh_triangles, **other.mesh_triangles},
            (*self.drop_params, *other.drop_params),
        )


def identity_inputs(setup: SlidingSetup, extra: Addition) -> dict[str, str | bytes]:
    """The run folder's input files of a set-up (the plate's files come built and cached)."""
    study = setup.study
    inputs: dict[str, str | bytes] = {
        DATA_FILE: stalk_data_file(
            setup.stalk.model,
            setup.box_m(),
            n_atom_types=setup.pairs.n_types,
            stalk_type=STALK_TYPE,
            stalk_molecule=FIRST_SLICE_MOL if setup.rigid else STALK_MOL,
            extra_atoms=setup.atoms,
            anchor_type=setup.anchor_type,
        ),
        PLATE_STL: setup.plate_files.stl,
        PLATE_TRIANGLES_CSV: setup.plate_files.triangles_csv,
    }
    if study.sliding.load_mode != "addforce":
        inputs[LOAD_PLATE_STL] = _load_plate_stl(study, setup.load_plate_z_m, setup.stalk.y_start_m)
    inputs.update(extra.inputs)
    inputs[SETUP_FILE] = json.dumps({**setup.record(), **extra.setup}, indent=2, sort_keys=True) + "\n"
    return inputs


def sliding_run_spec(kind: RunKind, setup: SlidingSetup, extra: Addition = Addition()) -> RunSpec:
    """The RunSpec of a set-up plus a variant's addition: the one place a sliding spec is written."""
    params = {**setup.params(), **extra.params}
    for name in extra.drop_params:
        params.pop(name, None)
    outputs = [TIMESERIES_FILE, CONTACTS_ATOMS]
    if setup.sphere_bumps:
        outputs.append(CONTACTS_PAIR)
    if setup.mesh_path:
        outputs += [CONTACTS_WALL, FINNIE_VTK, ARCHARD_DECK]
    if "trajectory_every" in params:
        outputs.append(FILES["trajectory"])
    mesh_triangles: dict[str, int] = {"bot": setup.plate_files.n_triangles} if setup.mesh_path else {}
    if setup.study.sliding.load_mode != "addforce":
        mesh_triangles["top"] = 2
    return kind.run_spec(
        params,
        identity_inputs(setup, extra),
        outputs=tuple(dict.fromkeys([*outputs, *extra.outputs])),
        mesh_triangles={**mesh_triangles, **extra.mesh_triangles},
    )


def sliding_spec(study: Study, seed: int = 0) -> RunSpec:
    """The RunSpec of one sliding run of ``study`` (see `sliding_setup`)."""
    return KIND.spec(study, seed)


def _load_plate_stl(study: Study, z_m: float, y_start_m: float) -> bytes:
    """A flat rectangle (2 triangles) above the stalk covering its whole swept strip."""
    from bionic.geometry.plate import PlateMesh

    sl = study.sliding
    half_x = sl.stalk_length_mm * MM / 2 + 2 * MM
    r = study.stalk.outer_diameter_mm * MM / 2
    y_lo, y_hi = y_start_m - r - 2 * MM, y_start_m + sl.stroke_mm * MM + r + 2 * MM
    corners = np.array([[-half_x, y_lo, z_m], [half_x, y_lo, z_m], [half_x, y_hi, z_m], [-half_x, y_hi, z_m]])
    tris = np.array([[corners[0], corners[2], corners[1]], [corners[0], corners[3], corners[2]]])
    return stl_bytes(PlateMesh(tris, np.zeros(2, dtype=int), closed=False), "bionic_load_plate")


def _read_json(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def read_setup(folder: Path) -> dict[str, Any]:
    """The run's sliding_setup.json (what the post-processing needs to know about the run)."""
    setup = _read_json(Path(folder) / SETUP_FILE)
    if not setup:
        raise EngineError(f"{folder}: not a sliding run folder (no {SETUP_FILE})", str(folder))
    return setup


def parse_sliding(folder: Path) -> Parsed:
    """A run's metrics and derived tables from its outputs (nothing written, no caching)."""
    import pandas as pd

    from bionic.geometry.plate import nearest_triangle
    from bionic.metrics import sliding as sm
    from bionic.metrics import wear as wm

    folder = Path(folder)
    setup = read_setup(folder)
    schedule = sm.Schedule.from_setup(setup)
    ts = sm.read_timeseries(folder / TIMESERIES_FILE, schedule)
    metrics: dict[str, float] = {}
    metrics.update(sm.force_metrics(ts))
    vib, spectrum = sm.vibration_metrics(ts, schedule)
    metrics.update(vib)
    triangles = pd.read_csv(folder / PLATE_TRIANGLES_CSV)
    contacts = sm.read_contacts(
        folder,
        setup,
        triangles["body"].to_numpy(),
        {"atoms": CONTACTS_ATOMS, "pair": CONTACTS_PAIR, "wall": CONTACTS_WALL},
    )
    steps = schedule.contact_steps()
    sample_dt = schedule.contact_every * schedule.timestep_s
    # Finnie over the whole run (settling, transient and steady), as the engine accumulates it
    all_steps = np.arange(schedule.contact_every, schedule.total_steps + 1, schedule.contact_every)
    finnie_run = float(wm.finnie_rates(contacts[contacts["step"].isin(all_steps)]).sum() * sample_dt)
    contacts_all = contacts
    contacts = contacts[contacts["step"].isin(steps)].reset_index(drop=True)
    cm, per_step = sm.contact_metrics(
        contacts,
        steps,
        np.asarray(setup["bottom_atom_ids"]),
        np.asarray(setup["slice_of_atom"]) if "slice_of_atom" in setup else None,
        np.asarray(setup["contact_columns_x_m"]) if "contact_columns_x_m" in setup else None,
    )
    metrics.update(cm)
    steady_time = metrics["steady_time_s"]
    metrics.update(wm.wear_summary(contacts, setup, steady_time, sample_dt))
    if "contact_bin_width_m" in setup:  # one contact-time definition, baselines, mechanisms
        from bionic.metrics.mechanisms import evaluate as mech

        metrics.update(sm.run_support_metrics(contacts, steps, schedule, setup))
        params = json.loads((folder / PARAMS).read_text(encoding="utf-8"))["params"]
        metrics.update(mech.run_mechanism_metrics(contacts_all, steps, setup, params, steady_time))
    K, H = float(setup["archard_K"]), float(setup["hardness_Pa"])
    metrics["archard_expected_m3"] = K * metrics["normal_force_total_mean_N"] * metrics["sliding_distance_m"] / H
    if setup["representation"] == "mesh":
        deck = _deck_archard(folder / ARCHARD_DECK, schedule, ts)
        metrics["archard_volume_deck_m3"] = K / H * deck
        metrics["finnie_integral_engine_N_m"] = wm.engine_finnie_integral_N_m(
            folder / FINNIE_VTK, triangles["area_m2"].to_numpy()
        )
        # the engine accumulates over the whole run (all strokes); as a rate per sliding second:
        sliding_time = schedule.strokes * schedule.stroke_steps * schedule.timestep_s
        metrics["finnie_rate_engine_N_m_per_s"] = metrics["finnie_integral_engine_N_m"] / sliding_time
    else:
        metrics["archard_volume_deck_m3"] = math.nan
        metrics["finnie_integral_engine_N_m"] = math.nan
        metrics["finnie_rate_engine_N_m_per_s"] = math.nan
    metrics["finnie_rate_N_m_per_s"] = metrics["finnie_integral_N_m"] / steady_time if steady_time > 0 else math.nan
    metrics["finnie_integral_run_N_m"] = finnie_run

    # per-triangle and per-body wear
    if setup["representation"] == "mesh":
        tri_of_contact = contacts["triangle"].to_numpy()
    else:
        centroids = triangles[["x_m", "y_m", "z_m"]].to_numpy()
        tri_of_contact = nearest_triangle(
            centroids,
            triangles["body"].to_numpy(),
            contacts[["cx_m", "cy_m", "cz_m"]].to_numpy(),
            contacts["body"].to_numpy(),
        )
    wear_tri = wm.per_element_wear(contacts, triangles, tri_of_contact, sample_dt, K, H)
    centres = np.asarray(setup["bump_centres_m"], dtype=float).reshape(-1, 3)[:, :2]
    wear_bodies = wm.per_body_wear(contacts, len(centres) + 1, sample_dt, K, H, centres)
    metrics["archard_depth_max_m"] = float(wear_tri["archard_depth_m"].max()) if len(wear_tri) else 0.0
    bumps = wear_bodies[wear_bodies["body"] > 0]
    metrics["archard_volume_bumps_m3"] = float(bumps["archard_volume_m3"].sum())
    metrics["archard_volume_flat_m3"] = float(wear_bodies.loc[wear_bodies["body"] == 0, "archard_volume_m3"].sum())

    # inputs needed to check the numbers
    plate = setup["plate"]
    metrics.update(
        {
            "load_N": float(setup["load_N"]),
            "stalk_weight_N": float(setup["stalk_weight_N"]),
            "sliding_friction": float(setup["sliding_friction"]),
            "rolling_friction": float(setup["rolling_friction"]),
            "archard_K": K,
            "hardness_Pa": H,
            "test_duration_h": float(setup["test_duration_h"]),
            "finnie_weight": float(setup["finnie_weight"]),
            "timestep_s": schedule.timestep_s,
            "speed_m_per_s": schedule.speed_m_per_s,
            "stroke_m": float(setup["stroke_m"]),
            "strokes": float(schedule.strokes),
            "n_bumps": float(plate["n_bumps"]),
            "bump_diameter_m": float(plate["bump_diameter_m"]) if plate["n_bumps"] else 0.0,
            "bump_pitch_m": float(plate["bump_pitch_m"]) if plate["n_bumps"] else 0.0,
            "bump_height_m": float(plate["bump_height_m"]),
            "stalk_atoms": float(setup["n_stalk_atoms"]),
            "slice_spacing_m": float(setup["slice_spacing_m"]),
            "seed": float(setup["seed"]),
            "mesh_triangles": float(setup["mesh_triangles"]),
            "plate_smooth": 1.0 if plate["plate_kind"] == "smooth" else 0.0,
            "representation_mesh": 1.0 if setup["representation"] == "mesh" else 0.0,
        }
    )

    tables = {
        TIMESERIES_CSV: ts.copy(),
        CONTACTS_CSV: per_step.assign(t_s=per_step["step"] * schedule.timestep_s),
        SPECTRUM_CSV: spectrum,
        WEAR_TRIANGLES_CSV: wear_tri,
        WEAR_BODIES_CSV: wear_bodies,
    }
    return Parsed({k: float(v) for k, v in metrics.items()}, tables)


def _deck_archard(path: Path, schedule: Any, ts: Any) -> float:
    """Steady-window integral of the deck's Archard integrand sum |F x v| [N m]."""
    from bionic.outputs import read_table_file

    table = read_table_file(path)
    step = table.iloc[:, 0].to_numpy().astype(int)
    rate = table["c_arch"].to_numpy()
    window_s = schedule.sample_every * schedule.timestep_s
    steady = set(ts.loc[ts["steady"], "step"].astype(int))
    keep = np.array([s in steady for s in step])
    return float(rate[keep].sum() * window_s)


class SlidingKind(RunKind):
    """The sliding kind; a variant (another module) subclasses it and overrides the hooks below
    (`check`, `extra_types`, `extra_atoms`, `drive`, `additions`) plus its template, which
    includes the shared deck blocks (templates/_sliding_*.j2)."""

    name = "sliding"
    template = "sliding.lmp.j2"
    files = FILES
    experiment = "sliding"
    #: 2: one contact-time definition on both plates, rigid baselines, wear-mechanism columns;
    #: 3: track engagement at the middle of each sample's sliding (was its start);
    #: 4: vibration_frequency_resolution_Hz;
    #: 5: the run-in's curve (K calibrated, caps wearing flat on the stage loop's worn-cap contact)
    #: and its height-left columns; 6: the run-in's level curves (its mass loss over K, for reconcile)
    version = 6

    # ------------------------------------------------------------------- variant hooks
    def check(self, study: Study) -> None:
        """Refuse a study this kind cannot simulate (StudyError naming the field)."""

    def extra_types(self, setup: SlidingSetup) -> tuple[AtomType, ...]:
        """Atom types after the base four (types 5, 6, ...)."""
        return ()

    def extra_atoms(self, setup: SlidingSetup) -> tuple[ExtraAtom, ...]:
        """Atoms written after the stalk and the bump spheres (set-up with the extra types)."""
        return ()

    def drive(self, setup: SlidingSetup) -> Addition:
        """How the stalk is moved; the base kind's drive (y velocity prescribed) is in its deck."""
        return Addition()

    def additions(self, setup: SlidingSetup) -> Addition:
        """Anything else the variant's deck and post-processing need (set-up with its atoms)."""
        return Addition()

    # ------------------------------------------------------------------------ the spec
    def set_up(self, study: Study, seed: int = 0) -> SlidingSetup:
        """The typed set-up of this kind's run: the base set-up with the variant's types and atoms."""
        self.check(study)
        setup = sliding_setup(study, seed)
        for extra in self.extra_types(setup):
            setup = setup.with_type(extra)
        if setup.stalk.model.rigid is not None:
            setup = setup.with_anchors()
        return setup.with_atoms(self.extra_atoms(setup))

    def spec(self, study: Study | None, seed: int = 0) -> RunSpec:
        if study is None:
            raise StudyError(f"a {self.name} run needs a study")
        setup = self.set_up(study, seed)
        return sliding_run_spec(self, setup, self.drive(setup) + self.additions(setup))

    def parse(self, folder: Path) -> Parsed:
        return parse_sliding(folder)

    def decode(self, stored: dict[str, Any]) -> dict[str, Any]:
        return {k: (math.nan if v is None else float(v)) for k, v in stored.items()}


KIND = SlidingKind()


def read_sliding_metrics(folder: Path) -> dict[str, float]:
    """The metrics of a done sliding run: metrics.json if it is current, else computed from the
    run's outputs and stored (atomically) together with the derived CSV tables."""
    return KIND.read(folder)
