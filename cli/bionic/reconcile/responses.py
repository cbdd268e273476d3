"""The measured quantities the model predicts, each with how a done run's metrics predict it.

A `Response` reads its value from a run's metrics, post-processed per the row's study (e.g. the
modulus uses the study's bending.modulus_section; the mass loss its wear law and K).  What an
effect's own run kind adds (the grains' three-body wear) is the effect's (effects.Effect.adds).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from bionic.geometry.stalk import second_moment_m4
from bionic.metrics.mechanisms import study_mechanism_mass_loss_mg, test_hours
from bionic.study import Study
from bionic.units import MM

Metrics = Mapping[str, Any]


def _stiffness_N_per_m(metrics: Metrics, study: Study) -> float:
    """Midspan stiffness on the study's deflection basis (axis, or the crosshead travel)."""
    basis = getattr(study.bending, "deflection_basis", "axis")
    return float(metrics["crosshead_stiffness_N_per_m"] if basis == "crosshead" else metrics["stiffness_N_per_m"])


def _modulus_Pa(metrics: Metrics, study: Study) -> float:
    """E = k L^3 / (48 I) with the I of the study's bending.modulus_section (paper Eq. 2)."""
    span = study.bending.span_mm * MM
    inertia = second_moment_m4(study.stalk, study.bending.modulus_section)
    return _stiffness_N_per_m(metrics, study) * span**3 / (48.0 * inertia)


def _metric(name: str) -> Callable[[Metrics, Study], float]:
    def read(metrics: Metrics, study: Study) -> float:
        return float(metrics[name])

    return read


def two_body_mass_loss_mg(metrics: Metrics, study: Study) -> float:
    """The stalk's own wear of the steel [mg] over the study's test duration: a selected wear
    mechanism, else Archard (+ Finnie).  The run's metrics are over its own duration (a run does
    not depend on it: reconcile runs every weighing time of a condition once); every law but the
    run-in is linear in time, the run-in reads its level curves at the study's K x T."""
    archard_mg = float(metrics["archard_mass_loss_mg"])
    volume = float(metrics["archard_volume_m3"])
    wear = study.wear
    hours, run_hours = test_hours(metrics, wear)
    mechanism_mg = study_mechanism_mass_loss_mg(metrics, wear)  # a wear mechanism (docs/wear-mechanisms.md)
    if mechanism_mg is not None:
        return mechanism_mg
    # Archard scales with K/H of this study; Finnie is weighted by wear.finnie_weight (metrics.wear)
    ratio = (wear.archard_K / wear.hardness_Pa) / (float(metrics["archard_K"]) / float(metrics["hardness_Pa"]))
    archard_now = volume * ratio
    combined = archard_now + wear.finnie_weight * wear.archard_K / wear.hardness_Pa * float(
        metrics["finnie_integral_N_m"]
    )
    if volume <= 0:
        return 0.0 if combined <= 0 else math.nan
    return archard_mg / volume * combined * hours / run_hours


@dataclass(frozen=True)
class Response:
    """A measured quantity the model predicts."""

    name: str
    kind: str
    unit: str
    description: str
    low: float = 0.0  # allowed range of a measured value (exclusive low unless 0 allowed)
    high: float = math.inf
    allow_zero: bool = False
    predict: Callable[[Metrics, Study], float] | None = None  # the value from a done run's metrics


RESPONSES: dict[str, Response] = {
    r.name: r
    for r in (
        Response(
            "bending_modulus_Pa",
            "bending",
            "Pa",
            "three-point bending modulus E = F L^3 / (48 S I), paper Eq. (2), with the I of the study's "
            "bending.modulus_section (solid: pi d^4 / 64)",
            1e5,
            1e13,
            predict=_modulus_Pa,
        ),
        Response(
            "bending_stiffness_N_per_m",
            "bending",
            "N/m",
            "midspan bending stiffness F / S",
            1e-3,
            1e12,
            predict=_stiffness_N_per_m,
        ),
        Response(
            "friction_coefficient",
            "sliding",
            "-",
            "mean friction force / mean normal force of the bottom plate",
            0.0,
            5.0,
            allow_zero=True,
            predict=_metric("friction_coefficient"),
        ),
        Response(
            "normal_force_N",
            "sliding",
            "N",
            "time-averaged total normal force on the stalk from the bottom plate",
            0.0,
            1e4,
            predict=_metric("normal_force_total_mean_N"),
        ),
        Response(
            "normal_force_per_contact_N",
            "sliding",
            "N",
            "mean normal force per stalk-plate contact",
            0.0,
            1e4,
            predict=_metric("normal_force_per_contact_mean_N"),
        ),
        Response(
            "mass_loss_mg",
            "sliding",
            "mg",
            "plate mass loss scaled to the wear test duration",
            0.0,
            1e9,
            allow_zero=True,
            predict=two_body_mass_loss_mg,
        ),
    )
}
