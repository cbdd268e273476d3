"""Stalk model, bending test and bond-stiffness calibration sections (lengths in mm in the file)."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import model_validator

from bionic.study.base import Section, field


class BondSection(Section):
    """Bond stiffness the way EDEM (Bonding V2) users give it: per unit bond area."""

    normal_stiffness_N_per_m3: float = field(
        2.592e12, "bond normal stiffness per unit area [N/m^3]", source="paper 3.1", gt=0
    )
    tangential_stiffness_N_per_m3: float = field(
        2.5e12, "bond tangential (shear) stiffness per unit area [N/m^3]", source="paper 3.1", gt=0
    )
    radius_mm: float = field(2.5, "bond (cemented disk) radius [mm]; default: the stalk's outer radius", gt=0)


class StalkSection(Section):
    """The flexible rice stalk: geometry, mass and its bonded-sphere discretisation."""

    outer_diameter_mm: float = field(5.0, "stalk outer diameter d [mm] (paper Table 1 missing)", gt=0)
    wall_thickness_mm: float = field(
        0.915,
        "stalk wall thickness w [mm]; 0.915 mm makes I_hollow/I_solid = 1.814/2.164, the paper's "
        "moment-of-inertia correction",
        gt=0,
    )
    section: Literal["solid", "hollow"] = field(
        "solid", "model cross-section: solid (the paper's solid particle chain) or hollow tube"
    )
    density_kg_per_m3: float = field(1000.0, "stalk material density [kg/m^3]", gt=0)
    sphere_diameter_mm: float = field(2.0, "diameter of the stalk's spheres [mm]", gt=0)
    strands: int = field(3, "outer strands of the truss (>= 3 for bending stiffness)", ge=3, le=12)
    core_strand: bool = field(
        False,
        "add a strand on the axis: it can carry the missing axial stiffness when the outer strands "
        "sit far enough out (see docs/stalk-model.md); off by default, where it cannot",
    )
    slice_spacing_mm: float = field(
        1.0, "axial spacing of sphere slices [mm]; below the sphere diameter (overlapping spheres)", gt=0
    )
    representation: Literal["truss", "rigid_slices"] = field(
        "truss",
        "how the stalk is discretised: a truss of bonded spheres (strands on a circle), or rigid "
        "slices (one core bead of the stalk's diameter per slice, turning with the slice, joined by "
        "the calibrated springs between anchor atoms on the strand circle; docs/round-stalk.md)",
    )
    bond: BondSection = BondSection()

    @model_validator(mode="after")
    def _geometry_fits(self) -> StalkSection:
        if self.representation == "rigid_slices" and self.core_strand:
            raise ValueError(
                "core_strand = true: rigid slices have no core strand (the core bead is the slice); "
                "use representation truss or core_strand false"
            )
        if self.section == "hollow" and 2 * self.wall_thickness_mm >= self.outer_diameter_mm:
            raise ValueError(
                f"wall_thickness_mm = {self.wall_thickness_mm}: must be below half the outer "
                f"diameter ({self.outer_diameter_mm / 2} mm)"
            )
        if self.sphere_diameter_mm >= self.outer_diameter_mm:
            raise ValueError(
                f"sphere_diameter_mm = {self.sphere_diameter_mm}: must be below "
                f"outer_diameter_mm ({self.outer_diameter_mm})"
            )
        return self


class BendingSection(Section):
    """Three-point bending test (paper 2.2, Eq. 2)."""

    #: quick: the indenter twice as fast, half the engine steps; still quasi-static (40 vs 20 mm/s
    #: moves E_eq by -0.01..+0.2 % over spans 30-70 mm, d 4-6 mm; 80 mm/s by up to -3.3 %:
    #: tests/integration/test_bending_physics.py::test_result_is_quasi_static)
    PROFILE_PRESETS: ClassVar[dict] = {"quick": {"indenter_speed_mm_per_s": 40.0}}

    sample_length_mm: float = field(100.0, "sample length [mm]", source="paper 2.2", gt=0)
    span_mm: float = field(70.0, "support span L [mm] (not reported)", gt=0)
    indenter_speed_mm_per_s: float = field(
        20.0,
        "indenter speed in the simulation [mm/s]; the paper's test ran at 0.5 mm/s, the DEM result "
        "is quasi-static (rate-independent) at this speed (tested: halving it changes E_eq < 1 %)",
        gt=0,
    )
    max_deflection_mm: float = field(0.3, "indenter travel after first contact [mm]", gt=0)
    support_diameter_mm: float = field(10.0, "diameter of the two cylindrical supports [mm]", gt=0)
    indenter_diameter_mm: float = field(10.0, "diameter of the cylindrical indenter [mm]", gt=0)
    tool_friction: float = field(
        0.0,
        "friction between the stalk and the supports/indenter; 0 = rollers, the simple supports "
        "Eq. (2) assumes (friction at the supports restrains the beam and stiffens it)",
        ge=0,
        le=2,
    )
    damping_ratio: float = field(
        0.2,
        "viscous damping of the stalk's spheres as a fraction of critical for its first bending "
        "mode; damps the ringing, adds only a constant drag offset to the force (not to the slope)",
        ge=0,
        le=1,
    )
    fit_force_fraction: tuple[float, float] = field(
        (0.2, 0.9), "the linear part: samples with force between these fractions of the peak force"
    )
    placement_jitter: float = field(
        0.05,
        "replicates: seeded shift of the stalk along its axis, as a fraction of the slice spacing "
        "(a slice sits over each support at 0; seeds also flip the section flat/vertex down)",
        ge=0,
        le=0.5,
    )
    samples: int = field(400, "force/deflection samples recorded over the test", ge=50, le=100000)
    measured_modulus_Pa: float = field(
        2.164e9, "measured bending modulus of the hollow stalk [Pa]", source="paper 2.2", gt=0
    )
    target_modulus_Pa: float = field(
        1.814e9, "target equivalent modulus of the solid model [Pa]", source="paper 2.2", gt=0
    )
    modulus_section: Literal["solid", "hollow"] = field(
        "solid", "cross-section whose I enters E = F L^3 / (48 S I)", source="paper 2.2"
    )
    deflection_basis: Literal["axis", "crosshead"] = field(
        "axis",
        "deflection S compared with measured data by `bionic reconcile`: the stalk axis relative to the "
        "supports (no contact compliance) or the indenter travel (includes local indentation, like a test "
        "machine); `bionic bend` reports both (E_eq_Pa, E_eq_crosshead_Pa)",
    )

    @model_validator(mode="after")
    def _span_fits(self) -> BendingSection:
        if self.span_mm >= self.sample_length_mm:
            raise ValueError(
                f"span_mm = {self.span_mm}: must be shorter than sample_length_mm ({self.sample_length_mm})"
            )
        low, high = self.fit_force_fraction
        if not 0 <= low < high <= 1:
            raise ValueError(f"fit_force_fraction = [{low}, {high}]: need 0 <= low < high <= 1")
        return self


class CalibrationSection(Section):
    """Response-surface calibration of the bond stiffnesses against the target modulus."""

    normal_stiffness_range_N_per_m3: tuple[float, float] = field(
        (1.0e12, 4.0e12), "factorial (coded -1, +1) levels of the bond normal stiffness [N/m^3]"
    )
    tangential_stiffness_range_N_per_m3: tuple[float, float] = field(
        (1.0e12, 4.0e12), "factorial (coded -1, +1) levels of the bond tangential stiffness [N/m^3]"
    )
    ccd_variant: Literal["rotatable", "face", "inscribed"] = field(
        "rotatable", "CCD alpha (Design-Expert's default is rotatable: axial points at +-1.414)"
    )
    center_points: int = field(5, "centre replicates (13 runs = 4 factorial + 4 axial + 5)", ge=1, le=20)
    model: Literal["linear", "2fi", "quadratic"] = field("quadratic", "response-surface model of E_eq")
    verify: bool = field(True, "run a verification simulation at the calibrated stiffness")
    tolerance: float = field(0.01, "allowed relative error of the verification run", gt=0, le=0.5)

    PROFILE_PRESETS: ClassVar[dict] = {"quick": {"center_points": 3}}

    @model_validator(mode="after")
    def _ranges_ordered(self) -> CalibrationSection:
        for name in ("normal_stiffness_range_N_per_m3", "tangential_stiffness_range_N_per_m3"):
            low, high = getattr(self, name)
            if not 0 < low < high:
                raise ValueError(f"{name} = [{low}, {high}]: need 0 < low < high")
        return self
