"""Three-point bending of the bonded stalk with the real engine: the physics of the derivation.

All runs of this module are prepared first and executed in one batch (2 at a time); each is a
100 mm stalk of 300 spheres, ~0.1 M steps, 2-4 s of engine time.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bionic.engine.executors import LocalExecutor, raise_for_failures
from bionic.engine.run import prepare_run
from bionic.errors import EngineError
from bionic.geometry.stalk import build_stalk, second_moment_m4
from bionic.kinds.bending import bending_spec, read_bending_metrics, read_curve
from bionic.metrics.bending import fit_window
from bionic.study import load_study

pytestmark = pytest.mark.engine

CASES = {
    "span50": ["bending.span_mm=50"],
    "span70": [],
    "span90": ["bending.span_mm=90"],
    "kn_low": ["stalk.bond.normal_stiffness_N_per_m3=1.5e12"],
    "kn_high": ["stalk.bond.normal_stiffness_N_per_m3=3.0e12"],
    "hollow": ["stalk.section=hollow"],
    "slow": ["bending.indenter_speed_mm_per_s=10"],
    "seed2": ["seed=2"],
    "quick": ["profile=quick"],  # the quick profile's indenter: twice as fast (40 mm/s)
}


@pytest.fixture(scope="module")
def runs(engine, shared_runs) -> dict[str, dict]:
    workspace = shared_runs
    folders = {}
    for name, overrides in CASES.items():
        seed = next((int(o[5:]) for o in overrides if o.startswith("seed=")), 0)
        profile = next((o[8:] for o in overrides if o.startswith("profile=")), None)
        rest = [o for o in overrides if not o.startswith(("seed=", "profile="))]
        study = load_study(None, profile=profile, overrides=rest)
        folders[name] = prepare_run(bending_spec(study, seed=seed), workspace, "physics", engine)
    outcomes = LocalExecutor(engine, workers=2, timeout_s=300, progress=False).run(list(folders.values()))
    raise_for_failures(outcomes)
    return {name: read_bending_metrics(folder) for name, folder in folders.items()}


def test_measured_stiffness_matches_the_derivation(runs):
    """F/S of the simulation vs 1/(L^3/48EI + L/4GA) of the derived truss: within 5 % (measured
    within 0.2 % with a slice over each support; +2..+2.7 % if a support sits between slices)."""
    for name in ("span50", "span70", "span90", "seed2"):
        m = runs[name]
        assert m["stiffness_N_per_m"] == pytest.approx(m["predicted_stiffness_N_per_m"], rel=0.05), name
        assert m["stiffness_r2"] > 0.999, name


def test_modulus_is_independent_of_the_span(runs):
    """E_eq at spans 50, 70, 90 mm agrees within 5 % (measured spread ~0.6 %)."""
    values = [runs[name]["E_eq_Pa"] for name in ("span50", "span70", "span90")]
    assert max(values) / min(values) - 1 < 0.05


def test_modulus_scales_linearly_with_the_normal_stiffness(runs):
    """E_eq / k_n is the same at k_n = 1.5e12, 2.592e12 and 3e12 N/m^3 within 2 %."""
    ratios = [runs[n]["E_eq_Pa"] / runs[n]["normal_stiffness_N_per_m3"] for n in ("kn_low", "span70", "kn_high")]
    assert max(ratios) / min(ratios) - 1 < 0.02
    # and it is the ideal chain's a (2 R_b / d)^4 = 1 mm within 5 %
    assert ratios[1] == pytest.approx(1.0e-3, rel=0.05)


def test_hollow_stalk_is_less_stiff_by_the_second_moment_ratio(runs):
    """Same outer diameter and bond stiffness, hollow annulus: F/S drops by I_hollow / I_solid (5 %)."""
    st = load_study(None).stalk
    expected = second_moment_m4(st, "hollow") / second_moment_m4(st, "solid")
    measured = runs["hollow"]["stiffness_N_per_m"] / runs["span70"]["stiffness_N_per_m"]
    assert measured == pytest.approx(expected, rel=0.05)


def test_result_is_quasi_static(runs):
    """Halving the indenter speed changes E_eq by less than 1 %: 10 vs the standard 20 mm/s, and
    the quick profile's 40 mm/s vs 20 (measured -0.01..+0.2 % over spans 30-70 mm and d 4-6 mm;
    at 80 mm/s the ringing shows: -3.3 %, r^2 0.964 at span 70 mm, d 6 mm)."""
    assert runs["slow"]["E_eq_Pa"] == pytest.approx(runs["span70"]["E_eq_Pa"], rel=0.01)
    assert runs["quick"]["steps"] == pytest.approx(runs["span70"]["steps"] / 2, rel=0.01)
    assert runs["quick"]["E_eq_Pa"] == pytest.approx(runs["span70"]["E_eq_Pa"], rel=0.01)
    assert runs["quick"]["stiffness_r2"] > 0.999


def test_replicates_differ_but_agree(runs):
    """A seed-perturbed placement gives a different but close E_eq (pure error is not zero)."""
    a, b = runs["span70"]["E_eq_Pa"], runs["seed2"]["E_eq_Pa"]
    assert a != b
    assert b == pytest.approx(a, rel=0.03)


def test_metrics_file_and_support_balance(runs):
    """metrics.json holds what compute_metrics returned; and the stalk is in equilibrium while
    it is loaded: force on the indenter + force on the supports + the stalk's weight = 0
    (forces the stalk exerts, z up) within 2 % of the indenter force, averaged over the fitted
    loading window, and within 10 % of the peak force in every sample of it (the stalk's
    inertia and damping are the only other forces)."""
    m = runs["span70"]
    stored = read_bending_metrics(Path(m["folder"]))
    assert stored["E_eq_Pa"] == m["E_eq_Pa"]
    assert stored["E_eq_Pa"] == pytest.approx(
        m["stiffness_N_per_m"] * m["span_m"] ** 3 / (48 * m["second_moment_m4"]), rel=1e-12
    )
    curve = read_curve(Path(m["folder"]))
    study = load_study(None)
    weight = build_stalk(study.stalk, study.bending.sample_length_mm * 1e-3).mass_kg() * 9.81
    window = fit_window(curve.force_N, tuple(study.bending.fit_force_fraction))
    residual = curve.force_N[window] + curve.support_force_N[window] + weight
    assert abs(residual.mean()) < 0.02 * curve.force_N[window].mean()
    assert np.abs(residual).max() < 0.10 * curve.force_N.max()
    # the balance is not trivially zero: the supports carry the indenter force and the weight
    assert curve.support_force_N[window].mean() < -0.5 * curve.force_N[window].mean()


def test_stable_timestep_limit_is_real(engine, tmp_path):
    """The network's exact Verlet limit 2/omega_max is where the engine fails: at 0.95x it runs,
    at 1.1x the bonds break apart ("Bond atoms missing"); the conservative bound used by default
    lies below it."""
    study = load_study(None, overrides=["bending.sample_length_mm=20", "bending.span_mm=15"])
    model = build_stalk(study.stalk, 0.02)
    exact = 2.0 / model.max_frequency_rad_per_s()
    assert model.stable_timestep_s() < exact
    executor = LocalExecutor(engine, workers=1, timeout_s=120, progress=False)
    results = {}
    for factor in (0.95, 1.1):
        spec = bending_spec(study)
        spec.params.update(timestep_s=factor * exact, steps=20000, sample_every=100)
        folder = prepare_run(spec, tmp_path, "limit", engine)
        results[factor] = (folder, executor.run([folder])[0])
    folder, outcome = results[0.95]
    assert outcome.ok, outcome.message
    assert math.isfinite(read_bending_metrics(folder)["E_eq_Pa"])
    folder, outcome = results[1.1]
    assert not outcome.ok and "Bond atoms" in outcome.message
    with pytest.raises(EngineError, match="not done"):
        read_bending_metrics(folder)
