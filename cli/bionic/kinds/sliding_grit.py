"""Run kind ``sliding_grit``: the sliding test with third-body grit between stalk and plate.

New physics in the deck (docs/wear-mechanisms.md, "third-body grit"): free hard grains (type 5,
molecule 3; diameter, density, modulus, friction and rolling friction from ``wear.grit_*``) lie on
the flat part of the plate in the strip the stalk sweeps, covering ``wear.grit_coverage`` of it,
never on a bump (a grain dropped on a cap rolls off into a valley).  The stalk is lifted to clear
them and settles onto grains and bumps under the load; everything else is the sliding kind
(same stalk, drive, load, sampling and metrics).  The grains' wall contacts and all pair contacts
are dumped; `bionic.metrics.grit` turns them into the grains' load share, their transit work on
the steel and the three-body wear beside the stalk's own Archard wear.

Limits: fixed-sphere bumps and the constant (addforce) load only (the servo plate and the mesh
path would need the lift and a grain wall on the mesh).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from bionic.engine.run import RunSpec
from bionic.errors import StudyError
from bionic.geometry.stalk_data import ExtraAtom
from bionic.kinds.base import Parsed
from bionic.kinds.sliding import FILES, Addition, AtomType, SlidingKind, SlidingSetup, parse_sliding, read_setup
from bionic.study import Study
from bionic.units import MM

GRIT_TYPE, GRIT_MOL, N_TYPES = 5, 3, 5
#: the sliding kind's files and the grains' dumps
GRIT_FILES = {**FILES, "contacts_grit": "contacts_grit.dump", "grit_positions": "grit_positions.dump"}
#: grains placed this far above the plate and the stalk this far above the grains [m]
GRIT_GAP_M = 0.5e-6
#: most grains a run may hold (cost and memory stay bounded)
MAX_GRAINS = 3000


def place_grit(
    setup: Mapping[str, Any], diameter_m: float, coverage: float, seed: int, stalk_radius_m: float
) -> np.ndarray:
    """Grain centres [m] on the flat plate (z = r + gap) of the strip the stalk sweeps (its length
    x the stroke widened by its radius on both sides), not touching a bump or each other; count
    = coverage x strip area / grain footprint, seeded placement.  ``setup``: the set-up record's
    stalk_length_m, y_start_m, stroke_m, bump_centres_m and bump_radius_m."""
    r = diameter_m / 2
    half_x = float(setup["stalk_length_m"]) / 2
    y0 = float(setup["y_start_m"])
    y_lo, y_hi = y0 - stalk_radius_m, y0 + float(setup["stroke_m"]) + stalk_radius_m
    area = 2 * half_x * (y_hi - y_lo)
    n = round(coverage * area / (math.pi * r * r))
    if n > MAX_GRAINS:
        raise StudyError(
            f"wear.grit_coverage = {coverage}: {n} grains of {diameter_m / MM:g} mm; at most "
            f"{MAX_GRAINS} (lower the coverage or use larger grains)"
        )
    bumps = np.asarray(setup["bump_centres_m"], float).reshape(-1, 3)
    rb = float(setup.get("bump_radius_m") or 0.0)
    rng = np.random.default_rng(1000 + int(seed))
    grains: list[np.ndarray] = []
    attempts = 0
    while len(grains) < n and attempts < 200 * max(n, 1):
        attempts += 1
        p = np.array([rng.uniform(-half_x + r, half_x - r), rng.uniform(y_lo, y_hi), r + GRIT_GAP_M])
        if len(bumps) and np.min(np.linalg.norm(bumps - p, axis=1)) < rb + r + GRIT_GAP_M:
            continue
        if grains and np.min(np.linalg.norm(np.asarray(grains) - p, axis=1)) < 2 * r + GRIT_GAP_M:
            continue
        grains.append(p)
    if len(grains) < n:
        raise StudyError(
            f"wear.grit_coverage = {coverage}: only {len(grains)} of {n} grains fit on the flat part of the swept strip"
        )
    return np.asarray(grains).reshape(-1, 3)


def _strip(setup: SlidingSetup) -> dict[str, Any]:
    """The swept strip and the bumps in it, as `place_grit` reads them (from the typed set-up)."""
    return {
        "stalk_length_m": setup.stalk.model.length_m,
        "y_start_m": setup.stalk.y_start_m,
        "stroke_m": setup.stroke_m,
        "bump_centres_m": setup.plate.sphere_centres_m(),
        "bump_radius_m": setup.plate.bump_radius_m,
    }


def _lift_m(setup: SlidingSetup) -> float:
    """How far the stalk is lifted (in the deck) to clear the grains before it settles."""
    return max(0.0, setup.study.wear.grit_diameter_mm * MM + GRIT_GAP_M - setup.plate.top_m)


class SlidingGritKind(SlidingKind):
    """The sliding kind with grit: one more atom type, the grains as atoms, the grit deck block."""

    name = "sliding_grit"
    template = "sliding_grit.lmp.j2"
    files = GRIT_FILES
    #: 2: vibration_frequency_resolution_Hz; 3: the run-in's curve and height-left columns; 4: its level curves
    version = 4
    headline = (
        "grit_grains",
        "grit_load_mean_N",
        "grit_engaged_fraction",
        "wear_third_body_mass_loss_mg",
        "wear_grit_total_mass_loss_mg",
    )

    def check(self, study: Study) -> None:
        if study.plate.representation != "spheres":
            raise StudyError(f"plate.representation = {study.plate.representation!r}: the grit kind needs 'spheres'")
        if study.sliding.load_mode != "addforce":
            raise StudyError(f"sliding.load_mode = {study.sliding.load_mode!r}: the grit kind needs 'addforce'")

    def extra_types(self, setup: SlidingSetup) -> tuple[AtomType, ...]:
        wear, e = setup.study.wear, setup.study.materials.stalk_steel_restitution
        mu, mu_r = wear.grit_friction, wear.grit_rolling_friction
        return (
            AtomType(
                wear.grit_youngs_modulus_Pa,
                0.25,
                restitution=(e, e, e, e, e),
                friction=(mu, mu, mu, 0.0, mu),
                rolling_friction=(mu_r, mu_r, mu_r, 0.0, mu_r),
                cohesion_J_per_m3=(0.0,) * 5,
            ),
        )

    def extra_atoms(self, setup: SlidingSetup) -> tuple[ExtraAtom, ...]:
        wear = setup.study.wear
        d_g = wear.grit_diameter_mm * MM
        grains = place_grit(
            _strip(setup), d_g, wear.grit_coverage, setup.seed, setup.study.stalk.outer_diameter_mm * MM / 2
        )
        return tuple(
            ExtraAtom(GRIT_TYPE, GRIT_MOL, (float(x), float(y), float(z)), d_g, wear.grit_density_kg_per_m3)
            for x, y, z in grains
        )

    def additions(self, setup: SlidingSetup) -> Addition:
        wear = setup.study.wear
        n_grit = sum(1 for atom in setup.atoms if atom.type == GRIT_TYPE)
        lift = _lift_m(setup)
        return Addition(
            params={"grit": True, "grit_lift_m": lift, "grit_end_step": setup.schedule.total_steps},
            setup={
                "n_grit": n_grit,
                "grit_diameter_m": wear.grit_diameter_mm * MM,
                "grit_first_id": setup.stalk.model.n_atoms + setup.n_bump_atoms + 1,
                "grit_lift_m": lift,
                "grit_coverage": wear.grit_coverage,
                "third_body_K_ratio": wear.third_body_K_ratio,
                "run_kind": self.name,
            },
            outputs=(GRIT_FILES["contacts_pair"], GRIT_FILES["contacts_grit"], GRIT_FILES["grit_positions"]),
        )

    def parse(self, folder: Path) -> Parsed:
        return parse_sliding_grit(folder)


def sliding_grit_spec(study: Study, seed: int = 0) -> RunSpec:
    """The sliding run of ``study`` with grit grains on the plate (see module doc)."""
    return KIND.spec(study, seed)


def parse_sliding_grit(folder: Path) -> Parsed:
    """The sliding metrics and tables of the run plus the grit metrics (`bionic.metrics.grit`)."""
    from bionic.metrics import grit as gm
    from bionic.metrics import sliding as sm

    folder = Path(folder)
    parsed = parse_sliding(folder)
    setup = read_setup(folder)
    schedule = sm.Schedule.from_setup(setup)
    m = parsed.metrics
    m.update(
        gm.grit_metrics(
            folder,
            setup,
            schedule.contact_steps(),
            schedule.contact_every * schedule.timestep_s,
            m["steady_time_s"],
            m["archard_volume_m3"],
            GRIT_FILES,
        )
    )
    return parsed


KIND = SlidingGritKind()
