"""Derringer-Suich desirability (bionic.rsm.desirability): the published ramps, weights,
the weighted geometric mean and the refusals; the multi-response optimum uses the same numbers."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from bionic import doe, rsm
from bionic.errors import DesignError
from bionic.rsm.desirability import _desirability


@pytest.mark.parametrize(("y", "expected"), [(-1.0, 0.0), (0.0, 0.0), (0.5, 0.25), (1.5, 0.75), (2.0, 1.0), (9.0, 1.0)])
def test_maximise_is_a_linear_ramp_between_the_limits(y: float, expected: float) -> None:
    assert rsm.desirability(y, "max", 0.0, 2.0) == pytest.approx(expected, abs=1e-15)


@pytest.mark.parametrize(("y", "expected"), [(-1.0, 1.0), (0.5, 0.75), (1.5, 0.25), (2.0, 0.0), (3.0, 0.0)])
def test_minimise_is_the_mirrored_ramp(y: float, expected: float) -> None:
    assert rsm.desirability(y, "min", 0.0, 2.0) == pytest.approx(expected, abs=1e-15)


def test_weight_bends_the_ramp_as_derringer_suich_define_it() -> None:
    # d = ((y - L) / (U - L))^s: s = 2 demands values near the goal, s = 0.5 accepts values far from it
    assert rsm.desirability(1.0, "max", 0.0, 4.0, weight=2.0) == pytest.approx(0.0625, rel=1e-12)
    assert rsm.desirability(1.0, "max", 0.0, 4.0, weight=0.5) == pytest.approx(0.5, rel=1e-12)
    assert rsm.desirability(3.0, "min", 0.0, 4.0, weight=3.0) == pytest.approx(0.25**3, rel=1e-12)


def test_target_has_two_ramps_with_their_own_weights() -> None:
    # target 1 in [0, 4]: below ((y - 0) / 1)^s, above ((4 - y) / 3)^t, 0 outside the limits
    d = rsm.desirability(
        np.array([-0.5, 0.5, 1.0, 2.5, 4.0, 5.0]), "target", 0.0, 4.0, target=1.0, weight=2.0, weight_high=0.5
    )
    assert isinstance(d, np.ndarray) and d.shape == (6,)
    np.testing.assert_allclose(d, [0.0, 0.25, 1.0, math.sqrt(0.5), 0.0, 0.0], atol=1e-15)


def test_target_on_a_limit_is_a_step_on_that_side() -> None:
    assert rsm.desirability(0.0, "target", 0.0, 2.0, target=0.0) == 1.0
    assert rsm.desirability(-0.1, "target", 0.0, 2.0, target=0.0) == 0.0
    assert rsm.desirability(1.5, "target", 0.0, 2.0, target=0.0) == pytest.approx(0.25)
    assert rsm.desirability(2.1, "target", 0.0, 2.0, target=2.0) == 0.0


def test_a_float_gives_a_float_and_the_old_positional_form_agrees() -> None:
    value = rsm.desirability(0.5, "max", 0.0, 2.0)
    assert type(value) is float
    for y in np.linspace(-1.0, 3.0, 17):
        for kind, target in (("min", None), ("max", None), ("target", 0.5), ("target", 2.0)):
            expected = rsm.desirability(float(y), kind, 0.0, 2.0, target=target)
            assert _desirability(float(y), kind, target, 0.0, 2.0) == expected


def test_overall_desirability_is_the_weighted_geometric_mean() -> None:
    assert rsm.overall_desirability([0.25, 1.0]) == pytest.approx(0.5, rel=1e-12)
    assert rsm.overall_desirability([0.5, 1.0], importance=[2, 1]) == pytest.approx(0.25 ** (1 / 3), rel=1e-12)
    assert rsm.overall_desirability([0.9, 0.0, 1.0]) == 0.0  # one unacceptable response sinks the compromise


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"goal": "max", "low": 2.0, "high": 2.0}, "low must be below high"),
        ({"goal": "max", "low": 0.0, "high": 1.0, "weight": 0.0}, "must be above 0"),
        ({"goal": "maximise", "low": 0.0, "high": 1.0}, "allowed are min, max, target"),
        ({"goal": "target", "low": 0.0, "high": 1.0}, "needs a target value"),
    ],
)
def test_bad_desirability_input_is_refused_with_the_field(kwargs: dict, words: str) -> None:
    with pytest.raises(DesignError, match=words):
        rsm.desirability(0.5, **kwargs)


def test_overall_desirability_refuses_mismatched_importances() -> None:
    with pytest.raises(DesignError, match="importances"):
        rsm.overall_desirability([0.5, 0.5], importance=[1])


@pytest.mark.slow
def test_multi_response_optimum_reports_the_desirabilities_it_maximised() -> None:
    coded = doe.central_composite(2, "face", 3)
    x1, x2 = coded[:, 0], coded[:, 1]
    rng = np.random.default_rng(3)
    data = pd.DataFrame(
        {
            "A": x1,
            "B": x2,
            "y1": (x1 - 0.5) ** 2 + x2**2 + rng.normal(0, 0.01, len(x1)),
            "y2": 3 + x1 + 0.5 * x2 + rng.normal(0, 0.01, len(x1)),
        }
    )
    surfaces = [rsm.fit_response_surface(data, ["A", "B"], r, "quadratic") for r in ("y1", "y2")]
    best = rsm.optimize_desirability(surfaces, ["min", "max"])
    ds = [best.responses[r]["desirability"] for r in ("y1", "y2")]
    assert best.desirability == pytest.approx(rsm.overall_desirability(ds), rel=1e-12)
    for s, goal in zip(surfaces, ("min", "max")):
        predicted = best.responses[s.response]["predicted"]
        assert best.responses[s.response]["desirability"] == pytest.approx(
            rsm.desirability(predicted, goal, float(s.y.min()), float(s.y.max())), rel=1e-12
        )
    # the compromise is strictly better than either single-response optimum
    for s in surfaces:
        single = s.optimize("min" if s.response == "y1" else "max").x
        d_single = rsm.overall_desirability(
            [
                rsm.desirability(float(t.predict(single)[0]), g, float(t.y.min()), float(t.y.max()))
                for t, g in zip(surfaces, ("min", "max"))
            ]
        )
        assert best.desirability > d_single
