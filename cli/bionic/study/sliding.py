"""Bottom plate geometry, the reciprocating sliding test and Archard wear sections.

Axes of the sliding test (docs/sliding.md): x along the plate length and the stalk axis, y along
the plate width = the sliding direction, z the plate normal (plate surface at z = 0).
"""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import model_validator

from bionic.metrics.mechanisms.laws.pressure_power import PRESSURE_EXPONENT
from bionic.metrics.mechanisms.laws.track_engagement import ENGAGEMENT_LENGTH
from bionic.study.base import Section, field

HB_TO_PA = 9.80665e6  # 1 HB = 1 kgf/mm^2


class PlateSection(Section):
    """Bottom steel plate: smooth, or a hexagonal array of hemispherical bumps."""

    kind: Literal["smooth", "bumped"] = field("bumped", "plate surface")
    length_mm: float = field(
        100.0, "plate length along x, the stalk axis [mm] (the stalk lies along the plate)", source="paper 2.4", gt=0
    )
    width_mm: float = field(33.3, "plate width along y, the sliding direction [mm]", source="paper 2.4", gt=0)
    thickness_mm: float = field(3.0, "plate thickness [mm] (only for the closed CAD export)", gt=0)
    bump_diameter_mm: float = field(3.0, "bump diameter D [mm] (height D/2)", source="paper 3.2", gt=0)
    bump_spacing_mm: float = field(1.0, "bump spacing S [mm]", source="paper 3.2", gt=0)
    spacing_mode: Literal["gap", "pitch"] = field(
        "gap", "S is the edge-to-edge gap (pitch = D + S) or the centre-to-centre pitch"
    )
    edge_margin_mm: float = field(
        0.5,
        "smallest distance of a bump's footprint from the plate edge [mm] (a footprint touching "
        "the edge makes sliver triangles the engine refuses)",
        ge=0,
    )
    row_direction: Literal["x", "y"] = field(
        "y", "direction of the hexagonal rows: y (along the sliding direction) or x (along the stalk)"
    )
    bumps_in: Literal["swept", "plate"] = field(
        "swept", "bumps on the whole plate, or only where the stalk can touch them (same physics, cheaper mesh)"
    )
    bump_flattening_mm: float = field(
        0.0, "wear flattening f of the bump tops [mm]: the bump becomes a spherical cap of height D/2 - f", ge=0
    )
    representation: Literal["spheres", "mesh"] = field(
        "spheres", "engine representation of bumps: fixed spheres (exact, fast) or an STL mesh"
    )
    mesh_segments: int = field(
        16,
        "tessellation: vertices around a bump's footprint in the STL mesh (all rings with mesh_chord_tolerance_um = 0)",
        ge=6,
        le=128,
    )
    mesh_chord_tolerance_um: float = field(
        10.0,
        "tessellation: largest distance between a cap facet and the bump's sphere [um] up to "
        "mesh_fine_angle_deg from the apex (graded rings, vertices on the sphere); 0 = uniform rings "
        "of mesh_segments (facets up to ~50 um inside the sphere at 16); measured best per-contact "
        "agreement with the spheres at 10 (docs/sliding.md)",
        ge=0,
        le=100,
    )
    mesh_fine_angle_deg: float = field(
        25.0,
        "tessellation: polar angle from a bump's apex [deg] within which the chordal tolerance "
        "holds (where the stalk touches: up to 18 deg at D 3 / S 1; coarser below it)",
        gt=0,
        le=90,
    )
    mesh_flat_cell_mm: float = field(
        0.0, "spacing of fill points of the flat part of the engine mesh [mm]; 0 = as few triangles as possible", ge=0
    )

    @model_validator(mode="after")
    def _bumps_do_not_overlap(self) -> PlateSection:
        if self.spacing_mode == "pitch" and self.bump_spacing_mm < self.bump_diameter_mm:
            raise ValueError(
                f"bump_spacing_mm = {self.bump_spacing_mm}: with spacing_mode 'pitch' it must "
                f"be at least bump_diameter_mm ({self.bump_diameter_mm}) or bumps overlap"
            )
        if self.bump_flattening_mm >= self.bump_diameter_mm / 2:
            raise ValueError(
                f"bump_flattening_mm = {self.bump_flattening_mm}: must be below half the bump "
                f"diameter ({self.bump_diameter_mm / 2} mm)"
            )
        if 0 < self.mesh_chord_tolerance_um < 0.2:
            raise ValueError(
                f"mesh_chord_tolerance_um = {self.mesh_chord_tolerance_um}: must be 0 (uniform rings) "
                f"or at least 0.2 um (finer meshes cost thousands of triangles per bump)"
            )
        if self.bump_diameter_mm >= min(self.length_mm, self.width_mm):
            raise ValueError(
                f"bump_diameter_mm = {self.bump_diameter_mm}: must be below the plate size "
                f"({min(self.length_mm, self.width_mm)} mm)"
            )
        return self


class SlidingSection(Section):
    """Reciprocating sliding under a constant normal load (paper 2.3, Fig. 6).

    The stalk lies along x and is driven back and forth along y (fastened to the slider, as in
    the paper's wear rig: its y motion is prescribed, x and z are free).
    """

    stalk_length_mm: float = field(50.0, "stalk segment length [mm]", source="paper 2.4", gt=0)
    slice_spacing_mm: float | None = field(
        0.5,
        "slice spacing of the stalk in the sliding runs [mm]; the bond stiffnesses are rescaled "
        "(k_n a and k_t a kept) so the stalk has the calibrated EI, EA, GA. 0.5 mm: contact "
        "metrics converged within 1 % (1 mm: 5-17 % off, docs/sliding.md); null = stalk.slice_spacing_mm",
        gt=0,
    )
    load_N: float = field(
        0.5,
        "constant normal load of the load plate [N]; Table 2 missing: under a constant load the "
        "smooth plate's mean force is load + weight, so the paper's 0.5047 N implies ~0.5 N",
        gt=0,
    )
    load_mode: Literal["addforce", "servo", "displacement"] = field(
        "addforce",
        "constant load as an equal force on every stalk sphere (exact), a force-controlled servo "
        "load plate, or a load plate held at the height it reached under the load (displacement control)",
    )
    stroke_mm: float = field(
        4.0,
        "stroke length of the reciprocating motion [mm] (Table 2 missing; at least half the "
        "largest bump pitch, so every stroke crosses a full period of the lattice)",
        gt=0,
    )
    speed_mm_per_s: float = field(
        200.0,
        "sliding speed [mm/s] (Table 2 missing; the mean metrics are quasi-static: 50, 100 and "
        "200 mm/s agree within 3 %, docs/sliding.md)",
        gt=0,
    )
    strokes: int = field(4, "number of strokes simulated", ge=1, le=1000)
    transient_mm: float = field(1.0, "sliding distance at the start that is discarded as transient [mm]", ge=0)
    settle_time_s: float = field(0.004, "time under load before sliding starts [s]", gt=0, le=1)
    sample_rate_Hz: float = field(10000.0, "sampling rate of the force / displacement time series [Hz]", gt=0)
    contact_sample_rate_Hz: float = field(
        10000.0,
        "sampling rate of the per-contact dumps used for Archard wear and contact counts [Hz] "
        "(at 2 kHz the per-contact statistics of a bumped run scatter by ~5 %)",
        gt=0,
    )
    sphere_rotation: Literal["locked", "free"] = field(
        "locked",
        "stalk spheres without rotation (full sliding friction, the default) or free rotation with "
        "rolling friction (materials.stalk_steel_rolling_friction, epsd2 model); with "
        "stalk.representation rigid_slices: the fastened slices' turn about the stalk's axis held or free",
    )
    cohesion_energy_density_J_per_m3: float = field(
        0.0, "stalk-steel SJKR cohesion energy density [J/m^3]; 0 = no adhesion", ge=0
    )
    start_offset_mm: float = field(
        0.0, "y offset of the stroke centre from the plate centre [mm] (phase against the bump rows)"
    )
    trajectory_rate_Hz: float = field(
        0.0,
        "frames per simulated second of the trajectory dump (every atom: id, type, x, y, z, radius, "
        "contacts; OVITO opens it, the report draws snapshots, Fig. 9a); 0 = no dump (the deck is then "
        "unchanged, so existing runs stay cached)",
        ge=0,
        le=1e6,
    )

    PROFILE_PRESETS: ClassVar[dict] = {
        "quick": {"strokes": 2},
        "paper": {"strokes": 8},
    }

    @model_validator(mode="after")
    def _sampling_fits(self) -> SlidingSection:
        if self.transient_mm >= self.strokes * self.stroke_mm:
            raise ValueError(
                f"transient_mm = {self.transient_mm}: must be shorter than the whole sliding "
                f"distance (strokes x stroke_mm = {self.strokes * self.stroke_mm} mm)"
            )
        stroke_time = self.stroke_mm / self.speed_mm_per_s
        if self.sample_rate_Hz * stroke_time < 20:
            raise ValueError(
                f"sample_rate_Hz = {self.sample_rate_Hz}: fewer than 20 samples per stroke "
                f"({stroke_time:g} s); use at least {20 / stroke_time:g} Hz"
            )
        if self.contact_sample_rate_Hz > self.sample_rate_Hz:
            raise ValueError(
                f"contact_sample_rate_Hz = {self.contact_sample_rate_Hz}: must not exceed "
                f"sample_rate_Hz ({self.sample_rate_Hz})"
            )
        return self


#: wear mechanisms beyond Archard computed from a run's contact data (metrics/mechanisms/laws/,
#: docs/wear-mechanisms.md)
WearMechanism = Literal["pressure_power", "pressure_power_run_in", "track_engagement"]
#: the K of pressure_power_run_in, a law nonlinear in K (its level sets how far the caps wear)
RunInLevel = Literal["paper_smooth_rate", "archard_K"]
#: laws that can wear the caps between the stages of an evolving-wear test (a per-bump rate)
StageLaw = Literal["archard", "pressure_power", "track_engagement"]
#: how a stage's rate is taken: at its start plate (explicit Euler) or the mean of its start and
#: end plates (Heun's trapezoid, predictor-corrector: one run more per loop, second order)
StageRule = Literal["start", "trapezoid"]


class WearSection(Section):
    """Archard wear V = K Fn s / H of the bottom plate, and the wear mechanisms reported beside it."""

    archard_K: float = field(1.0e-5, "dimensionless Archard wear coefficient K (not reported)", gt=0)
    hardness_Pa: float = field(165 * HB_TO_PA, "plate hardness H [Pa]; Q235, 165 HB", source="paper 2.4", gt=0)
    test_duration_h: float = field(240.0, "wear test duration the mass loss is scaled to [h]", source="paper 2.4", gt=0)
    finnie_weight: float = field(
        0.0,
        "weight of the engine's Finnie (impact) wear added to the Archard volume, as K/H x weight x the "
        "Finnie integral [N m]; 0 = Archard only",
        ge=0,
    )
    mechanisms: tuple[WearMechanism, ...] = field(
        (),
        "wear mechanisms computed beside Archard from the contact data (docs/wear-mechanisms.md): "
        "pressure_power (dh/ds = K (p/H)^m on the Hertz contact patches), pressure_power_run_in (the "
        "same with the bump caps wearing flat over the test), track_engagement (abrasive engagement "
        "1 - exp(-s/lambda) growing with the continuous sliding length s of a contact track); each "
        "gives wear_<name>_mass_loss_mg in the run's metrics",
    )
    pressure_exponent: float = field(
        1.0,
        "pressure exponent m of pressure_power: dh/ds = K (p/H)^m (1 = Archard; 0 = wear per "
        "contact area, independent of pressure)",
        ge=PRESSURE_EXPONENT.low,
        le=PRESSURE_EXPONENT.high,
    )
    engagement_length_mm: float = field(
        0.0,
        "engagement length lambda of track_engagement [mm]: a contact track abrades at "
        "1 - exp(-s/lambda) of the Archard rate after sliding s without interruption (0 = Archard)",
        ge=ENGAGEMENT_LENGTH.low,
        le=ENGAGEMENT_LENGTH.high,
    )
    run_in_level: RunInLevel = field(
        "paper_smooth_rate",
        "the K at which reconcile's mass-loss response reads pressure_power_run_in (how far its caps wear): "
        "paper_smooth_rate = the K at which the smooth plate under the run's stalk loses the paper's 142.5 mg "
        "per 240 h (archard_K is not calibrated; the runs' wear_pressure_power_run_in_m<m>_mass_loss_mg "
        "curve); archard_K = wear.archard_K (a calibrated K: the wear_run_in effect sets it). A run's "
        "wear_pressure_power_run_in_mass_loss_mg column is always at archard_K",
    )
    stalk_contact_radius_mm: float | None = field(
        None,
        "radius of the stalk's continuum contact for the mechanisms [mm]; null = half the stalk's outer diameter",
        gt=0,
    )

    grit_coverage: float = field(
        0.02,
        "third-body grit (run kind sliding_grit): fraction of the swept strip's flat area covered "
        "by grains at the start",
        ge=0,
        le=0.3,
    )
    grit_diameter_mm: float = field(
        0.3, "third-body grit: grain diameter [mm] (fine sand / soil grit carried by field straw)", ge=0.05, le=1.0
    )
    grit_density_kg_per_m3: float = field(2650.0, "third-body grit: grain density [kg/m^3] (quartz)", gt=0)
    grit_youngs_modulus_Pa: float = field(
        1.0e9,
        "third-body grit: contact modulus of the grains [Pa] (reduced from quartz's ~70 GPa so the "
        "stalk's timestep resolves their contacts; the force each grain transmits is set by the load)",
        gt=0,
        le=1e11,
    )
    grit_friction: float = field(
        0.5, "third-body grit: sliding friction of grains on steel, stalk and each other", ge=0, le=2
    )
    grit_rolling_friction: float = field(
        0.3, "third-body grit: rolling friction of the (angular) grains (epsd2 model)", ge=0, le=1
    )
    third_body_K_ratio: float = field(
        1.0,
        "third-body grit: wear coefficient of grain-steel contacts / archard_K (three-body abrasion; the "
        "volume is K_3/H x normal force x the grain's transit distance over the steel)",
        ge=0,
    )

    stages: int = field(
        0,
        "evolving wear (`bionic wear-stages`, docs/wear-evolving.md): the test in this many stages, each a "
        "sliding run on the plate the earlier stages wore (needs plate.representation=mesh); 0 = off, the "
        "single run on the initial caps",
        ge=0,
        le=64,
    )
    stage_first_s: float = field(
        600.0, "evolving wear: end of the first stage [s]; later stages are log-spaced to the end of the test", gt=0
    )
    stage_law: StageLaw = field(
        "archard",
        "evolving wear: the law whose per-bump volumes wear the caps between stages (the others are "
        "evaluated on the same worn plates)",
    )
    stage_rule: StageRule = field(
        "start",
        "evolving wear: each stage's rate from the plate at its start (start: explicit Euler, N runs) or the "
        "mean of the rates on its start plate and on its predicted end plate (trapezoid: Heun, N + 1 runs, "
        "second order in the stage length)",
    )

    @model_validator(mode="after")
    def _mechanisms_unique(self) -> WearSection:
        if len(set(self.mechanisms)) != len(self.mechanisms):
            raise ValueError(f"mechanisms = {list(self.mechanisms)}: each mechanism at most once")
        return self
