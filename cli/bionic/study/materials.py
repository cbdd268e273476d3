"""Material and contact properties (SI units)."""

from __future__ import annotations

from bionic.study.base import Section, field


class MaterialsSection(Section):
    """Elastic and contact properties of the stalk and the Q235 steel plate."""

    stalk_youngs_modulus_Pa: float = field(
        1.0e8, "contact Young's modulus of the stalk spheres [Pa] (granular contact, not bonds)", gt=0
    )
    stalk_poisson_ratio: float = field(0.3, "Poisson ratio of the stalk", gt=0, lt=0.5)
    steel_youngs_modulus_Pa: float = field(2.1e11, "Young's modulus of Q235 steel [Pa]", gt=0)
    steel_poisson_ratio: float = field(0.3, "Poisson ratio of Q235 steel", gt=0, lt=0.5)
    steel_density_kg_per_m3: float = field(7850.0, "density of Q235 steel [kg/m^3]", gt=0)
    stalk_steel_friction: float = field(
        0.3153, "stalk-steel sliding (static) friction coefficient", source="paper 2.2", ge=0, le=2
    )
    stalk_steel_rolling_friction: float = field(
        0.21, "stalk-steel rolling friction coefficient", source="paper 2.2", ge=0, le=1
    )
    stalk_steel_restitution: float = field(0.5, "stalk-steel coefficient of restitution", gt=0, le=1)
    load_plate_friction: float = field(
        0.0,
        "stalk-load plate friction (load_mode servo / displacement); 0: the load plate rides with the "
        "slider and only presses",
        ge=0,
        le=2,
    )
