"""Run kind ``sliding_pushed``: the sliding test with the stalk a free body pushed by a fork.

The sliding kind prescribes every stalk sphere's y velocity, so the slip at the plate equals the
stroke speed by construction.  Here nothing is prescribed (docs/pushed-stalk.md): every stalk
sphere is integrated (``fix nve``, or ``nve/sphere`` with ``sliding.sphere_rotation: free``), the
constant normal load acts as in the sliding kind (``addforce`` per sphere by default, or the
servo load plate), and a pusher fork - two vertical steel walls either side of the stalk, one
4-triangle mesh (type 5) - moves back and forth along y with the sliding kind's stroke length
and speed.  The stalk can slide, roll, lift and bounce inside the fork; its slip, roll, lift and
the fork's force are measured from the contact data (`bionic.metrics.pushed`).

Everything else (study -> plate, stalk, schedule, materials, files) is the sliding kind's: this
kind overrides its hooks (the fork's wall type, the drive), so the two kinds cannot drift apart.

Fork (module constants, argued in docs/pushed-stalk.md): frictionless (it only pushes: every
horizontal resistance the stalk meets comes from the plate, and it does not hold the stalk
down or stop it rolling), restitution of stalk-steel, inner width = the stalk's width +
``FORK_CLEARANCE_M`` (a loose fork: the stalk coasts after each reversal until the other tine
meets it, instead of being clamped and re-launched at 2 v), its lower edge
``FORK_FLOOR_CLEARANCE_M`` above the plate's highest point (it never touches a bump sphere), its
upper edge ``FORK_HEADROOM_M`` above the stalk.

Limits: fixed-sphere bumps only (`plate.representation: spheres`); ``load_mode`` addforce or
servo (a displacement-controlled plate is refused); no wear-mechanism curves (only Archard).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bionic.engine.run import RunSpec
from bionic.errors import StudyError
from bionic.geometry.plate import PlateMesh, stl_bytes
from bionic.kinds.base import Parsed
from bionic.kinds.sliding import FILES, Addition, AtomType, SlidingKind, SlidingSetup, read_setup
from bionic.study import Study
from bionic.units import MM

#: the fork's wall type (the template's `type 5`) and the deck's atom-type count
FORK_TYPE, N_TYPES = 5, 5
#: the sliding kind's files and the fork's mesh
PUSHED_FILES = {**FILES, "fork_stl": "fork.stl", "body_csv": "body_motion.csv"}
#: inner width of the fork minus the stalk's width [m].  After a reversal the stalk coasts
#: (friction stops it in v^2 / (2 a) ~ 0.14 mm at 200 mm/s, a = mu (load + weight) / m ~ 150 m/s^2)
#: while the other tine closes the gap: measured, it meets the stalk at ~0.3 m/s relative speed
#: (between v for a gap above 1.5 v^2 / a ~ 0.4 mm and 2 v for a clamped stalk)
FORK_CLEARANCE_M = 0.25e-3
#: gap between the rear tine and the stalk at the start [m] (it pushes from the first step)
FORK_START_GAP_M = 1.0e-6
#: the fork's lower edge above the plate's highest point (bump tops) [m]: it never touches a bump
FORK_FLOOR_CLEARANCE_M = 0.2e-3
#: the fork's upper edge above the stalk's top [m]
FORK_HEADROOM_M = 2.0e-3
#: the fork's tines reach this far beyond the stalk's ends along x [m]
FORK_OVERHANG_M = 2.0e-3
#: the fork is frictionless steel: it only pushes (normal forces), see the module doc
FORK_FRICTION = 0.0


def fork_geometry(y_lo_m: float, y_hi_m: float, z_lo_m: float, z_hi_m: float, half_x_m: float) -> PlateMesh:
    """Two vertical rectangles (tines, normals along y) at y_lo and y_hi, 2 triangles each."""
    tris = []
    for y in (y_lo_m, y_hi_m):
        c = np.array([[-half_x_m, y, z_lo_m], [half_x_m, y, z_lo_m], [half_x_m, y, z_hi_m], [-half_x_m, y, z_hi_m]])
        tris += [[c[0], c[1], c[2]], [c[0], c[2], c[3]]]
    return PlateMesh(np.asarray(tris, dtype=float), np.zeros(4, dtype=int), closed=False)


class SlidingPushedKind(SlidingKind):
    """The sliding kind with a free, pushed stalk: the fork's wall type and the fork as drive."""

    name = "sliding_pushed"
    template = "sliding_pushed.lmp.j2"
    files = PUSHED_FILES
    #: 2: vibration_frequency_resolution_Hz; 3: the run-in's curve and height-left columns; 4: its level curves
    version = 4
    headline = (
        "slip_ratio",
        "slip_speed_mean_m_per_s",
        "rolling_fraction",
        "dwell_fraction",
        "body_roll_ratio",
        "stalk_speed_ratio",
        "pusher_force_mean_N",
        "pusher_force_per_load",
        "plate_friction_coefficient",
        "normal_force_balance_error",
        "archard_mass_loss_mg",
    )

    def check(self, study: Study) -> None:
        if study.plate.representation != "spheres":
            raise StudyError(
                f"plate.representation = {study.plate.representation!r}: the pushed kind needs "
                f"'spheres' (fixed-sphere bumps)"
            )
        if study.sliding.load_mode not in ("addforce", "servo"):
            raise StudyError(
                f"sliding.load_mode = {study.sliding.load_mode!r}: the pushed kind needs 'addforce' "
                f"or 'servo' (a displacement-controlled plate does not hold the load)"
            )

    def extra_types(self, setup: SlidingSetup) -> tuple[AtomType, ...]:
        mat = setup.study.materials
        e = mat.stalk_steel_restitution
        return (
            AtomType(
                mat.steel_youngs_modulus_Pa,
                mat.steel_poisson_ratio,
                restitution=(e,) * 5,
                friction=(FORK_FRICTION, 0.0, 0.0, 0.0, 0.0),
                rolling_friction=(0.0,) * 5,
                cohesion_J_per_m3=(0.0,) * 5,
                k_finnie=(1.0,) * 5,
            ),
        )

    def drive(self, setup: SlidingSetup) -> Addition:
        """The fork around the placed stalk: its mesh, its place in the set-up record; the deck's
        in-deck Archard (mesh path) is not in this deck, so its atom list is dropped."""
        model, study = setup.stalk.model, setup.study
        plate_top = setup.plate.top_m
        r = model.diameters_m / 2
        y_lo = float(np.min(model.positions_m[:, 1] - r))
        y_hi = float(np.max(model.positions_m[:, 1] + r))
        rear, front = y_lo - FORK_START_GAP_M, y_hi + FORK_CLEARANCE_M
        z_lo, z_hi = plate_top + FORK_FLOOR_CLEARANCE_M, setup.stalk.top_m + FORK_HEADROOM_M
        centre_z = float(np.min(model.positions_m[:, 2]))  # lowest sphere centres: the tines must reach them
        if z_lo >= centre_z:
            raise StudyError(
                f"stalk.sphere_diameter_mm = {study.stalk.sphere_diameter_mm}: the fork's lower edge "
                f"({FORK_FLOOR_CLEARANCE_M / MM} mm above the plate) would pass under the stalk's "
                f"lowest spheres; spheres must be larger than {2 * FORK_FLOOR_CLEARANCE_M / MM} mm"
            )
        fork = fork_geometry(rear, front, z_lo, z_hi, model.length_m / 2 + FORK_OVERHANG_M)
        return Addition(
            setup={
                "run_kind": self.name,
                "drive": "pusher_fork",
                "fork_y_m": [rear, front],
                "fork_z_m": [z_lo, z_hi],
                "fork_clearance_m": FORK_CLEARANCE_M,
                "fork_friction": FORK_FRICTION,
                "stalk_width_m": y_hi - y_lo,
                "stalk_axis_height_m": float(model.axis_origin_m[2]) - plate_top,
                "stalk_outer_radius_m": study.stalk.outer_diameter_mm * MM / 2,
                "pusher_speed_m_per_s": study.sliding.speed_mm_per_s * MM,
            },
            inputs={PUSHED_FILES["fork_stl"]: stl_bytes(fork, "bionic_fork")},
            mesh_triangles={"push": fork.n_triangles},
            drop_params=("lowside_ids",),
        )

    def parse(self, folder: Path) -> Parsed:
        return parse_sliding_pushed(folder)


def sliding_pushed_spec(study: Study, seed: int = 0) -> RunSpec:
    """The sliding run of ``study`` with the stalk free and pushed by the fork (see module doc)."""
    return KIND.spec(study, seed)


def parse_sliding_pushed(folder: Path) -> Parsed:
    """The pushed run's metrics and tables (`bionic.metrics.pushed`)."""
    from bionic.metrics import pushed as pm

    folder = Path(folder)
    metrics, tables = pm.pushed_metrics(folder, read_setup(folder), PUSHED_FILES)
    return Parsed(metrics, tables)


KIND = SlidingPushedKind()
