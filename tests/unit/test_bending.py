"""Bending metrics (slope, Eq. 2) and the bending run spec, without the engine."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bionic.errors import EngineError, EngineOutputError, StudyError
from bionic.geometry.stalk import build_stalk, second_moment_m4
from bionic.kinds.bending import bending_spec, read_bending_metrics
from bionic.metrics.bending import BendingCurve, bending_metrics, fit_window
from bionic.study import load_study


def synthetic_curve(k: float = 1.1e4, n: int = 400, noise: float = 0.0, ring: float = 0.0) -> BendingCurve:
    """A loading ramp F = k S, with an early decaying ringing and optional noise, then unloading."""
    rng = np.random.default_rng(1)
    s = np.linspace(0.0, 2.0e-4, n)
    t = np.arange(n)
    f = k * s + ring * np.exp(-t / 20.0) * np.sin(t / 3.0) + noise * rng.standard_normal(n)
    s = np.concatenate([s, s[::-1][1:50]])
    f = np.concatenate([f, 0.5 * f[::-1][1:50]])  # unloading branch must not enter the fit
    steps = np.arange(len(s)) * 100.0
    return BendingCurve(steps, f, -f, s, 1.3 * s, 1e-7)


def test_slope_and_eq2_on_an_exact_line():
    curve = synthetic_curve()
    m = bending_metrics(curve, span_m=0.07, second_moment_m4=3.0e-11)
    assert m["stiffness_N_per_m"] == pytest.approx(1.1e4, rel=1e-12)
    assert m["E_eq_Pa"] == pytest.approx(1.1e4 * 0.07**3 / (48 * 3.0e-11), rel=1e-12)
    assert m["stiffness_r2"] == pytest.approx(1.0)
    assert m["crosshead_stiffness_N_per_m"] == pytest.approx(1.1e4 / 1.3, rel=1e-9)
    assert m["E_eq_crosshead_Pa"] == pytest.approx(m["E_eq_Pa"] / 1.3, rel=1e-9)
    assert m["linearity_ratio"] == pytest.approx(1.0, rel=1e-9)


def test_slope_ignores_the_first_contact_ringing_and_noise():
    """Ringing in the first 20 % of the peak force and 0.5 % noise: slope within 0.5 %."""
    curve = synthetic_curve(ring=0.3, noise=0.01)
    m = bending_metrics(curve, span_m=0.07, second_moment_m4=3.0e-11, fit_force_fraction=(0.2, 0.9))
    assert m["stiffness_N_per_m"] == pytest.approx(1.1e4, rel=5e-3)


def test_fit_window_is_the_loading_part_between_the_fractions():
    curve = synthetic_curve()
    window = fit_window(curve.force_N, (0.2, 0.9))
    peak = curve.force_N.max()
    assert window.max() <= int(np.argmax(curve.force_N))
    assert curve.force_N[window].min() >= 0.2 * peak and curve.force_N[window].max() <= 0.9 * peak


def test_bad_curves_are_output_errors():
    flat = BendingCurve(np.arange(50.0), np.zeros(50), np.zeros(50), np.linspace(0, 1e-4, 50), np.zeros(50), 1e-7)
    with pytest.raises(EngineOutputError, match="never touched"):
        bending_metrics(flat, 0.07, 3e-11)
    short = synthetic_curve(n=12)
    with pytest.raises(EngineOutputError, match="samples"):
        bending_metrics(short, 0.07, 3e-11)
    bad = synthetic_curve()
    bad.force_N[5] = np.nan
    with pytest.raises(EngineOutputError, match="finite"):
        bending_metrics(bad, 0.07, 3e-11)


def test_spec_geometry_and_deck():
    study = load_study(None)
    spec = bending_spec(study)
    geometry = json.loads(spec.inputs["geometry.json"])
    assert spec.kind == "bending" and spec.outputs == ("bending.txt",)
    assert geometry["span_m"] == pytest.approx(0.07)
    assert geometry["second_moment_m4"] == pytest.approx(second_moment_m4(study.stalk, "solid"))
    # a slice sits exactly over the left support at seed 0
    xs = [g["x_m"] for name, g in geometry["slice_groups"].items() if name.startswith("left")]
    assert min(abs(x + 0.035) for x in xs) < 1e-12
    model = build_stalk(study.stalk, 0.1)
    assert spec.params["timestep_s"] == pytest.approx(0.5 * model.stable_timestep_s())
    travel = (1 + 0.05) * study.bending.max_deflection_mm * 1e-3
    assert spec.params["steps"] == math.ceil(travel / 0.02 / spec.params["timestep_s"])
    data = spec.inputs["stalk.data"]
    lines = data.splitlines()
    atoms = lines[lines.index("Atoms") + 2 : lines.index("Bonds") - 1]
    rows = np.array([line.split() for line in atoms], dtype=float)
    stalk = rows[rows[:, 7] == 1]
    assert len(stalk) == model.n_atoms
    assert (stalk[:, 4] - stalk[:, 5] / 2).min() == pytest.approx(0.0, abs=1e-15)  # resting on the supports
    supports = rows[rows[:, 7] == 2]
    assert sorted(set(np.round(supports[:, 2], 12))) == [-0.035, 0.035]
    assert (supports[:, 4] + supports[:, 5] / 2).max() == pytest.approx(0.0, abs=1e-15)  # tops at z = 0
    indenter = rows[rows[:, 7] == 3]
    assert (indenter[:, 4] - indenter[:, 5] / 2).min() > (stalk[:, 4] + stalk[:, 5] / 2).max()
    deck = spec.render()
    for needed in (
        "read_data       stalk.data",
        "exclude molecule all",
        "fix             integr stalk nve",
        "move linear 0.0 0.0 -0.02",
        "file bending.txt",
    ):
        assert needed in deck
    assert "nve/sphere" not in deck


def test_seeds_change_only_the_placement():
    study = load_study(None)
    a, b = bending_spec(study, seed=1), bending_spec(study, seed=2)
    assert a.inputs["stalk.data"] != b.inputs["stalk.data"]
    assert a.params["timestep_s"] == b.params["timestep_s"]
    ga, gb = json.loads(a.inputs["geometry.json"]), json.loads(b.inputs["geometry.json"])
    assert ga["springs"] == gb["springs"]


def test_span_longer_than_the_stalk_is_refused():
    with pytest.raises(StudyError, match=r"bending\.span_mm = 120\.0: must be shorter than sample_length_mm"):
        load_study(None, overrides=["bending.span_mm=120"])
    with pytest.raises(StudyError, match=r"bending\.span_mm = 99\.5"):
        bending_spec(load_study(None, overrides=["bending.span_mm=99.5"]))


def test_explicit_timestep_above_the_limit_is_refused():
    with pytest.raises(StudyError, match=r"^engine\.timestep_s = 1e-06: above the stable limit"):
        bending_spec(load_study(None, overrides=["engine.timestep_s=1e-6"]))


def test_metrics_of_an_unfinished_run_are_refused(tmp_path):
    with pytest.raises(EngineError, match="not done"):
        read_bending_metrics(tmp_path)
