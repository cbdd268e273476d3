"""Size caps: every derived size of a study is bounded before anything is built.

A study file is untrusted and a typo (`slice_spacing_mm: 1e-6`) should not try to allocate a
hundred million spheres.  `study_sizes` derives each size from the fields alone (cheap
arithmetic, no geometry is built); the `Study` model refuses a study whose size exceeds its
`engine.limits.*` bound with one line naming the field, the resulting count and the limit to
raise on purpose.  Sizes that need the built geometry (the timestep of the bond network, the
mesh's triangles) are checked with `check_count` by the code that knows them, still before the
expensive step (docs/security.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from bionic.errors import StudyError
from bionic.study.base import Section, field

#: a `bionic.study.model.Study` (not imported: the model imports this module)
StudyLike = Any


class LimitsSection(Section):
    """Upper bounds of derived sizes; raise one on purpose for a bigger model."""

    max_spheres: int = field(200_000, "most stalk spheres of one run (bending or sliding)", source="setting", ge=1)
    max_bonds: int = field(2_000_000, "most bonds of one stalk model", source="setting", ge=1)
    max_bumps: int = field(100_000, "most bump sites on the plate's hexagonal lattice", source="setting", ge=1)
    max_triangles: int = field(1_000_000, "most triangles of a plate mesh", source="setting", ge=1)
    max_steps: int = field(500_000_000, "most timesteps of one run", source="setting", ge=1)
    max_samples: int = field(2_000_000, "most samples of a recorded time series", source="setting", ge=1)
    max_rows: int = field(
        50_000_000, "most rows of a per-contact output (samples x stalk spheres)", source="setting", ge=1
    )
    max_runs: int = field(5_000, "most runs of a design", source="setting", ge=1)


@dataclass(frozen=True)
class Size:
    """One derived size: what it counts, its value, the field that drives it, its limit field."""

    what: str
    count: float
    cause: str
    limit: str


def _cause(study: StudyLike, dotted: str) -> str:
    return f"{dotted} = {study.get(dotted):g}"


def _slices(length_mm: float, spacing_mm: float) -> float:
    return length_mm / spacing_mm + 1


#: a rigid slice's mass atoms (geometry.stalk.slice_mass_atoms: RING_ATOMS; a unit test keeps
#: the two equal without this module importing the geometry)
RIGID_SLICE_MASS_ATOMS = 3


def _spheres_per_slice(study: StudyLike) -> int:
    """Core strand or (rigid slices) core bead and mass atoms, plus the outer strands or anchors."""
    if getattr(study.stalk, "representation", "truss") == "rigid_slices":
        return study.stalk.strands + 1 + RIGID_SLICE_MASS_ATOMS
    return study.stalk.strands + (1 if study.stalk.core_strand else 0)


def _bonds_per_slice(study: StudyLike) -> int:
    """Upper bound of the bonds of one slice (section_topology: chords, spokes, second chords,
    axial, two diagonals per face, core axial and ties)."""
    n = study.stalk.strands
    return 7 * n + 1 if study.stalk.core_strand else 5 * n


def _hex_sites(length_mm: float, width_mm: float, pitch_mm: float, rows_along: str) -> float:
    """Lattice sites `geometry.plate.hex_centres` enumerates before keeping those on the plate."""
    along, across = (width_mm, length_mm) if rows_along == "y" else (length_mm, width_mm)
    row_gap = pitch_mm * math.sqrt(3.0) / 2.0
    n_rows = math.floor(across / 2.0 / row_gap) + 1
    n_along = math.floor(along / 2.0 / pitch_mm) + 2
    return (2.0 * n_rows + 1) * (2.0 * n_along + 1)


def study_sizes(study: StudyLike) -> list[Size]:
    """The derived sizes of a study that follow from its fields alone (no geometry built)."""
    st, bd, sl, pl, lim = study.stalk, study.bending, study.sliding, study.plate, "engine.limits."
    sizes: list[Size] = []
    per_slice = _spheres_per_slice(study)
    bend_slices = _slices(bd.sample_length_mm, st.slice_spacing_mm)
    slide_spacing_field = "sliding.slice_spacing_mm" if sl.slice_spacing_mm is not None else "stalk.slice_spacing_mm"
    slide_slices = _slices(sl.stalk_length_mm, sl.slice_spacing_mm or st.slice_spacing_mm)
    for slices, length_field, spacing_field in (
        (bend_slices, "bending.sample_length_mm", "stalk.slice_spacing_mm"),
        (slide_slices, "sliding.stalk_length_mm", slide_spacing_field),
    ):
        cause = f"{_cause(study, spacing_field)} over {_cause(study, length_field)}"
        sizes.append(Size("stalk spheres", slices * per_slice, cause, lim + "max_spheres"))
        sizes.append(Size("bonds", slices * _bonds_per_slice(study), cause, lim + "max_bonds"))
    pitch = pl.bump_diameter_mm + pl.bump_spacing_mm if pl.spacing_mode == "gap" else pl.bump_spacing_mm
    sizes.append(
        Size(
            "bump sites",
            _hex_sites(pl.length_mm, pl.width_mm, pitch, pl.row_direction),
            f"{_cause(study, 'plate.length_mm')} x {_cause(study, 'plate.width_mm')} at a pitch of {pitch:g} mm",
            lim + "max_bumps",
        )
    )
    if pl.mesh_flat_cell_mm > 0:
        fill = 2 * (pl.length_mm / pl.mesh_flat_cell_mm) * (pl.width_mm / pl.mesh_flat_cell_mm)
        sizes.append(
            Size(
                "flat-mesh triangles",
                fill,
                f"{_cause(study, 'plate.mesh_flat_cell_mm')} over {pl.length_mm:g} x {pl.width_mm:g} mm",
                lim + "max_triangles",
            )
        )
    # the engine-side map of a sphere-bump plate is filled every 2 mm (workflows.sliding)
    sizes.append(
        Size(
            "flat-mesh triangles",
            2 * (pl.length_mm / 2.0 + 1) * (pl.width_mm / 2.0 + 1),
            f"{_cause(study, 'plate.length_mm')} x {_cause(study, 'plate.width_mm')}",
            lim + "max_triangles",
        )
    )
    slide_time_s = sl.settle_time_s + sl.strokes * sl.stroke_mm / sl.speed_mm_per_s
    slide_cause = (
        f"{slide_time_s:.3g} s of sliding ({_cause(study, 'sliding.strokes')} x "
        f"{_cause(study, 'sliding.stroke_mm')} at {_cause(study, 'sliding.speed_mm_per_s')})"
    )
    sizes.append(
        Size(
            "force samples",
            slide_time_s * sl.sample_rate_Hz,
            f"{_cause(study, 'sliding.sample_rate_Hz')} over {slide_cause}",
            lim + "max_samples",
        )
    )
    contact_samples = slide_time_s * sl.contact_sample_rate_Hz
    sizes.append(
        Size(
            "contact samples",
            contact_samples,
            f"{_cause(study, 'sliding.contact_sample_rate_Hz')} over {slide_cause}",
            lim + "max_samples",
        )
    )
    sizes.append(
        Size(
            "per-contact rows",
            contact_samples * slide_slices * per_slice,
            f"{contact_samples:.3g} contact samples x {slide_slices * per_slice:.3g} stalk spheres",
            lim + "max_rows",
        )
    )
    dt = study.engine.timestep_s
    if dt is not None:
        bend_time_s = 1.1 * bd.max_deflection_mm / bd.indenter_speed_mm_per_s
        for what, time_s, field_name in (
            ("bending steps", bend_time_s, "bending.indenter_speed_mm_per_s"),
            ("sliding steps", slide_time_s, "sliding.speed_mm_per_s"),
        ):
            sizes.append(
                Size(
                    what, time_s / dt, f"engine.timestep_s = {dt:g} over {time_s:g} s ({field_name})", lim + "max_steps"
                )
            )
    sizes.append(
        Size("design runs", _design_runs(study), "design.kind / factors / levels / center_points", lim + "max_runs")
    )
    return sizes


def _design_runs(study: StudyLike) -> float:
    """Runs of the design before any is built (pyDOE3 would allocate them all)."""
    ds = study.design
    k = len(ds.factors)
    if ds.kind == "full-factorial":
        return float(ds.levels) ** k + ds.center_points
    if ds.kind == "box-behnken":
        return 2.0 * k * (k - 1) + ds.center_points
    return 2.0**k + 2 * k + ds.center_points


def check_study_sizes(study: StudyLike) -> None:
    """Refuse the first size above its limit (one line: field, count, limit to raise)."""
    for size in study_sizes(study):
        check_count(size.what, size.count, study.get(size.limit), size.limit, size.cause)


def check_count(what: str, count: float, limit: int, limit_field: str, cause: str) -> None:
    """One size against its limit; a non-finite count (float overflow) is refused as well."""
    if not math.isfinite(count) or count > limit:
        shown = "more than 1e308" if not math.isfinite(count) else f"{count:.3g}"
        raise StudyError(
            f"{cause} gives {shown} {what}, above the limit {limit_field} = {limit} "
            f"(raise it on purpose for a bigger model)"
        )
