"""Hertz contact formulas against hand-computed values (relative tolerance 1e-9 unless stated).

Hand values: the formulas of Johnson (1985, ch. 4) evaluated by hand on round inputs, with the
intermediate numbers written out; where an elliptic integral is needed we use the lemniscatic
case e^2 = 1/2, whose K and E have closed forms (K = Gamma(1/4)^2 / (4 sqrt(pi)), Legendre's
relation 2EK - K^2 = pi/2). One elliptical case without a closed form was solved with mpmath at
30 digits (findroot of Johnson's B/A relation) and is quoted to 16 digits.
"""

from __future__ import annotations

import math

import pytest
from scipy.special import ellipe, ellipk

from bionic.errors import StudyError
from bionic.geometry import hertz as hz

REL = 1e-9


def close(actual: float, expected: float, rel: float = REL) -> bool:
    return math.isclose(actual, expected, rel_tol=rel, abs_tol=0.0)


# --- effective modulus ----------------------------------------------------------------------------


def test_effective_modulus_stalk_on_steel_hand_value() -> None:
    # 1/E* = (1 - 0.3^2)/1e8 + (1 - 0.3^2)/2.1e11 = 9.1e-9 + 4.333333...e-12 = 9.104333...e-9 Pa^-1
    # E* = 2.1e19 / (0.91 * 2.101e11) = 109 837 806.172 884 7 Pa
    assert close(hz.effective_modulus_Pa(1.0e8, 0.3, 2.1e11, 0.3), 109_837_806.1728847)


def test_effective_modulus_is_symmetric_and_halves_for_equal_bodies() -> None:
    # two equal bodies: E* = E / (2 (1 - nu^2)) = 2.1e11 / 1.82 = 115 384 615 384.615...
    assert close(hz.effective_modulus_Pa(2.1e11, 0.3, 2.1e11, 0.3), 2.1e11 / 1.82)
    assert close(hz.effective_modulus_Pa(1e8, 0.25, 2e11, 0.3), hz.effective_modulus_Pa(2e11, 0.3, 1e8, 0.25))


# --- sphere ---------------------------------------------------------------------------------------


def test_sphere_contact_hand_value() -> None:
    # P = 1 N, R = 10 mm, E* = 1 GPa:  a^3 = 3 * 1 * 0.01 / (4e9) = 7.5e-12 m^3
    # a = 1.957433820584432e-4 m; p0 = 3 / (2 pi a^2) = 12 461 410.73285066 Pa; delta = a^2/R = 3.831547161967766e-6 m
    c = hz.sphere_contact(1.0, 0.01, 1.0e9)
    assert close(c.semi_major_m, 1.957433820584432e-4)
    assert close(c.semi_minor_m, 1.957433820584432e-4)
    assert close(c.max_pressure_Pa, 12_461_410.73285066)
    assert close(c.approach_m, 3.831547161967766e-6)
    assert close(c.area_m2, math.pi * 1.957433820584432e-4**2)
    # equilibrium: the Hertz pressure integrates to the load, P = (2/3) p0 pi a^2
    assert close(2.0 / 3.0 * c.max_pressure_Pa * c.area_m2, 1.0)


# --- line contact ---------------------------------------------------------------------------------


def test_line_contact_hand_value() -> None:
    # Q = 0.5 N over L = 50 mm -> P' = 10 N/m; R = 2.5 mm; E* = 1e8 Pa
    # b^2 = 4 * 10 * 2.5e-3 / (pi * 1e8) = 1e-9 / pi -> b = 1.784124116152771e-5 m
    # p0 = 2 P' / (pi b) = 356 824.8232305542 Pa; area = 2 b L = 1.784124116152771e-6 m^2
    c = hz.line_contact(0.5, 0.05, 2.5e-3, 1.0e8)
    assert close(c.half_width_m, 1.784124116152771e-5)
    assert close(c.max_pressure_Pa, 356_824.8232305542)
    assert close(c.area_m2, 1.784124116152771e-6)
    assert close(c.load_per_length_N_per_m, 10.0)
    # Johnson's second form p0 = (P' E* / (pi R))^(1/2) and equilibrium P' = (pi/2) p0 b
    assert close(c.max_pressure_Pa, math.sqrt(10.0 * 1.0e8 / (math.pi * 2.5e-3)))
    assert close(math.pi / 2 * c.max_pressure_Pa * c.half_width_m, 10.0)


def test_cylinder_on_flat_is_line_contact_over_the_length() -> None:
    a = hz.cylinder_on_flat(0.5, 2.5e-3, 0.05, 1.0e8)
    assert close(a.area_m2, 1.784124116152771e-6)


# --- relative curvatures --------------------------------------------------------------------------


def test_relative_curvatures_textbook_cases() -> None:
    r = 0.01
    # two spheres R1 = R2 = 10 mm: A = B = (1/R1 + 1/R2)/2 = 100 1/m
    assert hz.relative_curvatures((100.0, 100.0), (100.0, 100.0)) == pytest.approx((100.0, 100.0), rel=1e-12)
    # equal cylinders crossed at 90 deg: circle, A = B = 1/(2R) = 50 1/m
    A, B = hz.relative_curvatures((1 / r, 0.0), (1 / r, 0.0), math.pi / 2)
    assert close(A, 50.0) and close(B, 50.0)
    # parallel cylinders: A = 0 along the axes, B = 1/R1/2 + 1/R2/2 = 100 1/m
    A, B = hz.relative_curvatures((1 / r, 0.0), (1 / r, 0.0), 0.0)
    assert abs(A) < 1e-12 and close(B, 100.0)


def test_stalk_on_bump_curvatures_hand_value() -> None:
    # stalk Rc = 2.5 mm (400, 0 1/m), bump R = 10 mm (100, 100 1/m):
    # A + B = (400 + 0 + 100 + 100)/2 = 300, B - A = |400 - 0|/2 = 200 -> A = 50, B = 250 1/m
    A, B = hz.relative_curvatures((400.0, 0.0), (100.0, 100.0))
    assert close(A, 50.0) and close(B, 250.0)


def test_ellipsoid_pole_curvatures_hand_value() -> None:
    # semi-axes 3.5, 1.5, 1.0 mm: c/a^2 = 1e-3 / 12.25e-6 = 81.63265306122449, c/b^2 = 1e-3 / 2.25e-6 = 444.444...
    k1, k2 = hz.ellipsoid_pole_curvatures((3.5e-3, 1.5e-3, 1.0e-3))
    assert close(k1, 81.63265306122449) and close(k2, 444.4444444444444)


# --- elliptical contact ---------------------------------------------------------------------------

# e^2 = 1/2: K = Gamma(1/4)^2 / (4 sqrt(pi)) = 1.854074677301372, E = (pi/2 + K^2)/(2K) = 1.350643881047676
K_HALF = 1.854074677301372
E_HALF = 1.350643881047676


def test_elliptic_integrals_lemniscatic_case() -> None:
    assert close(hz.elliptic_integrals(0.5)[0], K_HALF)
    assert close(hz.elliptic_integrals(0.5)[1], E_HALF)
    assert close(2 * E_HALF * K_HALF - K_HALF**2, math.pi / 2)  # Legendre's relation (hand check)


def test_elliptical_contact_lemniscatic_hand_value() -> None:
    # (a/b)^2 = 1/(1 - e^2) = 2: B/A = (2E - K)/(K - E) = 0.847213084793980 / 0.503430796253696 = 1.682878940061980
    # A = 50 1/m -> B = 84.14394700309899 1/m; P = 1 N; E* = 1 GPa
    # a^3 = 3 P (K - E) / (2 pi E* e^2 A) = 3 * 0.503430796253696 / (pi * 1e9 * 50) -> a = 2.126410226447236e-4 m
    # b = a / sqrt(2) = 1.503599090705263e-4 m; p0 = 3 P / (2 pi a b) = 14 933 523.15645333 Pa
    # delta = p0 b K / E* = 4.163145183613697e-6 m; area = pi a b = 1.004451517759755e-7 m^2
    c = hz.elliptical_contact(1.0, 50.0, 84.14394700309899, 1.0e9)
    assert close(c.semi_major_m, 2.126410226447236e-4)
    assert close(c.semi_minor_m, 1.503599090705263e-4)
    assert close(c.max_pressure_Pa, 14_933_523.15645333)
    assert close(c.approach_m, 4.163145183613697e-6)
    assert close(c.area_m2, 1.004451517759755e-7)
    assert close(c.eccentricity, math.sqrt(0.5))


def test_elliptical_contact_stalk_on_10mm_bump_mpmath_value() -> None:
    # A = 50, B = 250 1/m (stalk 2.5 mm on bump 10 mm), Q = 0.5 N, E* = 109 837 806.1728847 Pa.
    # mpmath (30 digits): e^2 = 0.8802846320461156, a = 4.077894278769787e-4 m, b = 1.410947695858045e-4 m,
    # area = 1.807576762872133e-7 m^2, p0 = 4 149 201.380572597 Pa, delta = 1.329154437552950e-5 m
    c = hz.cylinder_on_sphere(0.5, 2.5e-3, 10e-3, 109_837_806.1728847)
    assert close(c.eccentricity**2, 0.8802846320461156)
    assert close(c.semi_major_m, 4.077894278769787e-4)
    assert close(c.semi_minor_m, 1.410947695858045e-4)
    assert close(c.area_m2, 1.807576762872133e-7)
    assert close(c.max_pressure_Pa, 4_149_201.380572597)
    assert close(c.approach_m, 1.329154437552950e-5)


def test_grain_on_flat_and_on_bump_mpmath_values() -> None:
    # grain 3.5 x 1.5 x 1.0 mm on its c pole: A = c/(2a^2) = 40.81632653061224, B = c/(2b^2) = 222.2222222222222 1/m;
    # Q = 0.5 N, E* = 1/(0.91/3e8 + 0.91/2.1e11) = 329 200 043.8933392 Pa. mpmath (30 digits):
    # e^2 = 0.8927465080678542, a = 3.056329220193787e-4 m, b = 1.000934949968327e-4 m,
    # area = 9.610718572953914e-8 m^2, p0 = 7 803 786.931297926 Pa, delta = 6.039093090668028e-6 m
    c = hz.ellipsoid_on_flat(0.5, (3.5e-3, 1.5e-3, 1.0e-3), 329_200_043.8933392)
    assert close(c.eccentricity**2, 0.8927465080678542)
    assert close(c.semi_major_m, 3.056329220193787e-4)
    assert close(c.semi_minor_m, 1.000934949968327e-4)
    assert close(c.area_m2, 9.610718572953914e-8)
    assert close(c.max_pressure_Pa, 7_803_786.931297926)
    assert close(c.approach_m, 6.039093090668028e-6)
    # on a bump R = 10 mm the curvatures add: A = (81.63265306122449 + 100)/2 = 90.81632653061224,
    # B = (444.4444444444444 + 100)/2 = 272.2222222222222 1/m. mpmath: e^2 = 0.7668156882644351,
    # a = 2.174545297208312e-4 m, b = 1.050069690230493e-4 m, area = 7.173588398424005e-8 m^2,
    # p0 = 10 455 018.58128312 Pa
    bump = hz.ellipsoid_on_sphere(0.5, (3.5e-3, 1.5e-3, 1.0e-3), 10e-3, 329_200_043.8933392)
    assert close(bump.eccentricity**2, 0.7668156882644351)
    assert close(bump.semi_major_m, 2.174545297208312e-4)
    assert close(bump.semi_minor_m, 1.050069690230493e-4)
    assert close(bump.area_m2, 7.173588398424005e-8)
    assert close(bump.max_pressure_Pa, 10_455_018.58128312)
    assert bump.area_m2 < c.area_m2


@pytest.mark.parametrize("ratio", [1.001, 1.3, 2.0, 5.0, 17.0, 120.0, 3.0e3])
def test_elliptical_solution_satisfies_johnson_relations(ratio: float) -> None:
    """Independent check with scipy ellipk/ellipe (not the Carlson form used inside)."""
    A, P, E_eq = 40.0, 2.0, 5.0e8
    c = hz.elliptical_contact(P, A, A * ratio, E_eq)
    m = c.eccentricity**2
    K, E = ellipk(m), ellipe(m)
    a, b = c.semi_major_m, c.semi_minor_m
    rel = 1e-9 if ratio > 1.2 else 1e-6  # K - E cancels for nearly circular contacts in this check
    assert close(((a / b) ** 2 * E - K) / (K - E), ratio, rel)
    assert close(c.max_pressure_Pa / E_eq * b / (m * a * a) * (K - E), A, rel)
    assert close(2.0 / 3.0 * c.max_pressure_Pa * c.area_m2, P)  # equilibrium


def test_equal_curvatures_give_the_sphere_solution() -> None:
    circle = hz.elliptical_contact(1.0, 50.0, 50.0, 1.0e9)  # A = B = 1/(2R), R = 10 mm
    sphere = hz.sphere_contact(1.0, 0.01, 1.0e9)
    assert close(circle.semi_major_m, sphere.semi_major_m)
    assert close(circle.approach_m, sphere.approach_m)
    nearly = hz.elliptical_contact(1.0, 50.0, 50.0 * (1 + 1e-9), 1.0e9)  # continuous at the circle
    assert close(nearly.area_m2, sphere.area_m2, 1e-8)


def test_hamrock_brewe_hand_value() -> None:
    # A = 30, B = 120 1/m (alpha = 4), P = 1 N, E* = 2 GPa (E' = 4 GPa), R' = 1/(2 (A + B)) = 1/300 m
    # k = 4^(2/pi) = 2.417036977698201, E = 1 + (pi/2 - 1)/4 = 1.142699081698724,
    # F = pi/2 + (pi/2 - 1) ln 4 = 2.362088055978608
    # a = (6 k^2 E P R' / (pi E'))^(1/3) = 2.198397389925008e-4 m,
    # b = (6 E P R' / (pi k E'))^(1/3) = 9.095423074654787e-5 m
    # p0 = 3 P / (2 pi a b) = 23 878 788.09126274 Pa;
    # delta = F (9/(2 E R') (P/(pi k E'))^2)^(1/3) = 2.565082126531353e-6 m
    c = hz.elliptical_contact_hamrock_brewe(1.0, 30.0, 120.0, 2.0e9)
    assert close(c.semi_major_m, 2.198397389925008e-4)
    assert close(c.semi_minor_m, 9.095423074654787e-5)
    assert close(c.max_pressure_Pa, 23_878_788.09126274)
    assert close(c.approach_m, 2.565082126531353e-6)


@pytest.mark.parametrize("ratio", [1.0, 1.5, 2.0, 5.0, 10.0])
def test_hamrock_brewe_cross_check(ratio: float) -> None:
    """Hamrock & Brewe (1983) agree with the exact solution within 2 % (area, p0) and 4 % (a/b) for B/A <= 10."""
    exact = hz.elliptical_contact(1.0, 30.0, 30.0 * ratio, 2.0e9)
    approx = hz.elliptical_contact_hamrock_brewe(1.0, 30.0, 30.0 * ratio, 2.0e9)
    assert approx.area_m2 == pytest.approx(exact.area_m2, rel=0.02)
    assert approx.max_pressure_Pa == pytest.approx(exact.max_pressure_Pa, rel=0.02)
    assert approx.axis_ratio == pytest.approx(exact.axis_ratio, rel=0.04)
    assert approx.approach_m == pytest.approx(exact.approach_m, rel=0.03)


def test_hamrock_brewe_is_exact_for_a_circle() -> None:
    exact = hz.sphere_contact(1.0, 0.01, 1.0e9)
    approx = hz.elliptical_contact_hamrock_brewe(1.0, 50.0, 50.0, 1.0e9)
    # k = 1, E = 1 + (pi/2 - 1) = pi/2, F = pi/2: the formulas reduce to the sphere's
    assert close(approx.semi_major_m, exact.semi_major_m)
    assert close(approx.approach_m, exact.approach_m)


def test_greenwood_equivalent_radius() -> None:
    # sphere: curvatures 100, 100 -> R_e = (100 * 100 * 200 / 2)^(-1/3) = 1e-6^(1/3) = 0.01 m
    assert close(hz.greenwood_equivalent_radius_m(100.0, 100.0), 0.01)
    exact = hz.elliptical_contact(1.0, 30.0, 90.0, 2.0e9)  # curvatures 60, 180 1/m
    circle = hz.sphere_contact(1.0, hz.greenwood_equivalent_radius_m(60.0, 180.0), 2.0e9)
    assert circle.area_m2 == pytest.approx(exact.area_m2, rel=0.01)  # Greenwood: "good approximation"


# --- physics of the paper's cases -----------------------------------------------------------------


def test_bump_area_grows_toward_the_flat_plate_for_the_grain() -> None:
    axes, E_eq = (3.5e-3, 1.5e-3, 1.0e-3), 3.0e8
    flat = hz.ellipsoid_on_flat(0.5, axes, E_eq).area_m2
    areas = [hz.ellipsoid_on_sphere(0.5, axes, r, E_eq).area_m2 for r in (1e-4, 1e-3, 1e-2, 1e-1, 10.0)]
    assert all(x < y for x, y in zip(areas, areas[1:]))
    assert areas[-1] < flat
    assert areas[-1] == pytest.approx(flat, rel=1e-3)  # R = 10 m: a flat plate within 0.1 %


def test_small_bump_limit_scales_as_radius_two_thirds() -> None:
    # R -> 0: the bump dominates the curvature, A ~ (3 Q R / 4 E*)^(2/3) -> 0 and p0 ~ R^(-2/3) -> inf
    r1, r2 = 1e-7, 2e-7
    for case in (
        lambda r: hz.cylinder_on_sphere(0.5, 2.5e-3, r, 1e8),
        lambda r: hz.ellipsoid_on_sphere(0.5, (3.5e-3, 1.5e-3, 1e-3), r, 1e8),
    ):
        slope = math.log(case(r2).area_m2 / case(r1).area_m2) / math.log(r2 / r1)
        assert slope == pytest.approx(2.0 / 3.0, abs=2e-3)
        assert case(r1).max_pressure_Pa > case(r2).max_pressure_Pa


def test_stalk_on_bump_ellipse_lies_along_the_stalk_and_grows_with_radius() -> None:
    small = hz.cylinder_on_sphere(0.5, 2.5e-3, 1e-3, 1e8)
    large = hz.cylinder_on_sphere(0.5, 2.5e-3, 1e-2, 1e8)
    assert large.area_m2 > small.area_m2 and large.axis_ratio > small.axis_ratio > 1.0


@pytest.mark.parametrize(
    "call, field",
    [
        (lambda: hz.sphere_contact(-1.0, 0.01, 1e9), "load_N"),
        (lambda: hz.line_contact(1.0, 0.05, 0.0, 1e9), "radius_m"),
        (lambda: hz.cylinder_on_sphere(1.0, 2.5e-3, -1e-3, 1e9), "sphere_radius_m"),
        (lambda: hz.ellipsoid_on_flat(1.0, (1e-3, 2e-3, 3e-3), 1e9), "semi_axes_m"),
        (lambda: hz.effective_modulus_Pa(1e8, 0.6, 2e11, 0.3), "nu1"),
        (lambda: hz.sphere_contact(1.0, float("nan"), 1e9), "radius_m"),
    ],
)
def test_bad_input_names_the_argument(call, field: str) -> None:
    with pytest.raises(StudyError, match=field) as info:
        call()
    assert "\n" not in str(info.value)
