"""The bending kind: one three-point bending simulation of the bonded stalk.

Geometry (all from the study, SI inside): the stalk (``bending.sample_length_mm``) lies along x
on two supports at x = +-span/2 whose tops are at z = 0; the indenter starts just above the
stalk's top at midspan and moves down at constant speed.  Supports and indenter are rows of
fixed steel spheres along y (cylinders across the stalk).  The deck records the force on the
indenter and on the supports, and the z of the stalk slices bracketing midspan and each support,
so the deflection is that of the stalk's axis relative to the supports (contact compliance does
not enter the modulus).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from bionic.engine.run import PARAMS, RunSpec
from bionic.errors import StudyError
from bionic.geometry.stalk import (
    StalkModel,
    build_stalk,
    equivalent_modulus_Pa,
    second_moment_m4,
    timestep_for,
)
from bionic.geometry.stalk_data import ExtraAtom, rigid_body_file, stalk_data_file
from bionic.kinds.base import METRICS_FILE, Parsed, RunKind
from bionic.metrics.bending import BendingCurve, bending_metrics
from bionic.study import Study
from bionic.study.limits import check_count
from bionic.units import MM

#: every file of a bending run folder (inputs, the engine's output, derived files)
FILES = {
    "data": "stalk.data",
    "bodies": "rigid_bodies.txt",
    "geometry": "geometry.json",
    "output": "bending.txt",
    "curve_csv": "force_deflection.csv",
    "plot": "force_deflection.png",
    "metrics": METRICS_FILE,
}
STALK_TYPE, STEEL_TYPE = 1, 2
STALK_MOL, SUPPORT_MOL, INDENTER_MOL = 1, 2, 3
#: rigid slices: the anchors' atom type, and slice s is molecule FIRST_SLICE_MOL + s (above the tools')
ANCHOR_TYPE, FIRST_SLICE_MOL = 3, 4
#: spacing of the tool spheres along y, as a fraction of the stalk's sphere diameter
TOOL_SPACING_FRACTION = 0.25
#: initial gap between the indenter and the stalk's top, as a fraction of the max deflection
GAP_FRACTION = 0.05
#: below this r^2 the force-deflection fit has no clean linear part (a note says so)
CLEAN_FIT_R2 = 0.999


def _bracketing_slices(model: StalkModel, x: float) -> tuple[int, int]:
    xs = model.slice_positions_m()
    k = int(np.searchsorted(xs, x)) - 1
    k = min(max(k, 0), len(xs) - 2)
    return k, k + 1


def _tool_row(
    x: float, z: float, diameter: float, half_width: float, spacing: float, mol: int, density: float
) -> list[ExtraAtom]:
    count = int(math.ceil(half_width / spacing))
    return [ExtraAtom(STEEL_TYPE, mol, (x, i * spacing, z), diameter, density) for i in range(-count, count + 1)]


def bending_spec(study: Study, seed: int = 0) -> RunSpec:
    """The RunSpec of one bending run; `seed` perturbs only the stalk's placement (replicates)."""
    st, bd = study.stalk, study.bending
    span = bd.span_mm * MM
    model = build_stalk(st, bd.sample_length_mm * MM)
    if span >= model.length_m - st.sphere_diameter_mm * MM:
        raise StudyError(
            f"bending.span_mm = {bd.span_mm}: must be shorter than the modelled stalk "
            f"({model.length_m * 1e3:g} mm) minus one sphere diameter"
        )
    # a slice exactly over the left support (and, when span / a is an integer, over the right
    # one): a support between two slices acts as a partial clamp (+2.7 % stiffness measured)
    xs = model.slice_positions_m()
    model = model.translated((-span / 2 - float(xs[np.argmin(np.abs(xs + span / 2))]), 0.0, 0.0))
    model = model.placed(seed, turn=True, shift_fraction=bd.placement_jitter)
    model = model.translated((0.0, 0.0, -model.lowest_point_m()))
    d_s = st.sphere_diameter_mm * MM
    top = float(np.max(model.positions_m[:, 2] + model.diameters_m / 2))
    travel_contact = bd.max_deflection_mm * MM
    gap = GAP_FRACTION * travel_contact
    r_sup, r_ind = bd.support_diameter_mm * MM / 2, bd.indenter_diameter_mm * MM / 2
    half_width = st.outer_diameter_mm * MM
    spacing = TOOL_SPACING_FRACTION * d_s
    rho_steel = study.materials.steel_density_kg_per_m3
    supports = [
        a
        for x in (-span / 2, span / 2)
        for a in _tool_row(x, -r_sup, 2 * r_sup, half_width, spacing, SUPPORT_MOL, rho_steel)
    ]
    indenter = _tool_row(0.0, top + gap + r_ind, 2 * r_ind, half_width, spacing, INDENTER_MOL, rho_steel)

    dt_limit = model.stable_timestep_s()
    dt = timestep_for(model, study.engine.timestep_safety, study.engine.timestep_s)
    travel = gap + travel_contact
    check_count(
        "bending steps",
        travel / (bd.indenter_speed_mm_per_s * MM) / dt,
        study.engine.limits.max_steps,
        "engine.limits.max_steps",
        f"a timestep of {dt:.3g} s over {travel / (bd.indenter_speed_mm_per_s * MM):.3g} s",
    )
    steps = int(math.ceil(travel / (bd.indenter_speed_mm_per_s * MM) / dt))
    sample_every = max(1, steps // bd.samples)

    groups: dict[str, dict[str, Any]] = {}
    xs = model.slice_positions_m()
    a = model.slice_spacing_m
    support_offset = max(float(np.min(np.abs(xs - x))) / a for x in (-span / 2, span / 2))
    for label, x in (("mid", 0.0), ("left", -span / 2), ("right", span / 2)):
        for tag, s in zip(("a", "b"), _bracketing_slices(model, x)):
            ids = (model.atoms_of_slice(s) + 1).tolist()
            groups[f"{label}_{tag}"] = {"x_m": float(xs[s]), "atom_ids": ids}

    margin = 2 * d_s
    reach = max(r_sup, r_ind) * 2
    xlo = min(float(model.positions_m[:, 0].min()), -span / 2 - r_sup) - margin
    xhi = max(float(model.positions_m[:, 0].max()), span / 2 + r_sup) + margin
    box = (xlo, xhi, -half_width - reach, half_width + reach, -2 * r_sup - margin, top + gap + 2 * r_ind + margin)
    rigid = model.rigid is not None
    data = stalk_data_file(
        model,
        box,
        n_atom_types=3 if rigid else 2,
        stalk_type=STALK_TYPE,
        stalk_molecule=FIRST_SLICE_MOL if rigid else STALK_MOL,
        extra_atoms=[*supports, *indenter],
        anchor_type=ANCHOR_TYPE if rigid else None,
    )

    springs = model.springs
    if springs is None:  # a programming error: build_stalk always sets them, translated/placed keep them
        raise RuntimeError("the stalk model has no truss springs (build_stalk sets them)")
    mu = float(model.mass_kg() / model.length_m)
    omega_1 = (math.pi / span) ** 2 * math.sqrt(springs.EI_target_N_m2 / mu)
    # per damped atom: every sphere of the truss, the one core bead of a rigid slice
    damped_mass = model.rigid.slice_mass_kg if model.rigid is not None else float(model.masses_kg().mean())
    damping = 2.0 * bd.damping_ratio * damped_mass * omega_1

    mat = study.materials
    second = second_moment_m4(st, bd.modulus_section)
    params: dict[str, Any] = {
        "comm_cutoff_m": 1.2 * model.max_bond_length_m() + d_s,
        "skin_m": 0.25 * d_s,
        "stalk_youngs_modulus_Pa": mat.stalk_youngs_modulus_Pa,
        "steel_youngs_modulus_Pa": mat.steel_youngs_modulus_Pa,
        "stalk_poisson_ratio": mat.stalk_poisson_ratio,
        "steel_poisson_ratio": mat.steel_poisson_ratio,
        "restitution": mat.stalk_steel_restitution,
        "friction": bd.tool_friction,
        "timestep_s": dt,
        "damping_N_s_per_m": damping,
        "indenter_speed_m_per_s": bd.indenter_speed_mm_per_s * MM,
        "slice_groups": {name: g["atom_ids"] for name, g in groups.items()},
        "steps": steps,
        "sample_every": sample_every,
        "thermo_every": max(1, steps // 10),
        # identity / provenance only (not used by the template):
        "seed": int(seed),
        "span_m": span,
        "second_moment_m4": second,
        "stable_timestep_s": dt_limit,
        "normal_stiffness_N_per_m3": st.bond.normal_stiffness_N_per_m3,
        "tangential_stiffness_N_per_m3": st.bond.tangential_stiffness_N_per_m3,
    }
    inputs = {FILES["data"]: data}
    if rigid:  # only then: a truss run's params and deck stay those of before the choice existed
        params.update(rigid_slices=True, anchor_type=ANCHOR_TYPE)
        inputs[FILES["bodies"]] = rigid_body_file(model, FIRST_SLICE_MOL)
    geometry = {
        "span_m": span,
        "length_m": model.length_m,
        "support_x_m": [-span / 2, span / 2],
        "midspan_x_m": 0.0,
        "slice_groups": groups,
        "second_moment_m4": second,
        "modulus_section": bd.modulus_section,
        "timestep_s": dt,
        "stable_timestep_s": dt_limit,
        "steps": steps,
        "sample_every": sample_every,
        "gap_m": gap,
        "seed": int(seed),
        "fit_force_fraction": list(bd.fit_force_fraction),
        "stalk_atoms": model.n_atoms,
        "bonds": int(len(model.bonds)),
        "first_mode_rad_per_s": omega_1,
        "damping_N_s_per_m": damping,
        "support_offset_fraction": support_offset,
        "ideal_modulus_Pa": equivalent_modulus_Pa(st, bd.modulus_section),
        "predicted_stiffness_N_per_m": 1.0 / (span**3 / (48 * springs.EI_truss_N_m2) + span / (4 * springs.GA_truss_N)),
        "springs": springs.as_dict(),
    }
    if rigid:
        geometry["representation"] = "rigid_slices"
    inputs[FILES["geometry"]] = json.dumps(geometry, indent=2, sort_keys=True) + "\n"
    return KIND.run_spec(params, inputs, outputs=(FILES["output"],))


def read_curve(folder: Path) -> BendingCurve:
    """Force and deflection of a run from its output table and geometry.json."""
    from bionic.outputs import read_table_file

    folder = Path(folder)
    geometry = json.loads((folder / FILES["geometry"]).read_text(encoding="utf-8"))
    table = read_table_file(folder / FILES["output"])
    groups = geometry["slice_groups"]

    def axis_z(label: str, x: float) -> np.ndarray:
        xa, xb = groups[f"{label}_a"]["x_m"], groups[f"{label}_b"]["x_m"]
        za, zb = table[f"c_z_{label}_a"].to_numpy(), table[f"c_z_{label}_b"].to_numpy()
        w = (x - xa) / (xb - xa)
        return (1 - w) * za + w * zb

    left, right = geometry["support_x_m"]
    z_mid = axis_z("mid", geometry["midspan_x_m"])
    z_sup = 0.5 * (axis_z("left", left) + axis_z("right", right))
    rel = z_mid - z_sup
    deflection = rel[0] - rel
    z_ind = table["c_z_ind"].to_numpy()
    return BendingCurve(
        step=table.iloc[:, 0].to_numpy(),
        force_N=table["c_f_ind"].to_numpy(),
        support_force_N=table["c_f_sup"].to_numpy(),
        deflection_m=deflection,
        indenter_travel_m=z_ind[0] - z_ind,
        timestep_s=float(geometry["timestep_s"]),
    )


def parse_bending(folder: Path) -> Parsed:
    """E_eq and friends of a run's outputs, and the force-deflection table (nothing written)."""
    folder = Path(folder)
    geometry = json.loads((folder / FILES["geometry"]).read_text(encoding="utf-8"))
    curve = read_curve(folder)
    metrics: dict[str, Any] = bending_metrics(  # E_eq and friends, then the run's records and notes
        curve,
        span_m=geometry["span_m"],
        second_moment_m4=geometry["second_moment_m4"],
        fit_force_fraction=tuple(geometry["fit_force_fraction"]),
    )
    params = json.loads((folder / PARAMS).read_text(encoding="utf-8"))["params"]
    springs = geometry["springs"]
    metrics.update(
        modulus_section=geometry["modulus_section"],
        seed=geometry["seed"],
        normal_stiffness_N_per_m3=params["normal_stiffness_N_per_m3"],
        tangential_stiffness_N_per_m3=params["tangential_stiffness_N_per_m3"],
        ideal_modulus_Pa=geometry["ideal_modulus_Pa"],
        predicted_stiffness_N_per_m=geometry["predicted_stiffness_N_per_m"],
        EI_target_N_m2=springs["EI_target_N_m2"],
        EI_measured_N_m2=metrics["stiffness_N_per_m"] * geometry["span_m"] ** 3 / 48.0,
        timestep_s=geometry["timestep_s"],
        stable_timestep_s=geometry["stable_timestep_s"],
        steps=geometry["steps"],
        stalk_atoms=geometry["stalk_atoms"],
        support_offset_fraction=geometry["support_offset_fraction"],
        folder=str(folder),
    )
    notes = []
    if geometry["support_offset_fraction"] > 0.1:
        notes.append(
            f"a support sits {geometry['support_offset_fraction']:.2f} slice spacings off the nearest "
            f"slice (span / slice spacing is not an integer): the two straddling slices clamp "
            f"the stalk partly and shift E_eq by up to about 3 % (docs/stalk-model.md)"
        )
    if metrics["stiffness_r2"] < CLEAN_FIT_R2:
        notes.append(f"the force-deflection fit has r^2 = {metrics['stiffness_r2']:.4f}: not a clean linear part")
    metrics["notes"] = notes
    metrics["curve_csv"] = str(folder / FILES["curve_csv"])
    return Parsed(metrics, {FILES["curve_csv"]: curve.to_frame()})


class BendingKind(RunKind):
    name = "bending"
    template = "bending.lmp.j2"
    files = FILES
    experiment = "bending"

    def spec(self, study: Study | None, seed: int = 0) -> RunSpec:
        if study is None:
            raise StudyError("a bending run needs a study")
        return bending_spec(study, seed)

    def parse(self, folder: Path) -> Parsed:
        return parse_bending(folder)


KIND = BendingKind()


def read_bending_metrics(folder: Path) -> dict[str, Any]:
    """metrics.json of a done run (computed from the outputs and stored if missing or stale)."""
    return KIND.read(folder)
