"""Analytic Hertz contact of elastic bodies (paper section 2.3, Fig. 7).

Reference: K. L. Johnson, *Contact Mechanics*, Cambridge University Press, 1985, chapter 4
("Normal contact of elastic solids: Hertz theory"):

* effective modulus        1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2
* sphere on sphere / flat  a = (3 P R / 4 E*)^(1/3),  p0 = 3 P / (2 pi a^2),  delta = a^2 / R
* two-dimensional contact of parallel cylinders (load P' per unit length)
                           b = (4 P' R / pi E*)^(1/2),  p0 = 2 P' / (pi b) = (P' E* / pi R)^(1/2)
* general (elliptical) contact: the gap h = A x^2 + B y^2 (A <= B) gives an ellipse with semi-axes
  a >= b, eccentricity e^2 = 1 - (b/a)^2 and the complete elliptic integrals K(e), E(e):
      B/A = [(a/b)^2 E(e) - K(e)] / [K(e) - E(e)]
      A   = (p0 / E*) (b / (e^2 a^2)) [K(e) - E(e)]
      delta = (p0 / E*) b K(e),   p0 = 3 P / (2 pi a b)

The eccentricity is solved numerically (scipy brentq). K and E come from scipy.special.ellipk /
ellipkm1 / ellipe; the differences K - E and E - (1-e^2) K, which cancel badly for a nearly
circular contact, are evaluated with Carlson's symmetric integral R_D (the same exact integrals,
DLMF 19.25.1): K - E = (m/3) R_D(0, 1-m, 1) and E - (1-m) K = (m(1-m)/3) R_D(0, 1, 1-m), m = e^2.

Cross-checks: Hamrock & Brewe (1983), "Simplified solution for stresses and deformations",
J. Lubrication Technol. 105(2):171-177 (k = alpha^(2/pi), E ~ 1 + (pi/2 - 1)/alpha,
F ~ pi/2 + (pi/2 - 1) ln alpha), and Greenwood (1985), J. Tribology 107:501-504 (equivalent
radius (AB(A+B)/2)^(-1/3) for area and pressure).

All inputs and outputs are SI (m, N, Pa). Bad input raises StudyError naming the argument.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.special import ellipe, ellipk, ellipkm1, elliprd

from bionic.errors import StudyError

#: Paper section 2.3: contact areas as "the bump radius increases from 0 mm to 10 mm" (the numbers
#: `bionic hertz` and the report's Fig. 7 compare with)
PAPER_FIG7: dict[str, dict[str, float]] = {
    "stalk": {"area_at_0_mm2": 7.26, "area_at_10_mm2": 3.63, "change_pct": -50.0},
    "grain": {"area_at_0_mm2": 0.0983, "area_at_10_mm2": 0.0783, "change_pct": -20.3},
}

#: (b/a)^2 below which an ellipse counts as degenerate (a/b > 1e8): no physical contact is that thin.
_MIN_AXIS_RATIO_SQ = 1e-16


@dataclass(frozen=True)
class LineContact:
    """Two-dimensional Hertz contact of a cylinder over a length (per-unit-length load)."""

    half_width_m: float
    length_m: float
    load_N: float
    max_pressure_Pa: float

    @property
    def load_per_length_N_per_m(self) -> float:
        return self.load_N / self.length_m

    @property
    def area_m2(self) -> float:
        """Nominal contact area: the strip 2 b x L."""
        return 2.0 * self.half_width_m * self.length_m


@dataclass(frozen=True)
class EllipticalContact:
    """Point (elliptical or circular) Hertz contact: semi-axes a >= b."""

    semi_major_m: float
    semi_minor_m: float
    load_N: float
    max_pressure_Pa: float
    approach_m: float

    @property
    def area_m2(self) -> float:
        return math.pi * self.semi_major_m * self.semi_minor_m

    @property
    def axis_ratio(self) -> float:
        """a / b >= 1."""
        return self.semi_major_m / self.semi_minor_m

    @property
    def eccentricity(self) -> float:
        return math.sqrt(max(0.0, 1.0 - (self.semi_minor_m / self.semi_major_m) ** 2))


def _positive(name: str, value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise StudyError(f"{name} = {value!r}: must be a finite number > 0")
    return float(value)


def _non_negative(name: str, value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
        raise StudyError(f"{name} = {value!r}: must be a finite number >= 0")
    return float(value)


def effective_modulus_Pa(E1_Pa: float, nu1: float, E2_Pa: float, nu2: float) -> float:
    """Contact modulus E* of two elastic bodies: 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2."""
    _positive("E1_Pa", E1_Pa)
    _positive("E2_Pa", E2_Pa)
    for name, nu in (("nu1", nu1), ("nu2", nu2)):
        if not (isinstance(nu, (int, float)) and math.isfinite(nu) and -1.0 < nu < 0.5):
            raise StudyError(f"{name} = {nu!r}: a Poisson ratio must be in (-1, 0.5)")
    return 1.0 / ((1.0 - nu1**2) / E1_Pa + (1.0 - nu2**2) / E2_Pa)


def line_contact(load_N: float, length_m: float, radius_m: float, E_eq_Pa: float) -> LineContact:
    """Cylinder of (relative) radius R on a flat over `length_m` (Johnson 1985, 2-D Hertz contact)."""
    _positive("load_N", load_N)
    _positive("length_m", length_m)
    _positive("radius_m", radius_m)
    _positive("E_eq_Pa", E_eq_Pa)
    per_length = load_N / length_m
    half_width = math.sqrt(4.0 * per_length * radius_m / (math.pi * E_eq_Pa))
    return LineContact(half_width, length_m, load_N, 2.0 * per_length / (math.pi * half_width))


def sphere_contact(load_N: float, radius_m: float, E_eq_Pa: float) -> EllipticalContact:
    """Sphere of relative radius R (1/R = 1/R1 + 1/R2) on a sphere or flat: circular contact."""
    _positive("load_N", load_N)
    _positive("radius_m", radius_m)
    _positive("E_eq_Pa", E_eq_Pa)
    a = (3.0 * load_N * radius_m / (4.0 * E_eq_Pa)) ** (1.0 / 3.0)
    return EllipticalContact(a, a, load_N, 3.0 * load_N / (2.0 * math.pi * a * a), a * a / radius_m)


def relative_curvatures(
    body1_per_m: tuple[float, float], body2_per_m: tuple[float, float], angle_rad: float = 0.0
) -> tuple[float, float]:
    """Gap coefficients (A, B), A <= B, of two convex bodies from their principal curvatures.

    Johnson 1985, Sect. 4.1: A + B = (k1' + k1'' + k2' + k2'')/2 and
    B - A = (1/2) sqrt((k1'-k1'')^2 + (k2'-k2'')^2 + 2 (k1'-k1'')(k2'-k2'') cos 2 alpha), where
    alpha is the angle between the planes of k1' and k2'. A flat has curvatures (0, 0).
    """
    k1a, k1b = (_non_negative("body1 curvature [1/m]", k) for k in body1_per_m)
    k2a, k2b = (_non_negative("body2 curvature [1/m]", k) for k in body2_per_m)
    if not math.isfinite(angle_rad):
        raise StudyError(f"angle_rad = {angle_rad!r}: must be finite")
    total = 0.5 * (k1a + k1b + k2a + k2b)  # A + B
    d1, d2 = k1a - k1b, k2a - k2b
    diff = 0.5 * math.sqrt(max(0.0, d1 * d1 + d2 * d2 + 2.0 * d1 * d2 * math.cos(2.0 * angle_rad)))  # B - A
    return 0.5 * (total - diff), 0.5 * (total + diff)


def ellipsoid_pole_curvatures(semi_axes_m: tuple[float, float, float]) -> tuple[float, float]:
    """Principal curvatures [1/m] of an ellipsoid a >= b >= c at the pole of its shortest axis c.

    The ellipsoid rests on its flattest side (c normal to the plate); near (0, 0, c) its surface
    is z = c - x^2 c/(2 a^2) - y^2 c/(2 b^2), so the radii of curvature are a^2/c and b^2/c.
    """
    a, b, c = (_positive(f"semi_axes_m[{i}]", v) for i, v in enumerate(semi_axes_m))
    if not a >= b >= c:
        raise StudyError(f"semi_axes_m = ({a}, {b}, {c}): must be ordered a >= b >= c")
    return c / (a * a), c / (b * b)


def _curvature_ratio(p: float) -> float:
    """B/A of an ellipse with (b/a)^2 = p, from Carlson's R_D (no cancellation near p = 1)."""
    return float(elliprd(0.0, 1.0, p) / elliprd(0.0, p, 1.0))


def axis_ratio_squared(A_per_m: float, B_per_m: float) -> float:
    """(b/a)^2 = 1 - e^2 of the contact ellipse for gap coefficients A <= B (solved numerically)."""
    _positive("A_per_m", A_per_m)
    _positive("B_per_m", B_per_m)
    if B_per_m < A_per_m:
        raise StudyError(f"A_per_m = {A_per_m}, B_per_m = {B_per_m}: need A <= B")
    ratio = B_per_m / A_per_m
    if ratio == 1.0:
        return 1.0
    low = math.log(_MIN_AXIS_RATIO_SQ)
    if _curvature_ratio(_MIN_AXIS_RATIO_SQ) < ratio:
        raise StudyError(f"B/A = {ratio:.6g}: curvatures too different (contact ellipse thinner than 1e-8)")
    from scipy.optimize import brentq  # here, not at import: scipy.optimize costs ~0.8 s of every CLI start

    log_p = brentq(lambda q: _curvature_ratio(math.exp(q)) - ratio, low, 0.0, xtol=1e-15, rtol=1e-15, maxiter=500)
    return math.exp(log_p)


def elliptic_integrals(p: float) -> tuple[float, float]:
    """K(e), E(e) for (b/a)^2 = p = 1 - e^2 (scipy: parameter m = e^2; ellipkm1 keeps K exact near e -> 1)."""
    return float(ellipkm1(p) if p < 0.5 else ellipk(1.0 - p)), float(ellipe(1.0 - p))


def elliptical_contact(load_N: float, A_per_m: float, B_per_m: float, E_eq_Pa: float) -> EllipticalContact:
    """Exact Hertz elliptical contact for the gap h = A x^2 + B y^2 (Johnson 1985, Sect. 4.2).

    The major semi-axis a lies along x (the direction of the smaller relative curvature A).
    """
    _positive("load_N", load_N)
    _positive("E_eq_Pa", E_eq_Pa)
    A, B = min(A_per_m, B_per_m), max(A_per_m, B_per_m)
    p = axis_ratio_squared(A, B)
    # A = (p0/E*)(b/(e^2 a^2))(K - E) with p0 = 3P/(2 pi a b) and K - E = (e^2/3) R_D(0, p, 1):
    a = (load_N * float(elliprd(0.0, p, 1.0)) / (2.0 * math.pi * E_eq_Pa * A)) ** (1.0 / 3.0)
    b = a * math.sqrt(p)
    p0 = 3.0 * load_N / (2.0 * math.pi * a * b)
    K, _ = elliptic_integrals(p)
    return EllipticalContact(a, b, load_N, p0, p0 * b * K / E_eq_Pa)


def elliptical_contact_hamrock_brewe(
    load_N: float, A_per_m: float, B_per_m: float, E_eq_Pa: float
) -> EllipticalContact:
    """Approximate elliptical contact, Hamrock & Brewe (1983): a cross-check of the exact solution.

    With Rx = 1/(2B) <= Ry = 1/(2A), alpha = Ry/Rx, 1/R' = 1/Rx + 1/Ry, E' = 2 E*:
    k = alpha^(2/pi), E ~ 1 + (pi/2 - 1)/alpha, F ~ pi/2 + (pi/2 - 1) ln alpha,
    a = (6 k^2 E P R'/(pi E'))^(1/3), b = (6 E P R'/(pi k E'))^(1/3),
    delta = F (9/(2 E R')) (P/(pi k E'))^2)^(1/3).
    """
    _positive("load_N", load_N)
    _positive("E_eq_Pa", E_eq_Pa)
    A, B = min(A_per_m, B_per_m), max(A_per_m, B_per_m)
    _positive("A_per_m", A)
    alpha = B / A
    q = math.pi / 2.0 - 1.0
    k = alpha ** (2.0 / math.pi)
    e_int = 1.0 + q / alpha
    f_int = math.pi / 2.0 + q * math.log(alpha)
    r_prime = 1.0 / (2.0 * (A + B))
    e_prime = 2.0 * E_eq_Pa
    a = (6.0 * k * k * e_int * load_N * r_prime / (math.pi * e_prime)) ** (1.0 / 3.0)
    b = (6.0 * e_int * load_N * r_prime / (math.pi * k * e_prime)) ** (1.0 / 3.0)
    delta = f_int * ((9.0 / (2.0 * e_int * r_prime)) * (load_N / (math.pi * k * e_prime)) ** 2) ** (1.0 / 3.0)
    return EllipticalContact(a, b, load_N, 3.0 * load_N / (2.0 * math.pi * a * b), delta)


def greenwood_equivalent_radius_m(A_per_m: float, B_per_m: float) -> float:
    """Greenwood (1985): a circle of radius R_e = (AB(A+B)/2)^(-1/3) has about the same area and p0."""
    _positive("A_per_m", A_per_m)
    _positive("B_per_m", B_per_m)
    return (A_per_m * B_per_m * (A_per_m + B_per_m) / 2.0) ** (-1.0 / 3.0)


# --- the paper's four cases (Fig. 7) ------------------------------------------------------------


def cylinder_on_flat(load_N: float, cylinder_radius_m: float, length_m: float, E_eq_Pa: float) -> LineContact:
    """Stalk (elastic cylinder) lying on a flat plate: line contact over the stalk's contact length."""
    return line_contact(load_N, length_m, cylinder_radius_m, E_eq_Pa)


def cylinder_on_sphere(
    load_N: float, cylinder_radius_m: float, sphere_radius_m: float, E_eq_Pa: float
) -> EllipticalContact:
    """Stalk crossing a single spherical bump: curvatures (1/Rc, 0) + (1/R, 1/R) -> ellipse.

    A = 1/(2R) along the stalk's axis, B = (1/Rc + 1/R)/2 across it; the ellipse is long along the
    stalk. Valid while its length 2a stays well below the stalk's contact length.
    """
    kc = 1.0 / _positive("cylinder_radius_m", cylinder_radius_m)
    ks = 1.0 / _positive("sphere_radius_m", sphere_radius_m)
    A, B = relative_curvatures((kc, 0.0), (ks, ks))
    return elliptical_contact(load_N, A, B, E_eq_Pa)


def ellipsoid_on_flat(load_N: float, semi_axes_m: tuple[float, float, float], E_eq_Pa: float) -> EllipticalContact:
    """Grain (ellipsoid a >= b >= c resting on its c pole) on a flat plate."""
    k1, k2 = ellipsoid_pole_curvatures(semi_axes_m)
    A, B = relative_curvatures((k1, k2), (0.0, 0.0))
    return elliptical_contact(load_N, A, B, E_eq_Pa)


def ellipsoid_on_sphere(
    load_N: float, semi_axes_m: tuple[float, float, float], sphere_radius_m: float, E_eq_Pa: float
) -> EllipticalContact:
    """Grain on a single spherical bump: the principal curvatures add, (c/a^2 + 1/R, c/b^2 + 1/R)."""
    k1, k2 = ellipsoid_pole_curvatures(semi_axes_m)
    ks = 1.0 / _positive("sphere_radius_m", sphere_radius_m)
    A, B = relative_curvatures((k1, k2), (ks, ks))
    return elliptical_contact(load_N, A, B, E_eq_Pa)
