"""The run-kind hook of reconcile effects without the engine: a fake simulator records the jobs.

The grit effect must run the sliding rows as sliding_grit (one run per condition, not per theta),
be evaluated exactly from those runs, and a post-processing effect must reuse the base runs (its
parameter changes how a run is read, not the run)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from reconcile_fake import FakeSimulator

from bionic.reconcile.candidates import simulate_candidates
from bionic.reconcile.measured import parse_measured
from bionic.reconcile.setup import Setup, set_up
from bionic.reconcile.simulate import Point, row_study
from bionic.study import Study, load_study

STEADY_S = 0.035


def _metrics(kind: str, study: Study) -> dict[str, float]:
    """Invented metrics: plain sliding wears the same everywhere; with grit the smooth stalk rests
    on grains (little two-body wear, transit work) and a bumped plate is as without grit."""
    smooth = study.plate.kind == "smooth"
    volume = 2e-17 * (0.05 if kind == "sliding_grit" and smooth else 1.0)
    to_mg = study.wear.test_duration_h * 3600.0 / STEADY_S * study.materials.steel_density_kg_per_m3 * 1e6
    out = {
        "archard_mass_loss_mg": volume * to_mg,
        "archard_volume_m3": volume,
        "archard_K": study.wear.archard_K,
        "hardness_Pa": study.wear.hardness_Pa,
        "finnie_integral_N_m": 0.0,
        "steady_time_s": STEADY_S,
    }
    for m in [round(0.1 * k, 1) for k in range(11)]:  # the stored pressure_power curve (bumps wear less at m < 1)
        out[f"wear_pressure_power_m{m:g}".replace(".", "p") + "_mass_loss_mg"] = out["archard_mass_loss_mg"] * (
            1.0 if smooth else 0.3 + 0.7 * m
        )
    for lam in (0.0, 0.03, 0.1, 0.3, 0.5, 1.0, 2.0, 3.0, 5.0):
        out[f"wear_track_engagement_l{lam:g}".replace(".", "p") + "_mass_loss_mg"] = out["archard_mass_loss_mg"]
    if kind == "sliding_grit":
        out["grit_transit_work_N_m"] = 1.5e-3 if smooth else 0.0
    return out


@pytest.fixture()
def setting() -> Setup:
    study = load_study(None, profile="quick")
    frame = pd.DataFrame(
        {
            "kind": ["sliding", "sliding"],
            "id": ["smooth", "bumped"],
            "plate_kind": ["smooth", "bumped"],
            "bump_diameter_mm": [np.nan, 2.975],
            "bump_spacing_mm": [np.nan, 1.0],
            "mass_loss_mg": [142.5, 51.3],
            "u_mass_loss_mg": [8.2, 2.95],
        }
    )
    data = parse_measured(frame, "fake")
    session = type("S", (), {"study": study})()
    return set_up(session, data, simulator=FakeSimulator(session, metrics=_metrics))


def test_grit_candidate_runs_once_per_condition_as_sliding_grit(setting) -> None:
    sim = setting.sim
    cands = simulate_candidates(setting, ["wear_third_body_grit", "wear_pressure_power"])
    base_raw, models = cands.base_raw, cands.models
    kinds = [k for k, _ in sim.jobs]
    assert kinds == ["sliding", "sliding", "sliding_grit", "sliding_grit"]  # base, then one grit run per row
    assert models["wear_third_body_grit"].runs == 2 and models["wear_pressure_power"].runs == 0
    grit = models["wear_third_body_grit"].model
    # exact and linear in K_3/K: the smooth row grows by the three-body term, the bumped row does not
    at0, at1, at6 = grit(0.0), grit(1.0), grit(6.0)
    assert at6[1] == pytest.approx(at0[1]) and at6[0] - at0[0] == pytest.approx(6 * (at1[0] - at0[0]), rel=1e-12)
    assert at0[0] < 0.1 * base_raw[0]  # at K_3/K = 0 the grit model is not the base model (grains carry the stalk)


def test_adopted_effects_run_only_their_engine_values(setting) -> None:
    """A second step on a model with pressure_power and grit adopted reuses the step-one runs."""
    from bionic.reconcile.effects import LIBRARY
    from bionic.reconcile.simulate import engine_study, run_kind_of

    sim, data = setting.sim, setting.data
    simulate_candidates(setting, ["wear_third_body_grit"])
    before = len(sim.jobs)
    adopted = [(LIBRARY["wear_third_body_grit"], 6.0), (LIBRARY["wear_pressure_power"], 0.6)]
    study = sim.session.study
    for effect, theta in adopted:
        study = effect.apply(study, theta)
    rows_now = [row_study(study, data.condition_values(i), f"r{i}") for i in range(data.n)]
    eng_now = [
        row_study(engine_study(sim.session.study, adopted), data.condition_values(i), f"r{i}") for i in range(data.n)
    ]
    raw, _ = sim.predict(data, Point(rows_now, eng_now, run_kind_of([e for e, _ in adopted]), "re-simulation"))
    assert len(sim.jobs) == before
    point = setting.point(adopted, "re-simulation")  # the set-up's point of the same model: the same studies
    assert (
        point.rows == rows_now and point.engine_rows == eng_now and point.run_kind("sliding") == "sliding_grit"
    )  # the grit runs of step one: nothing new to run
    assert rows_now[0].wear.mechanisms == ("pressure_power",) and eng_now[0].wear.mechanisms == ()
    assert np.all(np.isfinite(raw))
