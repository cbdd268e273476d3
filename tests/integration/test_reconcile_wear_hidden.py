"""Hidden-effect tests of the wear mechanisms through `bionic reconcile` (the CLI, real engine).

Per mechanism the "measured" CSV is made here by the simulator with the mechanism switched on at
another discretisation and placement seed than the model the reconcile uses (truth: 0.7 mm
slices, seed 7, K = 3e-4; model: the study's 0.5 mm slices, seed 0, K = 1e-5), at four design
points (smooth and three bumped plates differing in D and S), plus 3 % seeded Gaussian noise
(u = 3 % given).  The reconcile is told nothing about the truth: it must name the mechanism and
recover its parameter; the null truth (Archard, same other discretisation and noise) must not be
named.  (With a 6-strand truth instead, track engagement is not recovered: its bump-track
statistics move with the cross-section; docs/wear-mechanisms.md has both tables.)

Cost: the truth runs (4 sliding + 4 sliding_grit) serve every case (the contact-data mechanisms
and the null are post-processing of the same runs); the model's runs (4 sliding + 4 sliding_grit)
are shared by all reconciles through one workspace; the re-simulation of a post-processing effect
reuses them (its parameter and the calibrated K only change how a run is read).  A short stalk
(12 mm) and one stroke of 4 mm (a 3 mm steady window) keep it to 16 engine runs (80 CPU-s; 102 on 20 mm).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bionic.app import main
from bionic.commands.envelope import flatten
from bionic.engine.executors import LocalExecutor
from bionic.metrics.mechanisms.laws import pressure_power_run_in as run_in
from bionic.metrics.mechanisms.laws.pressure_power import paper_calibrated_K
from bionic.reconcile.measured import parse_measured
from bionic.reconcile.plan_models import run_contacts
from bionic.reconcile.problem import BIC_MARGIN
from bionic.reconcile.setup import set_up
from bionic.reconcile.synthetic import Synthetic, synthetic_measurements
from bionic.session import Session
from bionic.study import load_study

pytestmark = pytest.mark.engine

SHORT = ["sliding.stalk_length_mm=12", "sliding.strokes=1"]
#: the truth's discretisation and scale: not the model's
TRUTH_K = 3e-4
TRUTH = [*SHORT, "sliding.slice_spacing_mm=0.7", f"wear.archard_K={TRUTH_K:g}"]
TRUTH_SEED = 7
NOISE = 0.03
CONDITIONS = [
    {"plate_kind": "smooth"},
    {"plate_kind": "bumped", "bump_diameter_mm": 2.975, "bump_spacing_mm": 1.0},
    {"plate_kind": "bumped", "bump_diameter_mm": 2.0, "bump_spacing_mm": 3.0},
    {"plate_kind": "bumped", "bump_diameter_mm": 4.0, "bump_spacing_mm": 2.0},
]
EFFECTS = "wear_pressure_power,wear_track_engagement,wear_run_in,wear_third_body_grit"
#: the hidden mechanisms: effect name, true parameter (the effect's own unit: m, lambda in mm, K_3/K)
CASES = {
    "pressure_power": ("wear_pressure_power", 0.6),
    "track_engagement": ("wear_track_engagement", 1.0),
    "third_body_grit": ("wear_third_body_grit", 6.0),
}
#: recovery tolerance: |theta - truth| < max(3 se, REL_TOL x truth).  15 % for the contact-data
#: mechanisms, whose parameters move by <= 5 % between 0.5 and 0.25 mm slices (docs/wear-mechanisms.md,
#: discretisation table: m 0.586 / 0.575, lambda 1.04 / 1.05 mm at 3 strands / 0.25 mm slices); 25 % for
#: grit, whose parameter is known to move by 19 % between those two (K_3/K for -64 %: 6.37 at 3 strands,
#: 5.37 at 0.25 mm slices: the smooth plate's grain transit work grows with finer slices), so the model's
#: K_3/K comes out above a finer-slice truth.  The truth is coarser than the model, at 0.7 mm: its runs cost
#: 0.2x those at 0.35 mm (8 runs: 35 s against 175 s of engine wall on 2 cores); measured there on 12 mm
#: stalks (2026-12-21): m 0.608 +- 0.008 (truth 0.6), lambda 1.00 +- 0.03 mm (1.0), K_3/K 6.35 +- 0.11
#: (6.0: +6 %); at 0.35 mm on 20 mm stalks they were 0.601, 1.00 mm and 6.76 (+13 %)
REL_TOL = {"pressure_power": 0.15, "track_engagement": 0.15, "third_body_grit": 0.25}


@pytest.fixture(scope="module")
def workspace(shared_runs: Path) -> Path:
    """The session's shared run workspace for the truth runs and every reconcile (runs cached
    between the tests and the xdist workers; `BIONIC_TEST_RUNS=DIR` keeps them between sessions)."""
    return shared_runs


@pytest.fixture(scope="module")
def truth_session(engine, workspace: Path) -> Session:
    return Session(
        load_study(None, profile="quick", overrides=TRUTH),
        workspace,
        engine,
        LocalExecutor(engine, workers=2, progress=False),
        progress=False,
    )


def _measured(
    truth_session: Session, folder: Path, name: str, effect: str | None, theta: float | None, rng_seed: int
) -> tuple[Path, str]:
    frame, clean = synthetic_measurements(
        truth_session,
        Synthetic(
            "sliding",
            "mass_loss_mg",
            CONDITIONS,
            effect,
            theta,
            noise_rel=NOISE,
            rng_seed=rng_seed,
            sim_seed=TRUTH_SEED,
        ),
    )
    frame["id"] = ["smooth", "D2.975_S1", "D2_S3", "D4_S2"]
    path = folder / f"{name}.csv"
    frame.to_csv(path, index=False)
    return path, (
        f"truth {effect or 'Archard'} {theta if theta is not None else ''}: clean "
        + ", ".join(f"{i} {v:.4g} mg" for i, v in zip(frame["id"], clean))
        + " (bumped / smooth "
        + ", ".join(f"{v / clean[0]:.3f}" for v in clean[1:])
        + ")"
    )


def _reconcile(capsys: pytest.CaptureFixture[str], workspace: Path, measured: tuple[Path, str], out: Path) -> dict:
    measured, truth_words = measured
    earlier = capsys.readouterr().out  # what the test printed before: kept, not parsed as the JSON
    started = time.time()
    code = main(
        [
            "reconcile",
            "--measured",
            str(measured),
            "--profile",
            "quick",
            *sum((["--set", s] for s in SHORT), []),
            "--effects",
            EFFECTS,
            "--workspace",
            str(workspace),
            "--workers",
            "2",
            "--out",
            str(out),
            "--json",
        ]
    )
    stdout, err = capsys.readouterr()
    assert code == 0, err
    p = flatten(json.loads(stdout))
    g0, g1 = p["gap_before"], p["gap_after"]
    (k,) = p["scales"]
    cands = "; ".join(
        f"{nm} {c['theta']:.4g} ± {c['theta_se']:.2g} (dBIC {c['delta_bic_vs_base']:.3g})"
        for nm, c in p["candidates"].items()
    )
    print(
        f"{earlier}\n[{measured.stem}] {truth_words}\n  verdict {p['verdict']}: {p['words']}\n"
        f"  K = {k['value']:.4g} ± {k['se']:.2g}; before chi2 {g0['chi2']:.3g} (p {g0['p_value']:.2g}); after "
        + (f"chi2 {g1['chi2']:.3g} (p {g1['p_value']:.2g})" if g1 else "-")
        + f"\n  candidates: {cands}\n  separating: {p['separating_conditions']}\n"
        f"  engine runs executed {p['engine_runs']['executed']}, reused {p['engine_runs']['reused_from_cache']}, "
        f"wall {time.time() - started:.1f} s"
    )
    return p


def _recovered(p: dict, effect: str, truth: float) -> tuple[float, float]:
    """The truth mechanism's fitted parameter (adopted, or its candidate fit when tied) and se."""
    adopted = [prm for prm in p["parameters"] if prm["effect"] == effect]
    if adopted:
        return adopted[0]["value"], adopted[0]["se"]
    cand = p["candidates"][effect]
    return cand["theta"], cand["theta_se"]


@pytest.mark.parametrize("case", list(CASES))
def test_hidden_wear_mechanism_is_named(
    case: str, truth_session: Session, workspace: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    effect, truth = CASES[case]
    measured = _measured(
        truth_session, tmp_path, f"hidden_{case}", effect, truth, rng_seed=21 + list(CASES).index(case)
    )
    p = _reconcile(capsys, workspace, measured, tmp_path / "out")
    assert p["significance"]["significant"], "the hidden mechanism must make a significant gap"
    if p["verdict"] == "ambiguous":  # the plates cannot tell the truth from another mechanism
        assert effect in [p["best_candidate"], *p["tied"]], p["words"]
        assert all(p["separating_conditions"].values()), p["separating_conditions"]
    else:
        # the truth is named first; "partly explained" when what is left is the model's own
        # discretisation error (3 strands, seed 0 vs the truth's 6 strands, seed 7: ~5 % on a
        # bumped / smooth ratio, docs/sliding.md), which the stated 3 % u does not contain
        assert p["verdict"] in ("effect", "partly explained"), p["verdict_reasons"]
        assert [prm["effect"] for prm in p["parameters"]][:1] == [effect], p["words"]
        if p["verdict"] == "effect":
            assert p["significance_after"]["significant"] is False
            # the reconciled model's K (the mechanism's own wear coefficient) is the truth's, within
            # max(3 se, 15 %): it is calibrated on the smooth row (3 % noise)
            (k,) = p["scales_reconciled"]
            assert abs(k["value"] - TRUTH_K) < max(3 * k["se"], 0.15 * TRUTH_K), k["words"]
        else:
            assert p["gap_after"]["chi2"] < 0.1 * p["gap_before"]["chi2"], (p["gap_before"], p["gap_after"])
    theta, se = _recovered(p, effect, truth)
    assert math.isfinite(theta) and abs(theta - truth) < max(3 * se, REL_TOL[case] * truth), (theta, se, truth)


def test_null_wear_truth_is_not_named(
    truth_session: Session, workspace: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Archard truth at the other discretisation, seed and K, same noise: no mechanism named."""
    measured = _measured(truth_session, tmp_path, "hidden_null", None, None, rng_seed=20)
    p = _reconcile(capsys, workspace, measured, tmp_path / "out")
    assert p["verdict"] in ("no missing effect", "unexplained"), p["words"]
    assert p["effects"] == [] and p["effect"] is None


#: the hidden run-in: its exponent and its K as a multiple of the K at which the truth's smooth plate
#: wears at the paper's rate (K of the pressure law has the unit Pa^m: 3e-4 is no level at m = 0.3)
RUN_IN_M = 0.3
RUN_IN_LEVEL = 2.0
#: interrupted weighings: the smooth and the paper's plate weighed at 24 h too (the same runs serve:
#: a weighing time changes how a run is read, not the run)
WEIGHINGS = [{**CONDITIONS[0], "test_duration_h": 24.0}, {**CONDITIONS[1], "test_duration_h": 24.0}]
IDS = ["smooth", "D2.975_S1", "D2_S3", "D4_S2"]


def _run_in_measured(
    truth_session: Session, folder: Path, rng_seed: int, conditions: list[dict], ids: list[str]
) -> tuple[Path, str, Callable[[float], float]]:
    """The run-in's truth computed here, not by the code under test's stored curves: its ODE
    (pressure_power_run_in.mass_loss_mg, the caps wearing flat to each row's weighing time) on the
    truth runs' own contact data at K = RUN_IN_LEVEL x the truth smooth plate's paper-rate K, plus
    3 % noise."""
    frame = pd.DataFrame([{"kind": "sliding", "id": i, **c} for i, c in zip(ids, conditions)])
    setup = set_up(
        truth_session, parse_measured(frame.assign(mass_loss_mg=1.0, u_mass_loss_mg=1.0), "synthetic"), seed=TRUTH_SEED
    )
    _, folders = setup.sim.predict(setup.data, setup.point())
    runs = [run_contacts(f) for f in folders]
    K = RUN_IN_LEVEL * paper_calibrated_K(runs[0], RUN_IN_M)
    hours = [float(c.get("test_duration_h", truth_session.study.wear.test_duration_h)) for c in conditions]
    clean = np.array(
        [run_in.mass_loss_mg(replace(r, duration_s=h * 3600.0), RUN_IN_M, K)[0] for r, h in zip(runs, hours)]
    )
    noisy = clean * (1.0 + NOISE * np.random.default_rng(rng_seed).standard_normal(len(clean)))
    frame = frame.assign(mass_loss_mg=noisy, u_mass_loss_mg=NOISE * clean, data_origin="synthetic")
    path = folder / f"hidden_run_in_{len(ids)}rows.csv"
    frame.to_csv(path, index=False)
    words = (
        f"truth run-in m = {RUN_IN_M}, K = {K:.3g}: clean "
        + ", ".join(f"{i} {v:.4g} mg" for i, v in zip(ids, clean))
        + f"; {len(set(folders))} runs for {len(ids)} rows"
    )
    return path, words, lambda m: paper_calibrated_K(runs[0], m)


def _check_run_in(p: dict, paper_K: Callable[[float], float], *, may_tie: bool) -> None:
    """Named with m within max(3 se, 15 %) and the level K sets (K over the paper-rate K at the
    fitted m: K of the pressure law has the unit Pa^m, so K itself moves with m) within 15 %; or,
    where the rows cannot separate it (`may_tie`), tied with the weighing time as the measurement
    that would."""
    assert p["significance"]["significant"], "the hidden run-in must make a significant gap"
    if may_tie and p["verdict"] == "ambiguous":
        assert "wear_run_in" in [p["best_candidate"], *p["tied"]], p["words"]
        assert any("test_duration_h" in v for v in p["separating_conditions"].values()), p["separating_conditions"]
    else:
        assert p["verdict"] in ("effect", "partly explained"), p["verdict_reasons"]
        assert [prm["effect"] for prm in p["parameters"]][:1] == ["wear_run_in"], p["words"]
        (k,) = p["scales_reconciled"]
        theta, _ = _recovered(p, "wear_run_in", RUN_IN_M)
        level = k["value"] / paper_K(theta)
        print(f"  run-in level: K / paper-rate K at m = {theta:.3g}: {level:.3f} (truth {RUN_IN_LEVEL})")
        assert level == pytest.approx(RUN_IN_LEVEL, rel=0.15), (k["words"], level)
        if p["verdict"] == "partly explained":
            assert p["gap_after"]["chi2"] < 0.1 * p["gap_before"]["chi2"], (p["gap_before"], p["gap_after"])
    theta, se = _recovered(p, "wear_run_in", RUN_IN_M)
    assert math.isfinite(theta) and abs(theta - RUN_IN_M) < max(3 * se, 0.15 * RUN_IN_M), (theta, se)


def test_hidden_run_in_is_named_with_K_calibrated_where_it_is_linear(
    truth_session: Session, workspace: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The caps wearing flat, hidden in the data: the bumped plates' loss is not proportional to K,
    so reconcile fits K on the smooth rows and predicts the bumped rows at it (the level curves every
    run stores).  On the four plates at 240 h it must name the run-in or tie it (with the weighing
    time as the measurement that separates: its bumped / smooth ratio moves with it, the other laws'
    do not); with the smooth and the paper's plate weighed at 24 h too (no new run) it must name it,
    the initial-cap law losing by more than the BIC margin.  Measured (2026-12-21, truth at 0.7 mm slices,
    12 mm stalks), 4 rows: tied, run-in m 0.377 +- 0.029 (truth 0.3) against grit and the initial-cap
    law within delta BIC 0.9; 6 rows (4 runs): named, m 0.300 +- 0.023, level 2.00x (truth 2), chi^2
    290 -> 8.9, the initial-cap law loses by delta BIC 51."""
    path, words, paper_K = _run_in_measured(truth_session, tmp_path, 31, CONDITIONS, IDS)
    p = _reconcile(capsys, workspace, (path, words), tmp_path / "out4")
    _check_run_in(p, paper_K, may_tie=True)
    path, words, paper_K = _run_in_measured(
        truth_session, tmp_path, 32, [*CONDITIONS, *WEIGHINGS], [*IDS, "smooth_24h", "D2.975_S1_24h"]
    )
    p = _reconcile(capsys, workspace, (path, words), tmp_path / "out6")
    _check_run_in(p, paper_K, may_tie=False)
    assert p["engine_runs"]["executed"] == 0  # the 24 h rows read the 240 h rows' runs
    c = p["candidates"]
    assert c["wear_pressure_power"]["delta_bic_vs_base"] - c["wear_run_in"]["delta_bic_vs_base"] > BIC_MARGIN, c
