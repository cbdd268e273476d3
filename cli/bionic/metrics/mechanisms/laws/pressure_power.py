"""pressure_power: a local wear law dh/ds = K (p / H)^m (generalised Archard; m = 1 is Archard)
evaluated on the *continuum* contact patches of the run, not on the DEM spheres.

The stalk's line contact on the flat plate (a stretch of touching slices, Hertz 2-D contact of
the stalk's outer radius over the stretch's length) and the stalk crossing a bump (Hertz
cylinder on sphere, `geometry.hertz.cylinder_on_sphere`), each with the patch force summed from
the simulation.  Volume rate of a patch = K/H^m v_slip int p^m dA, with the Hertz pressure
p = p0 sqrt(1 - ...) integrated in closed form.  Independent of how many spheres touch (only the
patch force and length enter).  docs/wear-mechanisms.md has the argument and the measurements.

numpy/pandas/scipy are imported inside the functions: the declaration (`LAW`) is read by the
study schema at CLI start-up.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

from bionic.errors import StudyError
from bionic.metrics.mechanisms.registry import Parameter, WearLaw, paper_smooth_mg, register

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np
    import pandas as pd

    from bionic.metrics.mechanisms.contacts import ContactGeometry, RunContacts

#: the exponent m (study wear.pressure_exponent); shared with pressure_power_run_in
PRESSURE_EXPONENT = Parameter(
    field="pressure_exponent",
    symbol="m",
    unit="",
    low=0.0,
    high=3.0,
    neutral=1.0,
    grid=tuple(round(0.1 * k, 1) for k in range(11)),
    token="m",
    setup_key="pressure_exponent",
)


def line_pressure_factor(m: float) -> float:
    """int_0^1 (1 - u^2)^(m/2) du: int p^m dA = 2 b L p0^m x this for a 2-D Hertz strip."""
    from scipy import special

    return float(math.sqrt(math.pi) / 2 * special.gamma(m / 2 + 1) / special.gamma(m / 2 + 1.5))


def ellipse_pressure_factor(m: float) -> float:
    """int p^m dA = pi a b p0^m x this for a Hertz ellipse (p = p0 sqrt(1 - x^2/a^2 - y^2/b^2))."""
    return 2.0 / (m + 2.0)


def line_pressure_integral(
    force_N: np.ndarray, length_m: np.ndarray, radius_m: float, E_eq_Pa: float, m: float
) -> np.ndarray:
    """int p^m dA [Pa^m m^2] of a cylinder of radius R on a flat over a length L (Johnson 1985,
    2-D Hertz: b = sqrt(4 P' R / pi E*), p0 = 2 P' / pi b)."""
    import numpy as np

    P = np.clip(np.asarray(force_N, float), 0.0, None)
    L = np.asarray(length_m, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        per_length = np.where(L > 0, P / np.where(L > 0, L, 1.0), 0.0)
        b = np.sqrt(4.0 * per_length * radius_m / (math.pi * E_eq_Pa))
        p0 = np.where(b > 0, 2.0 * per_length / (math.pi * np.where(b > 0, b, 1.0)), 0.0)
    return 2.0 * b * L * p0**m * line_pressure_factor(m)


def bump_pressure_integral(
    force_N: np.ndarray, stalk_radius_m: float, bump_radius_m: float, E_eq_Pa: float, m: float
) -> np.ndarray:
    """int p^m dA of the stalk (cylinder) crossing a spherical bump: the Hertz ellipse of
    `hertz.cylinder_on_sphere`, solved once at 1 N and scaled (a, b, p0 ~ P^(1/3))."""
    import numpy as np

    from bionic.geometry import hertz

    unit = hertz.cylinder_on_sphere(1.0, stalk_radius_m, bump_radius_m, E_eq_Pa)
    P = np.clip(np.asarray(force_N, float), 0.0, None)
    scale = P ** (1.0 / 3.0)
    return (
        math.pi
        * unit.semi_major_m
        * unit.semi_minor_m
        * scale**2
        * (unit.max_pressure_Pa * scale) ** m
        * ellipse_pressure_factor(m)
    )


def punch_pressure_integral(force_N: np.ndarray, radius_m: np.ndarray, m: float) -> np.ndarray:
    """int p^m dA of a rigid circular flat punch of radius a on an elastic half-space (Boussinesq:
    p = F / (2 pi a sqrt(a^2 - r^2))): 2 pi a^2 / (2 - m) (F / (2 pi a^2))^m; finite for m < 2
    only (the edge pressure is singular)."""
    import numpy as np

    if m >= 2.0:
        raise StudyError(
            f"pressure_exponent = {m}: a worn cap wider than its contact is a flat punch, whose edge-singular "
            "pressure has no finite integral of p^m for m >= 2; use m < 2"
        )
    F = np.clip(np.asarray(force_N, float), 0.0, None)
    a2 = np.asarray(radius_m, float) ** 2
    return 2.0 * math.pi * a2 / (2.0 - m) * (F / (2.0 * math.pi * a2)) ** m


def worn_bump_pressure_integral(
    force_N: np.ndarray,
    plateau_radius_m: np.ndarray,
    stalk_radius_m: float,
    bump_radius_m: float,
    E_eq_Pa: float,
    m: float,
    unworn: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """int p^m dA of the stalk (cylinder of radius Rc) crossing a bump worn to a plateau of
    radius r_p > 0.

    On the plateau: a 2-D Hertz strip of chord 2 r_p (P' = F / (2 r_p), b = sqrt(4 P' Rc / pi E*))
    while b < r_p, then the plateau is a flat punch of radius r_p (`punch_pressure_integral`).
    The worn cap's gap is nowhere larger than the unworn sphere's, nor than the bare plateau's,
    so its contact is at least as large as either: where the unworn cap's Hertz ellipse is the
    larger contact (a plateau still small against it: the first ~µm of wear) the ellipse holds,
    so h -> full height gives the unworn law.  At m = 1 every branch gives F.  ``unworn``: the
    unworn ellipse's (int p^m dA, area) of these forces, when the caller has them (an ODE that
    asks at every step)."""
    import numpy as np

    F = np.clip(np.asarray(force_N, float), 0.0, None)
    r = np.asarray(plateau_radius_m, float)
    if unworn is None:
        ellipse = bump_pressure_integral(F, stalk_radius_m, bump_radius_m, E_eq_Pa, m)
        ellipse_area = bump_pressure_integral(F, stalk_radius_m, bump_radius_m, E_eq_Pa, 0.0)
    else:
        ellipse, ellipse_area = unworn
    chord = 2.0 * r
    strip = line_pressure_integral(F, chord, stalk_radius_m, E_eq_Pa, m)
    strip_area = line_pressure_integral(F, chord, stalk_radius_m, E_eq_Pa, 0.0)  # 2 b chord
    with np.errstate(invalid="ignore", divide="ignore"):
        half_width = strip_area / np.where(chord > 0, 2.0 * chord, 1.0)
    is_strip = (r > 0) & (half_width < r)
    is_punch = (r > 0) & ~is_strip & (math.pi * r**2 >= ellipse_area)
    is_strip &= strip_area >= ellipse_area
    out = np.where(is_strip, strip, ellipse)
    if is_punch.any():
        out[is_punch] = punch_pressure_integral(F[is_punch], r[is_punch], m)
    return out


def patch_pressure_integral(patches: pd.DataFrame, geometry: ContactGeometry, m: float) -> np.ndarray:
    """int p^m dA of every patch (flat strips and bump ellipses; on a worn plate, the worn caps'
    plateau contacts: `worn_bump_pressure_integral`)."""
    import numpy as np

    out = np.zeros(len(patches))
    flat = (patches["body"] == 0).to_numpy()
    if flat.any():
        out[flat] = line_pressure_integral(
            patches.loc[flat, "force_N"].to_numpy(),
            patches.loc[flat, "length_m"].to_numpy(),
            geometry.stalk_radius_m,
            geometry.E_eq_plate_Pa,
            m,
        )
    if (~flat).any() and geometry.worn:
        out[~flat] = worn_bump_pressure_integral(
            patches.loc[~flat, "force_N"].to_numpy(),
            geometry.plateau_radius_of_bodies_m(patches.loc[~flat, "body"].to_numpy()),
            geometry.stalk_radius_m,
            geometry.bump_radius_m,
            geometry.E_eq_bump_Pa,
            m,
        )
    elif (~flat).any():
        out[~flat] = bump_pressure_integral(
            patches.loc[~flat, "force_N"].to_numpy(),
            geometry.stalk_radius_m,
            geometry.bump_radius_m,
            geometry.E_eq_bump_Pa,
            m,
        )
    return out


def patch_area_m2(patches: pd.DataFrame, geometry: ContactGeometry) -> np.ndarray:
    """Contact area of every patch (int p^0 dA: strip 2 b L, ellipse pi a b, punch pi r_p^2)."""
    return patch_pressure_integral(patches, geometry, 0.0)


def pressure_power_volume_m3(
    patches: pd.DataFrame, geometry: ContactGeometry, sample_dt_s: float, K: float, H_Pa: float, m: float
) -> float:
    """Volume of dh/ds = K (p/H)^m over the patches: K / H^m sum v_slip int p^m dA dt.  At m = 1
    it is the Archard volume K/H sum F v dt (int p dA = F) whatever the patch shapes."""
    import numpy as np

    integral = patch_pressure_integral(patches, geometry, m)
    return float(K / H_Pa**m * np.sum(patches["slip_m_per_s"].to_numpy() * integral) * sample_dt_s)


def pressure_power_per_body(
    patches: pd.DataFrame, geometry: ContactGeometry, sample_dt_s: float, K: float, H_Pa: float, m: float
) -> pd.Series:
    """The same volume per body (0 flat, k bump)."""
    import pandas as pd

    vol = K / H_Pa**m * patches["slip_m_per_s"].to_numpy() * patch_pressure_integral(patches, geometry, m) * sample_dt_s
    return pd.Series(vol, index=patches.index).groupby(patches["body"].to_numpy()).sum()


# ---- one run ----------------------------------------------------------------------------------


def mass_loss_mg(run: RunContacts, m: float, K: float | None = None) -> float:
    """Mass loss [mg] over the test at exponent m (the run's K unless a calibrated one is given)."""
    return run.to_mg(
        pressure_power_volume_m3(run.patches, run.geometry, run.sample_dt_s, run.coefficient(K), run.H_Pa, m)
    )


def smooth_plate_mass_mg(run: RunContacts, m: float, K: float | None = None) -> float:
    """Mass loss [mg] over the test of the smooth plate under this run's stalk, load and speed: one
    line contact over the whole stalk length carrying load + weight, sliding at the run's speed for
    the whole test.  What the smooth DEM run gives (docs/wear-evolving.md: within 1 % at m 0-1),
    without it: the level a law nonlinear in K is calibrated against, on any run alone."""
    import numpy as np

    if not run.has_smooth_plate:
        raise ValueError("smooth_plate_mass_mg: the run's set-up has no load, stalk length or speed")
    integral = float(
        line_pressure_integral(
            np.array([run.normal_load_N]),
            np.array([run.stalk_length_m]),
            run.geometry.stalk_radius_m,
            run.geometry.E_eq_plate_Pa,
            m,
        )[0]
    )
    volume = run.coefficient(K) / run.H_Pa**m * run.speed_m_per_s * integral * run.duration_s
    return run.to_mg(volume, over_test=True)


def paper_calibrated_K(run: RunContacts, m: float) -> float:
    """K at which the smooth plate under this run's stalk (`smooth_plate_mass_mg` at exponent m)
    wears at the paper's rate (142.5 mg / 240 h): the level of a law nonlinear in K."""
    return run.K * paper_smooth_mg(run.duration_s) / smooth_plate_mass_mg(run, m)


def initial_cap_height_m(run: RunContacts, m: float, K: float) -> float:
    """Largest cap height a bump would lose if its initial-geometry rate held for the whole
    test (the inconsistency the run-in removes; > the bump height: impossible)."""
    import numpy as np

    from bionic.metrics.mechanisms.contacts import cap_height_m

    per_body = pressure_power_per_body(run.patches, run.geometry, run.sample_dt_s, K, run.H_Pa, m)
    bumps = per_body[per_body.index > 0] / run.steady_time_s * run.duration_s
    if bumps.empty:
        return 0.0
    return float(cap_height_m(np.array([bumps.max()]), run.geometry.bump_radius_m, 2.0 * run.geometry.bump_radius_m)[0])


def calibrated_ratio(smooth: RunContacts, bumped: RunContacts, m: float, smooth_mg: float) -> dict[str, float]:
    """Bumped / smooth at exponent m with K calibrated on the smooth run (closed form: linear in K)."""
    s = mass_loss_mg(smooth, m)
    K_cal = smooth.K * smooth_mg / s
    b = mass_loss_mg(bumped, m, K_cal)
    return {
        "ratio": b / smooth_mg,
        "K": K_cal,
        "bumped_mg": b,
        "cap_height_max_m": initial_cap_height_m(bumped, m, K_cal),
    }


def study_metrics(run: RunContacts, values: Mapping[str, float]) -> dict[str, float]:
    """Its study column at the study's m."""
    return {LAW.study_column: mass_loss_mg(run, values[PRESSURE_EXPONENT.setup_key])}


def _hardness_exponent(m: float) -> float:
    return m  # K / H^m


LAW = register(
    WearLaw(
        name="pressure_power",
        title="pressure power law dh/ds = K (p/H)^m",
        label="Mass loss, pressure power law (study's m)",
        spread_pct=3.7,
        parameter=PRESSURE_EXPONENT,
        study_column="wear_pressure_power_mass_loss_mg",
        curve_label="Mass loss, pressure power law",
        curve=mass_loss_mg,
        study_metrics=study_metrics,
        calibrated_ratio=calibrated_ratio,
        hardness_exponent=_hardness_exponent,
    )
)
