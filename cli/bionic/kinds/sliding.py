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
from pathlib import Path
from typing import Any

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
    triangle_table,
)
from bionic.geometry.stalk import ExtraAtom, StalkModel, build_stalk, stalk_data_file, timestep_for
from bionic.kinds.base import METRICS_FILE, Parsed, RunKind
from bionic.metrics.mechanisms import registry as mechanism_registry
from bionic.study import Study
from bionic.study.limits import check_count
from bionic.study.stalk import StalkSection
from bionic.units import MM

GRAVITY = 9.81
STALK_TYPE, BUMP_TYPE, PLATE_TYPE, LOAD_TYPE = 1, 2, 3, 4
STALK_MOL, BUMP_MOL = 1, 2
#: every file of a sliding run folder (docs/sliding.md): inputs, the engine's outputs, derived
#: tables; role -> name (the template receives this as `files`)
FILES = {
    "data": "stalk.data", "plate_stl": PLATE_STL, "plate_triangles": PLATE_TRIANGLES_CSV,
    "load_plate_stl": "load_plate.stl", "setup": "sliding_setup.json",
    "timeseries": "timeseries.txt", "contacts_pair": "contacts_pair.dump", "contacts_wall": "contacts_wall.dump",
    "contacts_atoms": "contacts_atoms.dump", "finnie_vtk": "wear_finnie.vtk", "archard_deck": "archard_deck.txt",
    "timeseries_csv": "timeseries.csv", "contacts_csv": "contacts.csv", "spectrum_csv": "spectrum.csv",
    "wear_triangles_csv": "wear_triangles.csv", "wear_bodies_csv": "wear_bodies.csv",
    "metrics": METRICS_FILE, "trajectory": "trajectory.dump",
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


def build_plate(study: Study, kind: str | None = None) -> PlateGeometry:
    """The plate of a study for the sliding test (bumps restricted to the swept strip if asked)."""
    return plate_geometry(study.plate, kind=kind or study.plate.kind, swept=swept_region(study),
                          reach_m=bump_reach_m(study))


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
            f"sliding.stalk_length_mm = {sl.stalk_length_mm}: longer than the plate "
            f"(plate.length_mm = {pl.length_mm})"
        )


def _pair_table(pairs: dict[tuple[int, int], float], default: float) -> list[float]:
    """A row-major 4 x 4 per-type-pair table (symmetric)."""
    table = [[default] * 4 for _ in range(4)]
    for (i, j), value in pairs.items():
        table[i - 1][j - 1] = table[j - 1][i - 1] = value
    return [v for row in table for v in row]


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


def _placed_stalk(study: Study, seed: int, top_m: float) -> tuple[StalkModel, float]:
    """The stalk on the plate: bottom strand down, lowest point START_GAP_M above the plate's
    highest point, axis at y = start of the first stroke (+ seeded jitter); returns (model, y0)."""
    sl = study.sliding
    model = build_stalk(sliding_stalk_section(study), sl.stalk_length_mm * MM)
    y_start = sl.start_offset_mm * MM - sl.stroke_mm * MM / 2
    if seed:
        rng = np.random.default_rng(seed)
        shift_x = (rng.random() - 0.5) * model.slice_spacing_m
        y_start += (rng.random() - 0.5) * 2 * SEED_Y_JITTER_M
        model = model.translated((shift_x, 0.0, 0.0))
    model = model.translated((0.0, y_start, top_m + START_GAP_M - model.lowest_point_m()))
    return model, y_start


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


def _schedule(study: Study, dt: float) -> tuple[int, int, int, int, int]:
    """Steps per sample, per contact sample, per stroke, of settling and of the transient: whole
    sample windows, strokes as whole windows (no window straddles a reversal)."""
    sl = study.sliding
    slide_time_s = sl.settle_time_s + sl.strokes * sl.stroke_mm / sl.speed_mm_per_s
    check_count("sliding steps", slide_time_s / dt, study.engine.limits.max_steps, "engine.limits.max_steps",
                f"a timestep of {dt:.3g} s over {slide_time_s:.3g} s")
    sample_every = max(1, int(round(1.0 / (sl.sample_rate_Hz * dt * ARCHARD_EVERY)))) * ARCHARD_EVERY
    contact_every = max(sample_every, int(round(1.0 / (sl.contact_sample_rate_Hz * dt)) // sample_every * sample_every))
    speed = sl.speed_mm_per_s * MM
    stroke_windows = max(1, int(round(sl.stroke_mm * MM / speed / (sample_every * dt))))
    stroke_steps = stroke_windows * sample_every
    settle_steps = max(1, int(round(sl.settle_time_s / (sample_every * dt)))) * sample_every
    transient_steps = int(round(sl.transient_mm * MM / speed / (sample_every * dt))) * sample_every
    return sample_every, contact_every, stroke_steps, settle_steps, transient_steps


def _marked_atoms(model: StalkModel, d_s: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Atom ids of the lower half (1-based), indices of the bottom strand (0-based) and the id of
    the tracked atom (bottom strand, middle slice)."""
    axis_z = float(model.axis_origin_m[2])
    lowside = np.flatnonzero(model.positions_m[:, 2] <= axis_z + 1e-9) + 1
    bottom_strand = np.flatnonzero(model.positions_m[:, 2] - model.diameters_m / 2
                                   <= model.lowest_point_m() + 0.25 * d_s)
    mid_slice = model.n_slices // 2
    candidates = bottom_strand[model.slice_of_atom[bottom_strand] == mid_slice]
    track_id = int(candidates[0] if len(candidates) else bottom_strand[0]) + 1
    return lowside, bottom_strand, track_id


def sliding_spec(study: Study, seed: int = 0) -> RunSpec:
    """The RunSpec of one sliding run of ``study`` (plate kind from ``study.plate.kind``).

    ``seed`` perturbs only the stalk's initial placement (a shift along its axis by up to half
    a slice spacing and of the stroke start by up to 0.25 mm), so centre replicates of a design
    differ without changing the physics.  seed 0 is the unperturbed placement.
    """
    sl, pl, mat, wear = study.sliding, study.plate, study.materials, study.wear
    plate = build_plate(study)
    model, y_start = _placed_stalk(study, seed, plate.top_m)
    _check_fits(study, model)
    n_stalk = model.n_atoms
    stalk_section = sliding_stalk_section(study)
    d_s = stalk_section.sphere_diameter_mm * MM
    dt = timestep_for(model, study.engine.timestep_safety, study.engine.timestep_s)
    mesh_path = pl.representation == "mesh"
    sphere_bumps = plate.n_bumps > 0 and not mesh_path

    sample_every, contact_every, stroke_steps, settle_steps, transient_steps = _schedule(study, dt)
    speed = sl.speed_mm_per_s * MM
    strokes = [{"velocity_m_per_s": speed if k % 2 == 0 else -speed, "steps": stroke_steps} for k in range(sl.strokes)]
    total_steps = settle_steps + sl.strokes * stroke_steps

    # geometry files
    top_of_stalk = float(np.max(model.positions_m[:, 2] + model.diameters_m / 2))
    lowside, bottom_strand, track_id = _marked_atoms(model, d_s)
    extras: list[ExtraAtom] = []
    if sphere_bumps:
        extras = [ExtraAtom(BUMP_TYPE, BUMP_MOL, (float(x), float(y), float(z)), plate.bump_diameter_m,
                            mat.steel_density_kg_per_m3) for x, y, z in plate.sphere_centres_m()]
    margin = 5 * MM
    load_plate_z = top_of_stalk + SERVO_GAP_M
    box = (-plate.length_m / 2 - margin, plate.length_m / 2 + margin,
           -plate.width_m / 2 - margin, plate.width_m / 2 + margin,
           -plate.bump_diameter_m - margin, load_plate_z + margin)
    data = stalk_data_file(model, box, n_atom_types=4, stalk_type=STALK_TYPE, stalk_molecule=STALK_MOL,
                           extra_atoms=extras)
    engine_mesh = plate_mesh(plate, pl.mesh_segments, flat_cell_m=pl.mesh_flat_cell_mm * MM if mesh_path
                             else MAP_FLAT_CELL_M, max_triangles=study.engine.limits.max_triangles)
    inputs: dict[str, str | bytes] = {
        DATA_FILE: data,
        PLATE_STL: stl_bytes(engine_mesh, "bionic_plate", binary=not mesh_path),
        PLATE_TRIANGLES_CSV: triangle_table(engine_mesh).to_csv(index=False, float_format="%.9g"),
    }
    mesh_triangles: dict[str, int] = {"bot": engine_mesh.n_triangles} if mesh_path else {}
    if sl.load_mode != "addforce":
        inputs[LOAD_PLATE_STL] = _load_plate_stl(study, load_plate_z, y_start)
        mesh_triangles["top"] = 2

    mass = model.mass_kg()
    weight = mass * GRAVITY
    rot = _rotation_free(study)
    mu, mu_r, e = mat.stalk_steel_friction, mat.stalk_steel_rolling_friction, mat.stalk_steel_restitution
    cohesion = sl.cohesion_energy_density_J_per_m3 > 0
    params: dict[str, Any] = {
        "comm_cutoff_m": 1.2 * model.max_bond_length_m() + d_s,
        "skin_m": 0.25 * d_s,
        "timestep_s": dt,
        "gravity_m_per_s2": GRAVITY,
        "youngs_Pa": [mat.stalk_youngs_modulus_Pa] + [mat.steel_youngs_modulus_Pa] * 3,
        "poisson": [mat.stalk_poisson_ratio] + [mat.steel_poisson_ratio] * 3,
        "restitution": _pair_table({}, e),
        "friction": _pair_table({(1, 2): mu, (1, 3): mu, (1, 4): mat.load_plate_friction}, mu),
        "rolling_friction": _pair_table({(1, 2): mu_r, (1, 3): mu_r, (1, 4): 0.0}, 0.0),
        "cohesion": cohesion,
        "cohesion_J_per_m3": _pair_table({(1, 2): sl.cohesion_energy_density_J_per_m3,
                                          (1, 3): sl.cohesion_energy_density_J_per_m3}, 0.0),
        "k_finnie": _pair_table({}, 1.0),
        "rotation_free": rot,
        "representation": pl.representation,
        "has_bump_spheres": sphere_bumps,
        "load_mode": sl.load_mode,
        "load_N": sl.load_N,
        "load_per_atom_N": sl.load_N / n_stalk,
        "load_plate_z_m": load_plate_z,
        "servo_vel_max_m_per_s": SERVO_VEL_MAX_M_PER_S,
        "servo_kp": SERVO_KP,
        "track_atom_id": track_id,
        "lowside_ids": [int(i) for i in lowside],
        "settle_steps": settle_steps,
        "settle_damping_N_s_per_m": float(mass / SETTLE_TAU_S / n_stalk),
        "strokes": strokes,
        "sample_every": sample_every,
        "contact_every": contact_every,
        "archard_every": ARCHARD_EVERY,
        "thermo_every": max(sample_every, total_steps // 20 // sample_every * sample_every),
        # identity / provenance only (not used by the template):
        "seed": int(seed),
        "plate_kind": plate.kind,
    }
    if sl.trajectory_rate_Hz > 0:  # only then: a study without a dump renders today's deck, same hash
        params["trajectory_every"] = max(1, int(round(1.0 / (sl.trajectory_rate_Hz * dt))))
    setup = {
        "seed": int(seed), "plate": plate.describe(), "representation": pl.representation,
        "bump_centres_m": plate.sphere_centres_m().tolist(), "bump_radius_m": plate.bump_radius_m,
        "n_stalk_atoms": n_stalk, "n_bump_atoms": len(extras), "stalk_sphere_radius_m": d_s / 2,
        "stalk_mass_kg": mass, "stalk_weight_N": weight, "stalk_length_m": model.length_m,
        "slice_spacing_m": model.slice_spacing_m, "track_atom_id": track_id,
        "stalk_slice_spacing_m": study.stalk.slice_spacing_mm * MM,
        "bond_normal_stiffness_N_per_m3": stalk_section.bond.normal_stiffness_N_per_m3,
        "bond_tangential_stiffness_N_per_m3": stalk_section.bond.tangential_stiffness_N_per_m3,
        "EI_N_m2": model.springs.EI_truss_N_m2 if model.springs else math.nan,
        "bottom_atom_ids": [int(i) + 1 for i in bottom_strand],
        "slice_of_atom": [int(i) for i in model.slice_of_atom],
        "contact_columns_x_m": _columns(model, plate),
        "timestep_s": dt, "stable_timestep_s": model.stable_timestep_s(),
        "sample_every": sample_every, "contact_every": contact_every,
        "settle_steps": settle_steps, "stroke_steps": stroke_steps, "strokes": sl.strokes,
        "transient_steps": transient_steps,
        "speed_m_per_s": speed, "stroke_m": stroke_steps * dt * speed, "y_start_m": y_start,
        "load_N": sl.load_N, "load_mode": sl.load_mode, "sliding_friction": mu,
        "rolling_friction": mu_r if rot else 0.0, "sphere_rotation": sl.sphere_rotation,
        "archard_K": wear.archard_K, "hardness_Pa": wear.hardness_Pa,
        "test_duration_h": wear.test_duration_h, "finnie_weight": wear.finnie_weight,
        "steel_density_kg_per_m3": mat.steel_density_kg_per_m3,
        "mesh_triangles": engine_mesh.n_triangles, "engine_reads_plate_stl": mesh_path,
        # support metrics and wear mechanisms (docs/wear-mechanisms.md)
        "stalk_contact_radius_m": (wear.stalk_contact_radius_mm or study.stalk.outer_diameter_mm / 2) * MM,
        "contact_bin_width_m": _column_spacing_m(study),
    }
    if wear.mechanisms:  # only then: the default runs keep their identity
        setup.update({"wear_mechanisms": list(wear.mechanisms), **mechanism_registry.setup_parameters(wear)})
    inputs[SETUP_FILE] = json.dumps(setup, indent=2, sort_keys=True) + "\n"
    outputs = [TIMESERIES_FILE, CONTACTS_ATOMS]
    if sphere_bumps:
        outputs.append(CONTACTS_PAIR)
    if mesh_path:
        outputs += [CONTACTS_WALL, FINNIE_VTK, ARCHARD_DECK]
    if "trajectory_every" in params:
        outputs.append(FILES["trajectory"])
    return KIND.run_spec(params, inputs, outputs=tuple(outputs), mesh_triangles=mesh_triangles)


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
    contacts = sm.read_contacts(folder, setup, triangles["body"].to_numpy(),
                                {"atoms": CONTACTS_ATOMS, "pair": CONTACTS_PAIR, "wall": CONTACTS_WALL})
    steps = schedule.contact_steps()
    sample_dt = schedule.contact_every * schedule.timestep_s
    # Finnie over the whole run (settling, transient and steady), as the engine accumulates it
    all_steps = np.arange(schedule.contact_every, schedule.total_steps + 1, schedule.contact_every)
    finnie_run = float(wm.finnie_rates(contacts[contacts["step"].isin(all_steps)]).sum() * sample_dt)
    contacts_all = contacts
    contacts = contacts[contacts["step"].isin(steps)].reset_index(drop=True)
    cm, per_step = sm.contact_metrics(contacts, steps, np.asarray(setup["bottom_atom_ids"]),
                                      np.asarray(setup["slice_of_atom"]) if "slice_of_atom" in setup else None,
                                      np.asarray(setup["contact_columns_x_m"]) if "contact_columns_x_m" in setup else None)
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
            folder / FINNIE_VTK, triangles["area_m2"].to_numpy())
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
        tri_of_contact = nearest_triangle(centroids, triangles["body"].to_numpy(),
                                          contacts[["cx_m", "cy_m", "cz_m"]].to_numpy(), contacts["body"].to_numpy())
    wear_tri = wm.per_element_wear(contacts, triangles, tri_of_contact, sample_dt, K, H)
    centres = np.asarray(setup["bump_centres_m"], dtype=float).reshape(-1, 3)[:, :2]
    wear_bodies = wm.per_body_wear(contacts, len(centres) + 1, sample_dt, K, H, centres)
    metrics["archard_depth_max_m"] = float(wear_tri["archard_depth_m"].max()) if len(wear_tri) else 0.0
    bumps = wear_bodies[wear_bodies["body"] > 0]
    metrics["archard_volume_bumps_m3"] = float(bumps["archard_volume_m3"].sum())
    metrics["archard_volume_flat_m3"] = float(wear_bodies.loc[wear_bodies["body"] == 0, "archard_volume_m3"].sum())

    # inputs needed to check the numbers
    plate = setup["plate"]
    metrics.update({
        "load_N": float(setup["load_N"]), "stalk_weight_N": float(setup["stalk_weight_N"]),
        "sliding_friction": float(setup["sliding_friction"]), "rolling_friction": float(setup["rolling_friction"]),
        "archard_K": K, "hardness_Pa": H, "test_duration_h": float(setup["test_duration_h"]),
        "finnie_weight": float(setup["finnie_weight"]), "timestep_s": schedule.timestep_s,
        "speed_m_per_s": schedule.speed_m_per_s, "stroke_m": float(setup["stroke_m"]),
        "strokes": float(schedule.strokes), "n_bumps": float(plate["n_bumps"]),
        "bump_diameter_m": float(plate["bump_diameter_m"]) if plate["n_bumps"] else 0.0,
        "bump_pitch_m": float(plate["bump_pitch_m"]) if plate["n_bumps"] else 0.0,
        "bump_height_m": float(plate["bump_height_m"]),
        "stalk_atoms": float(setup["n_stalk_atoms"]), "slice_spacing_m": float(setup["slice_spacing_m"]),
        "seed": float(setup["seed"]), "mesh_triangles": float(setup["mesh_triangles"]),
        "plate_smooth": 1.0 if plate["plate_kind"] == "smooth" else 0.0,
        "representation_mesh": 1.0 if setup["representation"] == "mesh" else 0.0,
    })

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
    name = "sliding"
    template = "sliding.lmp.j2"
    files = FILES
    experiment = "sliding"
    #: 2: one contact-time definition on both plates, rigid baselines, wear-mechanism columns
    version = 2

    def spec(self, study: Study, seed: int = 0) -> RunSpec:
        return sliding_spec(study, seed)

    def parse(self, folder: Path) -> Parsed:
        return parse_sliding(folder)

    def decode(self, stored: dict[str, Any]) -> dict[str, Any]:
        return {k: (math.nan if v is None else float(v)) for k, v in stored.items()}


KIND = SlidingKind()


def read_sliding_metrics(folder: Path) -> dict[str, float]:
    """The metrics of a done sliding run: metrics.json if it is current, else computed from the
    run's outputs and stored (atomically) together with the derived CSV tables."""
    return KIND.read(folder)
