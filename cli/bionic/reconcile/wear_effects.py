"""Wear-mechanism effects for `bionic reconcile` (issue 14, docs/wear-mechanisms.md).

Kept apart from the effect library (`bionic.reconcile.effects`) until that library's registry is
merged: `WEAR_EFFECTS` lists them; `bionic.reconcile.effects.register(effect)` adds one.  Both are
post-processing effects: every sliding run stores each mechanism's response curve
(`bionic.metrics.mechanisms.mechanism_curves`), so a parameter value costs no run, and
`study_mechanism_mass_loss_mg(metrics, study.wear)` is the mass loss of the study's selected
mechanism (None: plain Archard) that the mass-loss prediction uses.
"""

from __future__ import annotations

from bionic.reconcile.effects import Effect
WEAR_PRESSURE_POWER = Effect(
    name="wear_pressure_power",
    title="pressure-dependent wear law on the Hertz contact patches",
    description="The local wear law is dh/ds = K (p/H)^m instead of Archard's m = 1, evaluated on the continuum "
                "contact patches (the stalk's line contact on the flat plate, the stalk-on-cap ellipses) with "
                "the patch force from the simulation: with m < 1 (soft-abrasive wear limited by the contact "
                "area) the high-pressure bump contacts wear less per unit load than the line contact.",
    parameter="pressure exponent", symbol="m", unit="-", scale=1.0, display_unit="",
    kinds=("sliding",),
    responses=("mass_loss_mg",),
    prior=lambda s: (0.0, 1.0),
    grid=lambda s: (),
    engine=lambda m, s: {},
    post=lambda m, s: {"wear.mechanisms": ("pressure_power",), "wear.pressure_exponent": float(m)},
    coordinate=lambda m, s: m,
    neutral_coordinate=lambda s: 1.0,
    neutral_side="high",
    scaling={"load_N": 0.12, "bump_spacing_mm": -0.02},  # bumped/smooth ratio, measured 0.5 -> 1 N, S 1 -> 3 mm
    how="wear.mechanisms: [pressure_power], wear.pressure_exponent: m (post-processing of the same runs: "
        "the run's stored curve of the mass loss over m)",
    notes="initial cap geometry (docs/wear-mechanisms.md: -64 % at m = 0.59; with the caps wearing flat over "
          "the 240 h the same -64 % needs m -> 0, see pressure_power_run_in there, not a reconcile effect: "
          "nonlinear in K).",
)

WEAR_TRACK_ENGAGEMENT = Effect(
    name="wear_track_engagement",
    title="abrasive engagement growing along uninterrupted contact tracks",
    description="Ploughing grooves form along an uninterrupted contact track: the wear rate of a track rises "
                "as 1 - exp(-s/lambda) with its continuous sliding length s and restarts when the stalk leaves "
                "the surface; the bumps interrupt the tracks (median 60 um on a bump), the smooth plate's line "
                "contact never breaks.",
    parameter="engagement length", symbol="lambda", unit="mm", scale=1.0, display_unit="mm",
    kinds=("sliding",),
    responses=("mass_loss_mg",),
    prior=lambda s: (0.0, 5.0),
    grid=lambda s: (),
    engine=lambda lam, s: {},
    post=lambda lam, s: {"wear.mechanisms": ("track_engagement",), "wear.engagement_length_mm": float(lam)},
    coordinate=lambda lam, s: lam,
    neutral_coordinate=lambda s: 0.0,
    neutral_side="low",
    scaling={"load_N": 0.25, "bump_spacing_mm": -0.03},  # bumped/smooth ratio, measured 0.5 -> 1 N, S 1 -> 3 mm
    how="wear.mechanisms: [track_engagement], wear.engagement_length_mm: lambda (post-processing of the same "
        "runs: the run's stored curve of the mass loss over lambda)",
)

#: the wear-mechanism effects, in the order a reconcile tries them
WEAR_EFFECTS = (WEAR_PRESSURE_POWER, WEAR_TRACK_ENGAGEMENT)
