"""The pressure laws on worn caps (docs/wear-evolving.md, "Continuum pressure on worn caps"): the
stalk cylinder on a bump's plateau is a 2-D Hertz strip of chord 2 r_p, then a flat punch; an
unworn bump keeps the Hertz ellipse.  Each against an analytic result with a stated tolerance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate
from synthetic_contacts import small_bumped_run

from bionic.geometry import hertz
from bionic.geometry.cap import plateau_radius_m
from bionic.metrics.mechanisms.contacts import ContactGeometry, RunContacts
from bionic.metrics.mechanisms.laws import pressure_power as pp

RC, R_BUMP, E_EQ = 2.5e-3, 1.4875e-3, 1.1e8


def _worn(force_N: float, r_p: float, m: float) -> float:
    return float(pp.worn_bump_pressure_integral(np.array([force_N]), np.array([r_p]), RC, R_BUMP, E_EQ, m)[0])


@pytest.mark.parametrize("m", [0.0, 0.3, 0.586, 1.0, 1.7])
def test_a_wide_plateau_is_the_hertz_strip_of_its_chord(m):
    """0.3 N on a plateau of 0.8 mm (the paper plate worn to its mass): b = 0.13 mm < r_p, so the
    contact is the 2-D Hertz strip of length 2 r_p (`hertz.line_contact`, Johnson 1985), int p^m dA
    = 2 r_p x quadrature of p0^m (1 - x^2/b^2)^(m/2) over the width (1e-6); m = 1 gives F (1e-12)."""
    F, r_p = 0.3, 0.8e-3
    line = hertz.line_contact(F, 2 * r_p, RC, E_EQ)
    assert line.half_width_m < r_p
    width = integrate.quad(
        lambda x: (line.max_pressure_Pa * math.sqrt(max(0.0, 1 - (x / line.half_width_m) ** 2))) ** m,
        -line.half_width_m,
        line.half_width_m,
    )[0]
    assert _worn(F, r_p, m) == pytest.approx(2 * r_p * width, rel=1e-6)
    if m == 1.0:
        assert _worn(F, r_p, m) == pytest.approx(F, rel=1e-12)


@pytest.mark.parametrize("m", [0.0, 0.586, 1.0, 1.5])
def test_a_plateau_narrower_than_its_strip_is_a_flat_punch(m):
    """0.3 N on a plateau of 0.15 mm: the strip would be b = 0.17 mm wide (> r_p) and the plateau
    covers more than the unworn ellipse, so the plateau is a rigid flat punch on the stalk
    (Boussinesq, p = F / (2 pi a sqrt(a^2 - r^2))): int p^m 2 pi r dr by quadrature (1e-6); m = 1
    gives F, m = 0 the plateau's area; m >= 2 has no finite integral and is refused."""
    F, r_p = 0.3, 0.15e-3
    assert hertz.line_contact(F, 2 * r_p, RC, E_EQ).half_width_m > r_p
    ellipse = hertz.cylinder_on_sphere(F, RC, R_BUMP, E_EQ)
    assert math.pi * r_p**2 > math.pi * ellipse.semi_major_m * ellipse.semi_minor_m

    def p(r: float) -> float:
        return F / (2 * math.pi * r_p * math.sqrt(r_p**2 - r**2))

    numeric = integrate.quad(lambda r: p(r) ** m * 2 * math.pi * r, 0, r_p, limit=200)[0]
    assert _worn(F, r_p, m) == pytest.approx(numeric, rel=1e-6)
    if m == 1.0:
        assert _worn(F, r_p, m) == pytest.approx(F, rel=1e-12)
    if m == 0.0:
        assert _worn(F, r_p, m) == pytest.approx(math.pi * r_p**2, rel=1e-12)
    from bionic.errors import StudyError

    with pytest.raises(StudyError, match="m >= 2"):
        _worn(F, r_p, 2.0)


@pytest.mark.parametrize("m", [0.0, 0.586, 1.5])
def test_the_limits_full_height_is_the_ellipse_and_a_large_plateau_the_line_contact(m):
    """h -> H0 (plateau 1 µm, smaller than the ellipse): today's Hertz ellipse exactly; a
    plateau of 1.2 mm: the smooth plate's line contact of the same length (mean pressure F / A of
    `hertz.line_contact`, 1e-9); between, the worn integral is continuous at m = 1 (= F)."""
    F = 0.3
    ellipse = pp.bump_pressure_integral(np.array([F]), RC, R_BUMP, E_EQ, m)[0]
    assert _worn(F, 1e-6, m) == ellipse
    r_big = 1.2e-3
    line = hertz.line_contact(F, 2 * r_big, RC, E_EQ)
    area = float(pp.worn_bump_pressure_integral(np.array([F]), np.array([r_big]), RC, R_BUMP, E_EQ, 0.0)[0])
    assert F / area == pytest.approx(F / (2 * line.half_width_m * 2 * r_big), rel=1e-9)
    radii = np.linspace(1e-6, 1.4e-3, 300)
    at_one = pp.worn_bump_pressure_integral(np.full(300, F), radii, RC, R_BUMP, E_EQ, 1.0)
    assert np.allclose(at_one, F, rtol=1e-12)


def _run(height_left_m: list[float] | None) -> RunContacts:
    contacts, steps, setup, params = small_bumped_run()
    if height_left_m is not None:
        setup = {**setup, "plate_state_height_left_m": height_left_m}
    return RunContacts.build(contacts, steps, setup, ContactGeometry.from_run(setup, params, 2.5e-3), 6e-3)


def test_an_unworn_state_leaves_the_pressure_law_byte_for_byte_and_a_worn_bump_reads_its_height():
    """The hand-made run (bumps = bodies 3, 4) without a state and with an unworn state: the same
    pressure-law mass loss and per-body volumes, bit for bit.  Bump 2 (body 3) worn 0.3 mm: the
    set-up's height is read (plateau radius of `plate.plateau_radius_m`), only body 3's volume
    changes, and at m = 1 nothing changes (Archard, 1e-12)."""
    from bionic.metrics.mechanisms.per_bump import body_rates_m3_per_s

    full = 1.4875e-3
    plain, unworn = _run(None), _run([full] * 6)
    assert not unworn.geometry.worn
    m = 0.586
    assert pp.mass_loss_mg(unworn, m) == pp.mass_loss_mg(plain, m)

    def rates(run: RunContacts, exponent: float) -> np.ndarray:
        return body_rates_m3_per_s(run, lambda r: pp.mass_loss_mg(r, exponent), 6)

    assert rates(unworn, m).tolist() == rates(plain, m).tolist()
    heights = [full] * 6
    heights[2] = full - 0.3e-3
    worn = _run(heights)
    assert worn.geometry.bump_plateau_radius_m[2] == pytest.approx(plateau_radius_m(R_BUMP, 0.0, full - 0.3e-3))
    assert worn.geometry.bump_plateau_radius_m[2] == pytest.approx(math.sqrt(2 * R_BUMP * 0.3e-3 - 0.3e-3**2))
    before, after = rates(plain, m), rates(worn, m)
    assert after[3] != pytest.approx(before[3], rel=1e-3, abs=0)
    assert np.delete(after, 3).tolist() == np.delete(before, 3).tolist()
    assert rates(worn, 1.0) == pytest.approx(rates(plain, 1.0), rel=1e-12)
