"""`bionic sensitivity` without the engine: the se combination with numbers, the Morris sample and
analysis (real SALib) on invented responses whose elementary effects are known, the workflow's
wiring (samples, base, seeds, variants in the right places) on a fake runner, the file round trip,
what the reconcile and the plan carry, and one-line errors on bad settings."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from bionic.app import main
from bionic.engine.runner import RunResult
from bionic.errors import DataError, StudyError
from bionic.files import write_json
from bionic.reconcile.plan_models import EFFECT_MECHANISMS
from bionic.reconcile.uncertainty import (
    Fitted,
    InputRange,
    ParameterSpread,
    Responses,
    SensitivityResult,
    carried,
    combine,
    discretisation_sd,
    find_sensitivity,
    morris_indices,
    morris_sample,
    parameter_spreads,
    read_sensitivity,
    total_se,
)
from bionic.study import load_study
from bionic.workflows import sensitivity as ws
from bionic.workflows.plan import input_variances

INPUTS = [
    InputRange("modulus", "materials.stalk_youngs_modulus_Pa", 1e8, 2e9, log=True),
    InputRange("friction", "materials.stalk_steel_friction", 0.25, 0.45),
    InputRange("load", "sliding.load_N", 0.4, 0.6),
]


def test_total_se_adds_the_spreads_in_quadrature() -> None:
    # 0.023 (the paper's m fit) with inputs 0.03, seed 0.01, discretisation 0.02: sqrt(0.001929)
    assert total_se(0.023, 0.03, 0.01, 0.02) == pytest.approx(0.0439204, rel=1e-6)
    assert total_se(0.3, 0.4, 0.0, 0.0) == pytest.approx(0.5)
    assert total_se(0.1, 0.0, 0.0, 0.0) == pytest.approx(0.1)  # no spread: the fit's se unchanged
    assert math.isinf(total_se(math.inf, 0.1, 0.1, 0.1))
    assert math.isnan(total_se(0.1, math.nan, 0.1, 0.1))


def test_combine_says_not_identifiable_when_the_total_spans_the_prior() -> None:
    spread = ParameterSpread("wear_pressure_power", "m", "-", 0.57, 0.05, 0.01, 0.02, 28, 28)
    ok = combine("wear_pressure_power", "m", "-", 0.57, 0.023, (0.0, 1.0), spread)
    assert ok.se_total == pytest.approx(math.sqrt(0.023**2 + 0.05**2 + 0.01**2 + 0.02**2))
    assert ok.identifiable and "not identifiable" not in ok.words and "se fit only 0.023" in ok.words
    wide = ParameterSpread("wear_track_engagement", "lambda", "mm", 1.0, 6.0, 0.1, 0.1, 20, 28)
    lam = combine("wear_track_engagement", "lambda", "mm", 1.0, 0.04, (0.0, 5.0), wide)
    assert not lam.identifiable and "not identifiable" in lam.words


def test_input_range_log_scale() -> None:
    modulus = INPUTS[0]
    assert modulus.value(0.0) == pytest.approx(1e8)
    assert modulus.value(1.0) == pytest.approx(2e9)
    assert modulus.value(0.5) == pytest.approx(math.sqrt(1e8 * 2e9))
    assert INPUTS[1].value(0.5) == pytest.approx(0.35)


def test_morris_sample_moves_one_input_per_step() -> None:
    unit, values = morris_sample(INPUTS, trajectories=5, levels=4, seed=3)
    k = len(INPUTS)
    assert unit.shape == (5 * (k + 1), k) and len(values) == len(unit)
    for t in range(5):
        steps = np.diff(unit[t * (k + 1) : (t + 1) * (k + 1)], axis=0)
        moved = np.count_nonzero(np.abs(steps) > 1e-12, axis=1)
        assert np.all(moved == 1)  # one input per step
        assert np.allclose(np.abs(steps[np.abs(steps) > 1e-12]), 4 / (2 * 3))  # delta = p / (2 (p - 1))
    for row, v in zip(unit, values):
        assert v["materials.stalk_youngs_modulus_Pa"] == pytest.approx(INPUTS[0].value(row[0]))
        assert 0.25 <= v["materials.stalk_steel_friction"] <= 0.45


def _invented(u: np.ndarray) -> Responses:
    """Responses with known effects per unit of each input's range: m = 0.57 + 0.07 u_modulus (linear:
    mu* = 0.07), the Archard ratio depends on friction only (mu* 0.1), the force on load (mu* 0.2)."""
    return Responses(
        normal_force_per_patch_N=0.1 + 0.2 * u[2],
        archard_ratio=1.0 + 0.1 * u[1],
        pressure_exponent=0.57 + 0.07 * u[0],
        engagement_length_mm=1.0 + 0.5 * u[0] - 0.3 * u[2],
    )


def test_morris_indices_recover_known_elementary_effects() -> None:
    unit, _ = morris_sample(INPUTS, trajectories=6, levels=4, seed=1)
    found = morris_indices(INPUTS, unit, [_invented(u) for u in unit], levels=4, seed=1)
    mu_star = {(i.response, i.input): i.mu_star for i in found}
    assert len(found) == len(INPUTS) * len(Responses.names())
    assert mu_star[("pressure_exponent", "modulus")] == pytest.approx(0.07)
    assert mu_star[("pressure_exponent", "friction")] == pytest.approx(0.0, abs=1e-12)
    assert mu_star[("archard_ratio", "friction")] == pytest.approx(0.1)
    assert mu_star[("normal_force_per_patch_N", "load")] == pytest.approx(0.2)
    assert mu_star[("engagement_length_mm", "load")] == pytest.approx(0.3)
    sigma = {(i.response, i.input): i.sigma for i in found}
    assert sigma[("pressure_exponent", "modulus")] == pytest.approx(0.0, abs=1e-12)  # linear: no interaction


def test_a_response_with_an_undefined_sample_gets_no_index() -> None:
    unit, _ = morris_sample(INPUTS, trajectories=3, levels=4, seed=0)
    outs = [_invented(u) for u in unit]
    outs[2] = Responses(0.1, 1.0, math.nan, 1.0)
    found = morris_indices(INPUTS, unit, outs, levels=4, seed=0)
    assert all(math.isnan(i.mu_star) for i in found if i.response == "pressure_exponent")
    assert all(math.isfinite(i.mu_star) for i in found if i.response == "archard_ratio")


def test_parameter_spreads() -> None:
    outs = [Responses(0.1, 1.0, m, lam) for m, lam in ((0.55, 1.0), (0.60, math.nan), (0.65, 2.0))]
    base = Responses(0.1, 1.0, 0.57, 1.2)
    seeds = [Responses(0.1, 1.0, 0.59, 1.0), Responses(0.1, 1.0, 0.58, 1.1)]
    variant = Responses(0.1, 1.0, 0.56, 1.5)
    m, lam = parameter_spreads(outs, base, seeds, [variant])
    assert (m.effect, lam.effect) == ("wear_pressure_power", "wear_track_engagement")
    assert m.sd_inputs == pytest.approx(0.05)
    assert m.sd_seed == pytest.approx(0.01)  # 0.57, 0.59, 0.58
    assert m.sd_disc == pytest.approx(0.01)
    assert lam.sd_inputs == pytest.approx(np.std([1.0, 2.0], ddof=1))  # the undefined sample is left out
    assert (lam.defined_samples, lam.samples) == (2, 3)
    assert lam.sd_disc == pytest.approx(0.3)


def test_two_discretisation_variants_combine_as_the_rms_of_their_differences_from_the_base() -> None:
    # K_3/K: base 6.31, the 0.25 mm variant 5.60 (-0.71), a 0.35 mm variant 5.91 (-0.40):
    # sqrt((0.71^2 + 0.40^2) / 2) = 0.5762; about the base, not the set's mean (sd of the three
    # values 0.355 would halve it although both variants move the same way)
    assert discretisation_sd(6.31, [5.60, 5.91]) == pytest.approx(math.sqrt((0.71**2 + 0.40**2) / 2), rel=1e-9)
    assert discretisation_sd(6.31, [5.60, 5.91]) == pytest.approx(0.57624, rel=1e-4)
    assert discretisation_sd(6.31, [5.60]) == pytest.approx(0.71)  # one variant: |v - base| as before
    assert discretisation_sd(6.31, [5.60, math.nan]) == pytest.approx(0.71)  # nan variant left out
    assert math.isnan(discretisation_sd(6.31, [math.nan])) and math.isnan(discretisation_sd(math.nan, [5.6]))
    # in parameter_spreads: m moves +0.02 and -0.01 at the two variants, lambda +0.3 and +0.4
    base = Responses(0.1, 1.0, 0.57, 1.2)
    variants = [Responses(0.1, 1.0, 0.59, 1.5), Responses(0.1, 1.0, 0.56, 1.6)]
    outs = [Responses(0.1, 1.0, 0.55, 1.0), Responses(0.1, 1.0, 0.60, 2.0)]
    m, lam = parameter_spreads(outs, base, [Responses(0.1, 1.0, 0.59, 1.0)], variants)
    assert m.sd_disc == pytest.approx(0.015811, rel=1e-4)  # sqrt((0.02^2 + 0.01^2) / 2)
    assert m.disc_differences == pytest.approx((0.02, -0.01))
    assert lam.sd_disc == pytest.approx(math.sqrt((0.3**2 + 0.4**2) / 2))
    assert lam.disc_differences == pytest.approx((0.3, 0.4))
    # the total carries it: sd inputs 0.035355 (0.55, 0.60), seed 0.014142 (0.57, 0.59)
    assert m.sd_total == pytest.approx(math.sqrt(0.035355**2 + 0.014142**2 + 0.015811**2), rel=1e-4)


@dataclass
class _Batch:
    folders: int
    executed: int
    reused: int


@dataclass
class _FakeRunner:
    """Records the jobs; a 'folder' is the job's index, its study kept for the fake responses."""

    studies: dict[Path, tuple[object, int]] = field(default_factory=dict)
    batches: list[_Batch] = field(default_factory=list)

    def run(self, kind: object, jobs: list[tuple[object, int]], *, label: str = "") -> list[RunResult]:
        out = []
        for i, (study, seed) in enumerate(jobs):
            folder = Path(f"/fake/{i}")
            self.studies[folder] = (study, seed)
            out.append(RunResult(folder, {}))
        self.batches.append(_Batch(len(jobs), len(jobs), 0))
        return out

    @property
    def last(self) -> _Batch:
        return self.batches[-1]


@dataclass
class _FakeSession:
    study: object
    runner: _FakeRunner
    study_dir: Path


def test_workflow_wiring_on_invented_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """m depends on the modulus (log-linear), on the seed (+0.01 per seed) and on the slice spacing;
    the workflow must put samples, base, seeds and the variant where they belong."""
    study = load_study(None, profile="quick")
    runner = _FakeRunner()
    session = _FakeSession(study, runner, tmp_path)

    def fake_pair(smooth: Path, bumped: Path, metrics: dict[str, float]) -> Responses:
        s_smooth, seed = runner.studies[smooth]
        s_bumped, seed_b = runner.studies[bumped]
        assert s_smooth.plate.kind == "smooth" and s_bumped.plate.kind == "bumped" and seed == seed_b
        assert s_bumped.plate.bump_diameter_mm == 2.975 and s_bumped.plate.bump_spacing_mm == 1.0
        assert s_bumped.sliding.stalk_length_mm == 20 and s_bumped.sliding.strokes == 1
        u = math.log(s_bumped.materials.stalk_youngs_modulus_Pa / 1e8) / math.log(20)
        disc = {0.25: 0.02, 0.35: 0.01}.get(float(s_bumped.sliding.slice_spacing_mm), 0.0)
        m = 0.57 + 0.07 * u + 0.01 * seed + disc
        return Responses(0.1, 1.0, m, 1.0 + seed)

    monkeypatch.setattr(ws, "pair_responses", fake_pair)
    # the grit pair of every sample: K_3/K 6 at seed 0, +0.5 per seed (read from the study the job ran)
    monkeypatch.setattr(ws, "grit_ratio_for_paper", lambda smooth, bumped, s: 6.0 + 0.5 * grit_seeds.pop(0))
    grit_seeds: list[int] = []
    real_run = runner.run

    def run_and_note_seeds(kind: object, jobs: list[tuple[object, int]], *, label: str = "") -> list[RunResult]:
        if label == "sensitivity grit":
            grit_seeds.extend(seed for _, seed in jobs[::2])
        return real_run(kind, jobs, label=label)

    runner.run = run_and_note_seeds  # type: ignore[method-assign]  # a spy on the fake
    run = ws.run_sensitivity(session)  # type: ignore[arg-type]  # the fake has what the workflow uses
    r = run.result
    sec = study.sensitivity
    n = sec.trajectories * (len(sec.inputs) + 1)
    assert [(v.study_field, v.value) for v in sec.discretisation] == [
        ("sliding.slice_spacing_mm", 0.25),
        ("sliding.slice_spacing_mm", 0.35),
    ]
    variants = len(sec.discretisation)
    assert len(r.outputs) == n and r.runs["jobs"] == 2 * 2 * (n + 1 + len(sec.seed_replicates) + variants)  # x2: grit
    assert r.variant_labels == ["sliding.slice_spacing_mm = 0.25", "sliding.slice_spacing_mm = 0.35"]
    m_index = {i.input: i.mu_star for i in r.indices if i.response == "pressure_exponent"}
    assert m_index["stalk_modulus"] == pytest.approx(0.07)
    assert all(v == pytest.approx(0.0, abs=1e-12) for k, v in m_index.items() if k != "stalk_modulus")
    m = r.parameter("wear_pressure_power")
    assert m is not None and m.base == pytest.approx(0.57)
    assert m.sd_seed == pytest.approx(np.std([0.57, 0.58, 0.59], ddof=1))
    assert m.disc_differences == pytest.approx((0.02, 0.01))
    assert m.sd_disc == pytest.approx(math.sqrt((0.02**2 + 0.01**2) / 2))
    grit = r.parameter("wear_third_body_grit")  # the same jobs again with grit: the seeds' spread only
    assert grit is not None and grit.base == pytest.approx(6.0) and grit.sd_inputs == pytest.approx(0.0)
    assert grit.sd_seed == pytest.approx(np.std([6.0, 6.5, 7.0], ddof=1))
    # the file round trip and what the reconcile / plan carry from it
    assert run.files["json"] == tmp_path / "sensitivity.json" and run.files["csv"].is_file()
    back = read_sensitivity(run.files["json"])
    assert back.parameters == r.parameters and back.indices == r.indices and back.outputs == r.outputs
    assert back.variants == r.variants and back.variant_labels == r.variant_labels
    found = find_sensitivity(tmp_path, None)
    assert found is not None
    fits = [
        Fitted("wear_pressure_power", "m", "", 0.57, 0.023, (0.0, 1.0)),
        Fitted("wear_third_body_grit", "K_3/K", "", 6.0, 0.2, (1.0, 30.0)),
    ]
    out = carried(found, fits)
    assert out is not None and out["not_measured"] == []
    p, g = out["parameters"]  # type: ignore[misc]  # a list of two dicts
    assert p["se_total"] == pytest.approx(total_se(0.023, m.sd_inputs, m.sd_seed, m.sd_disc))
    assert g["se_total"] == pytest.approx(total_se(0.2, grit.sd_inputs, grit.sd_seed, grit.sd_disc))
    # the plan adds the same spreads to each mechanism's parameter variance before it propagates
    # the predictions (its power then counts the unknown inputs)
    variances = input_variances(found)
    assert variances[EFFECT_MECHANISMS["wear_pressure_power"]] == pytest.approx(
        total_se(0.0, m.sd_inputs, m.sd_seed, m.sd_disc) ** 2
    )
    assert variances[EFFECT_MECHANISMS["wear_third_body_grit"]] == pytest.approx(grit.sd_total**2)
    assert input_variances(None) == {}


def test_a_format_1_file_reads_its_one_variant_as_a_list_of_one(tmp_path: Path) -> None:
    """sensitivity.json written before the variants became a list (format 1) still reads."""
    spread = ParameterSpread("wear_third_body_grit", "K_3/K", "-", 6.31, 0.17, 0.19, 0.71, 28, 28)
    payload = _result_with([spread]).payload()
    old = {k: v for k, v in payload.items() if k not in ("variant_labels", "variants")}
    old |= {"format_version": 1, "variant_label": "sliding.slice_spacing_mm = 0.25", "variant": payload["variants"][0]}
    old["parameters"] = [{k: v for k, v in q.items() if k != "disc_differences"} for q in payload["parameters"]]
    write_json(old, tmp_path / "old.json")
    back = read_sensitivity(tmp_path / "old.json")
    assert back.variant_labels == ["sliding.slice_spacing_mm = 0.25"] and len(back.variants) == 1
    (grit,) = back.parameters
    assert grit.sd_disc == pytest.approx(0.71) and grit.disc_differences == ()


def test_a_variant_at_the_base_points_own_value_is_refused_before_any_run(tmp_path: Path) -> None:
    study = load_study(None, profile="quick", overrides=["sensitivity.discretisation.1.value=0.5"])
    runner = _FakeRunner()
    with pytest.raises(DataError, match="sliding.slice_spacing_mm = 0.5 is the base point's own value"):
        ws.run_sensitivity(_FakeSession(study, runner, tmp_path))  # type: ignore[arg-type]  # a fake session
    assert runner.batches == []


def test_no_sensitivity_file_means_nothing_carried_and_a_bad_one_is_one_line(tmp_path: Path) -> None:
    assert find_sensitivity(tmp_path, None) is None
    bad = tmp_path / "bad.json"
    write_json({"format_version": 99}, bad)
    with pytest.raises(Exception, match="not a sensitivity.json"):
        find_sensitivity(tmp_path, bad)
    with pytest.raises(Exception, match="cannot read a sensitivity result"):
        find_sensitivity(tmp_path, tmp_path / "missing.json")


@pytest.mark.parametrize(
    "override, words",
    [
        ("sensitivity.trajectories=1", "sensitivity.trajectories"),
        ("sensitivity.inputs.0.study_field=plate.bump_diameter_mm", "allowed are"),
        ("sensitivity.inputs.1.low=0.9", "must be below high"),
        ("sensitivity.seed_replicates=[0, 1]", "seed_replicates"),
        ("sensitivity.discretisation=[]", "at least one variant"),
        ("sensitivity.discretisation.0.study_field=sliding.load_N", "allowed are"),
    ],
)
def test_bad_settings_are_refused(override: str, words: str) -> None:
    with pytest.raises(StudyError, match=words):
        load_study(None, profile="quick", overrides=[override])


def test_cli_bad_setting_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["sensitivity", "--profile", "quick", "--workspace", str(tmp_path), "--set", "sensitivity.levels=1"])
    assert code == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and "sensitivity.levels" in err[0]


def test_reconcile_md_section_lists_fit_only_and_total() -> None:
    from bionic.reconcile.report import _input_uncertainty_lines

    spread = ParameterSpread("wear_track_engagement", "lambda", "mm", 1.0, 6.0, 0.1, 0.1, 20, 28)
    found = carried(
        (Path("s.json"), _result_with([spread])),
        [
            Fitted("wear_track_engagement", "lambda", "mm", 1.08, 0.12, (0.0, 5.0)),
            Fitted("wear_third_body_grit", "K_3/K", "", 6.4, 0.4, (1.0, 30.0)),
        ],
    )
    text = "\n".join(_input_uncertainty_lines(found))
    assert "| wear_track_engagement | lambda = 1.08 | 0.12 | 6 | 0.1 | 0.1 | 6 (not identifiable) |" in text
    assert "Not in the sensitivity result (se fit only): wear_third_body_grit." in text
    assert _input_uncertainty_lines(None) == []


def _result_with(spreads: list[ParameterSpread]) -> SensitivityResult:
    base = Responses(0.1, 1.0, 0.57, 1.0)
    return SensitivityResult(INPUTS, 2, 4, 0, [], [], base, {}, ["variant"], [base], [], spreads)


def test_reconcile_with_a_missing_input_uncertainty_file_stops_before_any_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    measured = Path(__file__).parents[2] / "examples" / "measured" / "paper_wear_test.csv"
    argv = ["reconcile", "--measured", str(measured), "--profile", "quick", "--workspace", str(tmp_path)]
    assert main([*argv, "--input-uncertainty", str(tmp_path / "missing.json")]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and "cannot read a sensitivity result" in err[0]
    assert not list(tmp_path.glob("*/sliding*"))  # no run folder was prepared


def test_grit_ratio_for_paper_is_the_closed_form_the_reconcile_would_fit() -> None:
    """At the returned K_3/K, the two plates' losses (own + K_3/K x three-body, the reconcile's
    third_body_mass_loss_mg) are in the paper's ratio 51.3 / 142.5; grains that cannot lower the
    bumped plate enough give NaN."""
    from bionic.metrics.mechanisms.registry import PAPER_BUMPED_MG, PAPER_SMOOTH_MG
    from bionic.reconcile.effects import third_body_mass_loss_mg

    study = load_study(None, profile="quick")
    smooth = {"mass_loss_mg": 0.5, "grit_transit_work_N_m": 4e-3, "steady_time_s": 0.02}
    bumped = {"mass_loss_mg": 4.3, "grit_transit_work_N_m": 1e-5, "steady_time_s": 0.02}
    r = ws.grit_ratio_for_paper(smooth, bumped, study)
    at_r = study.with_values({"wear.third_body_K_ratio": r})
    total = {name: m["mass_loss_mg"] + third_body_mass_loss_mg(m, at_r) for name, m in (("s", smooth), ("b", bumped))}
    assert r > 1 and total["b"] / total["s"] == pytest.approx(PAPER_BUMPED_MG / PAPER_SMOOTH_MG, rel=1e-9)
    no_grains_on_smooth = {**smooth, "grit_transit_work_N_m": 0.0}
    assert math.isnan(ws.grit_ratio_for_paper(no_grains_on_smooth, bumped, study))
