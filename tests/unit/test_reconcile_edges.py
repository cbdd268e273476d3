"""The reconcile on rows at every edge of the design region, its words, its folders and grit's
physical floor, without the engine.

A fake simulator invents each run's metrics from its study (a made-up but D- and S-dependent
contact law, the stored response curves a real sliding run carries, grains on the smooth plate for
sliding_grit runs), and `bionic.reconcile.workflow.reconcile` runs end to end on it: set-up, the
candidates' runs, forward selection with re-simulation, verdict, reconcile.json / reconcile.md /
the plot, and the study report's section.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from reconcile_fake import FakeSimulator

from bionic.reconcile import workflow
from bionic.reconcile.effects import LIBRARY
from bionic.reconcile.measured import parse_measured, read_measured
from bionic.reconcile.problem import Verdict
from bionic.reconcile.report import measured_vs_predicted_figure
from bionic.reconcile.setup import set_up
from bionic.reconcile.simulate import Simulator, predict_response, row_study
from bionic.reconcile.words import number, verdict_line
from bionic.study import Study, load_study

STEADY_S = 0.035
#: the design region's edges (study.design defaults: D 2-4 mm, S 1-3 mm)
D_EDGES = (2.0, 4.0)
S_EDGES = (1.0, 3.0)
PAPER_ROWS = {"plate_kind": ["smooth", "bumped"], "bump_diameter_mm": [np.nan, 2.975], "bump_spacing_mm": [np.nan, 1.0]}


def _concentration(study: Study) -> float:
    """How much a bumped plate concentrates the contact pressure (invented: more on small, dense bumps)."""
    plate = study.plate
    if plate.kind == "smooth":
        return 0.0
    return 0.7 * (3.0 / plate.bump_diameter_mm) ** 0.5 / (1.0 + 0.1 * plate.bump_spacing_mm)


def _metrics(kind: str, study: Study) -> dict[str, float]:
    """Invented metrics of a sliding or sliding_grit run: Archard wear (a flattened bump wears a little
    more), the stored pressure_power and track_engagement curves, the grains' transit work."""
    plate = study.plate
    smooth = plate.kind == "smooth"
    volume = 2e-17 * (1.0 if smooth else 1.0 + 0.2 * plate.bump_flattening_mm / plate.bump_diameter_mm)
    if kind == "sliding_grit" and smooth:
        volume *= 0.05  # the grains carry the stalk
    to_mg = study.wear.test_duration_h * 3600.0 / STEADY_S * study.materials.steel_density_kg_per_m3 * 1e6
    archard = volume * to_mg
    c = _concentration(study)
    share = 0.0 if smooth else plate.bump_spacing_mm / (plate.bump_diameter_mm + plate.bump_spacing_mm)
    out = {
        "archard_mass_loss_mg": archard,
        "archard_volume_m3": volume,
        "archard_K": study.wear.archard_K,
        "hardness_Pa": study.wear.hardness_Pa,
        "finnie_integral_N_m": 0.0,
        "steady_time_s": STEADY_S,
    }
    for m in [round(0.1 * k, 1) for k in range(11)]:
        out[f"wear_pressure_power_m{m:g}".replace(".", "p") + "_mass_loss_mg"] = archard * (1.0 - c * (1.0 - m))
    for lam in (0.0, 0.03, 0.1, 0.3, 0.5, 1.0, 2.0, 3.0, 5.0):
        key = f"wear_track_engagement_l{lam:g}".replace(".", "p") + "_mass_loss_mg"
        out[key] = archard * (1.0 - 0.6 * share * (1.0 - math.exp(-lam)))
    if kind == "sliding_grit":
        out["grit_transit_work_N_m"] = 1.5e-3 if smooth else 0.0
    return out


@dataclass
class FakeSession:
    """What reconcile reads of a session: the study and its folder."""

    study: Study
    study_dir: Path


@pytest.fixture()
def fake_engine(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[FakeSimulator]]:
    """Every reconcile in the test runs on a FakeSimulator (the list holds them, newest last)."""
    made: list[FakeSimulator] = []

    def fake_set_up(session: Any, data: Any, *, seed: int = 0, simulator: Simulator | None = None) -> Any:
        sim = FakeSimulator(session, metrics=_metrics)
        made.append(sim)
        return set_up(session, data, seed=seed, simulator=sim)

    monkeypatch.setattr(workflow, "set_up", fake_set_up)
    yield made


@pytest.fixture(scope="module")
def study() -> Study:
    return load_study(None, profile="quick")


def _truth_mg(study: Study, rows: dict[str, list[Any]], m: float | None, k_factor: float = 30.0) -> list[float]:
    """Mass losses the fake model gives with the pressure law at exponent m (None: Archard), at a K
    k_factor times the study's (the measurement calibrates K)."""
    frame = pd.DataFrame({"kind": "sliding", **rows})
    out = []
    for _, row in frame.iterrows():
        cond = {
            k: v for k, v in row.items() if k not in ("kind", "id") and not (isinstance(v, float) and math.isnan(v))
        }
        r = row_study(study, cond)
        truth = LIBRARY["wear_pressure_power"].apply(r, m) if m is not None else r
        out.append(k_factor * predict_response("mass_loss_mg", _metrics("sliding", r), truth, "sliding"))
    return out


def _write(
    path: Path, rows: dict[str, list[Any]], values: list[float], u_rel: float, origin: str | None = None
) -> Path:
    frame = pd.DataFrame({"kind": "sliding", **rows, "mass_loss_mg": values})
    frame["u_mass_loss_mg"] = u_rel * frame["mass_loss_mg"]
    if origin:
        frame["data_origin"] = origin
    path.parent.mkdir(parents=True, exist_ok=True)
    frame.to_csv(path, index=False)
    return path


def _edge_rows() -> dict[str, list[Any]]:
    """The smooth plate and the four corners of the design region (D = 2 mm included)."""
    corners = [(d, s) for d in D_EDGES for s in S_EDGES]
    return {
        "id": ["smooth"] + [f"D{d:g}_S{s:g}" for d, s in corners],
        "plate_kind": ["smooth"] + ["bumped"] * len(corners),
        "bump_diameter_mm": [np.nan] + [d for d, _ in corners],
        "bump_spacing_mm": [np.nan] + [s for _, s in corners],
    }


# ------------------------------------------------------------------------------ 1. the edges
def test_flattening_range_adapts_to_the_smallest_bump(study: Study) -> None:
    """On rows with D = 2 mm the flattening prior of the study's D = 3 mm (f up to 1.2 mm, simulated
    at 0.6 and 1.2 mm) would make an invalid plate (f >= D/2 = 1 mm): the range is 0.4 D of the
    smallest D measured, simulated at 0.2 D and 0.4 D of it, and says so."""
    flattening = LIBRARY["bump_flattening"]
    rows = [row_study(study, {"plate_kind": "bumped", "bump_diameter_mm": d, "bump_spacing_mm": 1.0}) for d in (2, 4)]
    assert flattening.fit_range(study) == pytest.approx((0.0, 1.2))
    got = flattening.on_rows(study, rows)
    assert got.left_out is None
    assert got.bounds == pytest.approx((0.0, 0.8)) and got.grid == pytest.approx((0.4, 0.8))
    assert (
        got.adapted is not None and "0-0.8 mm on these rows" in got.adapted and "smallest bump diameter" in got.adapted
    )
    for row in rows:  # every simulated value is a valid plate of every row
        for f in got.grid:
            assert row.with_values(flattening.engine(f, row)).plate.bump_flattening_mm == f
    on_own = flattening.on_rows(study, [row_study(study, {"plate_kind": "bumped"})])
    assert on_own.adapted is None and on_own.bounds == pytest.approx((0.0, 1.2))  # the study's own plate: unchanged


def test_an_effect_with_no_range_on_the_rows_is_left_out_with_a_line(study: Study) -> None:
    """A hollow wall on a 0.85 mm stalk (of 0.4 mm spheres): its one simulated wall (0.4 mm) is not
    below 0.45 d = 0.38 mm, so no wall can be fitted: left out with the reason, no error."""
    thin = study.with_values({"stalk.sphere_diameter_mm": 0.4})
    rows = [row_study(thin, {"stalk_diameter_mm": 0.85})]
    got = LIBRARY["hollow_section"].on_rows(thin, rows)
    assert got.left_out is not None and "0.45 of the thinnest stalk diameter" in got.left_out
    modulus = LIBRARY["hollow_modulus"].on_rows(thin, rows)  # post-processing: w 0.2-0.38 mm is possible
    assert modulus.left_out is None and modulus.bounds == pytest.approx((0.2, 0.45 * 0.85))


@pytest.mark.slow  # ~10-20 s: the whole library on five rows (a fake engine, the statistics are real)
def test_reconcile_on_every_edge_of_the_design_region(study: Study, tmp_path: Path, fake_engine) -> None:
    """Rows at D = 2 and 4 mm, S = 1 and 3 mm and the smooth plate, made with the pressure law at
    m = 0.45 (3 % u): the whole library is tried, no effect stops the workflow, flattening runs at
    0.4 / 0.8 mm (0.4 D of the 2 mm bumps), and the pressure law is named with m recovered."""
    rows = _edge_rows()
    path = _write(tmp_path / "edges.csv", rows, _truth_mg(study, rows, 0.45), 0.03)
    result = workflow.reconcile(FakeSession(study, tmp_path / "study"), path)
    p = result.payload()
    sim = fake_engine[-1]
    flattened = sorted({s.plate.bump_flattening_mm for _, s in sim.jobs if s.plate.bump_flattening_mm > 0})
    assert flattened == pytest.approx([0.4, 0.8])
    adapted = {a["effect"]: a["reason"] for a in p["adapted_effects"]}
    assert "0-0.8 mm on these rows" in adapted["bump_flattening"]
    assert "wear_third_body_grit" in adapted  # its floor on the runs (test below)
    assert result.verdict == Verdict.EFFECT and p["effects"] == ["wear_pressure_power"], p["words"]
    assert p["parameters"][0]["value"] == pytest.approx(0.45, abs=0.02)
    assert "bump_flattening" in p["candidates"]  # tried on the edge rows, not crashed, not named
    # the fake runs store no run-in level curves: the run-in is left out with one line, not fitted to NaN
    skipped = {s["effect"]: s["reason"] for s in p["skipped_effects"]}
    assert "wear_run_in" not in p["candidates"] and "do not give its prediction" in skipped["wear_run_in"]
    md = (Path(result.files["report"])).read_text()
    assert "range adapted to these rows: bump_flattening" in md


# ------------------------------------------------------------------------------ 2. words
def test_words_write_nan_as_not_defined_and_the_verdict_once() -> None:
    assert number(math.nan) == "not defined" and number(None) == "not defined" and number(0.01234) == "0.0123"
    assert number(math.inf) == "infinite"
    assert verdict_line(Verdict.AMBIGUOUS, "ambiguous: a; tied with b") == "ambiguous: a; tied with b"
    assert verdict_line(Verdict.EFFECT, "hollow cross-section: wall thickness 0.8 ± 0.01 mm") == (
        "effect: hollow cross-section: wall thickness 0.8 ± 0.01 mm"
    )
    assert verdict_line(Verdict.NO_MISSING_EFFECT, "no missing effect: the model agrees") == (
        "no missing effect: the model agrees"
    )


def test_a_leave_one_out_error_is_not_claimed_where_it_means_nothing() -> None:
    """'LOO rms z 5.14e+09': an exactly determined fit has none, an unidentifiable parameter's is said so."""
    from bionic.reconcile.report import _loo

    assert _loo({"exactly_determined": True, "identifiable": True, "loo_rmse_z": math.nan}) == (
        "not defined (exactly determined)"
    )
    assert _loo({"exactly_determined": False, "identifiable": False, "loo_rmse_z": 5.14e9}) == "not identifiable"
    assert _loo({"exactly_determined": False, "identifiable": True, "loo_rmse_z": 1.234}) == "1.23"


def test_a_parameter_the_data_cannot_pin_is_not_identifiable() -> None:
    """'flattening 1 ± 124552677194 mm' (se far beyond its 0-1.2 mm range) and an infinite se read
    'not identifiable'; a se that is not defined says so; an ordinary se keeps its digits."""
    flattening = LIBRARY["bump_flattening"]
    text = flattening.describe(1.0, 124552677194.0, (0.0, 1.2))
    assert "not identifiable" in text and "124552677194" not in text and "0-1.2 mm" in text
    assert "not identifiable" in flattening.describe(1.0, math.inf)
    assert flattening.describe(1.0, math.nan).endswith("(uncertainty not defined)")
    assert (
        flattening.describe(0.5, 0.05, (0.0, 1.2))
        == "wear-driven flattening of the bump tops: flattening 0.50 ± 0.05 mm"
    )
    # a se far below the display unit: significant digits, not "0.000000 ± 0.000000"
    assert LIBRARY["finnie_wear"].describe(0.0, 12.0, (0.0, 1e11)).endswith("Finnie weight 0 ± 1.2e-08 x 1e9")


def test_the_paper_rows_are_exactly_determined_and_read_so(study: Study, tmp_path: Path, fake_engine) -> None:
    """The paper's two rows (smooth, bumped D 2.975 / S 1) with K calibrated: every one-parameter
    fit has as many parameters as rows. reconcile.md says 'exactly determined', has no 'nan', no
    leave-one-out number for those fits and never 'ambiguous: ambiguous'."""
    path = _write(
        tmp_path / "paper_wear_test.csv", {"id": ["smooth", "bumped_optimum"], **PAPER_ROWS}, [142.5, 51.3], 0.0575
    )
    result = workflow.reconcile(FakeSession(study, tmp_path / "study"), path)
    p = result.payload()
    assert result.verdict == Verdict.AMBIGUOUS, p["words"]
    assert {"wear_pressure_power", "wear_third_body_grit"} <= set(p["exactly_determined"])
    assert p["candidates"]["wear_pressure_power"]["exactly_determined"]
    assert math.isnan(p["candidates"]["wear_pressure_power"]["loo_rmse_z"])  # no leave-one-out claim
    assert "exactly determined" in p["words"] and not p["words"].startswith("ambiguous: ambiguous")
    md = Path(result.files["report"]).read_text()
    assert "ambiguous: ambiguous" not in md and "Verdict: ambiguous** — ambiguous" not in md
    assert "**Verdict:** ambiguous: " in md
    assert "nan" not in md.replace("nanoseconds", "")
    assert "not defined (exactly determined)" in md and "Exactly determined: " in md


# ------------------------------------------------------------------------------ 3. folders, report, plot
@pytest.mark.slow  # ~10-20 s: four reconciles and a study report
def test_one_folder_per_measured_file_and_the_report_lists_every_run(study: Study, tmp_path: Path, fake_engine) -> None:
    """Two files (one synthetic) and a third with the same stem elsewhere: three folders, none
    overwritten; a re-run of a file reuses its folder; the study report lists every run with its
    file and marks the synthetic one."""
    from bionic.workflows.report import build_report

    session = FakeSession(study, tmp_path / "study")
    rows = {"id": ["smooth", "bumped_optimum"], **PAPER_ROWS}
    lab = _write(tmp_path / "lab" / "wear.csv", rows, [142.5, 51.3], 0.0575)
    other = _write(tmp_path / "elsewhere" / "wear.csv", rows, [140.0, 60.0], 0.0575)
    synthetic = _write(tmp_path / "lab" / "made.csv", rows, [142.5, 140.0], 0.0575, origin="synthetic")
    assert read_measured(synthetic).synthetic and not read_measured(lab).synthetic
    quick = workflow.ReconcileOptions(effects=["wear_pressure_power"])
    folders = [Path(workflow.reconcile(session, f, quick).files["json"]).parent for f in (lab, other, synthetic)]
    root = session.study_dir / "reconcile"
    assert folders[0] == root / "wear" and folders[2] == root / "made"
    assert folders[1].parent == root and folders[1].name.startswith("wear-") and len(set(folders)) == 3
    assert Path(workflow.reconcile(session, lab, quick).files["json"]).parent == folders[0]  # its own folder again
    for folder, file in zip(folders, (lab, other, synthetic)):
        assert json.loads((folder / "reconcile.json").read_text())["measured"]["file"] == str(file)
    assert "SYNTHETIC" in (folders[2] / "reconcile.md").read_text()

    report = build_report(study, session.study_dir)
    built = next(s for s in report.sections if s.key == "reconcile")
    assert built.status == "done" and len(built.notes) == 3
    notes = {n.split("/ ")[0]: n for n in built.notes}
    assert "(wear.csv)" in notes["reconcile/wear"] and "SYNTHETIC" not in notes["reconcile/wear"]
    assert "(made.csv; SYNTHETIC data, made by a model)" in notes["reconcile/made"]
    assert all(n.count("ambiguous:") <= 1 and "verdict " in n for n in built.notes)
    names = {i.name for i in built.items}
    assert {"reconcile_wear_measured_vs_predicted.png", "reconcile_made.md", "reconcile_made_rows.csv"} <= names
    assert len(report.headline["reconcile_runs"]) == 3


def test_the_plot_names_each_row() -> None:
    """Two rows without a trend variable: the residual panel's ticks are the rows' labels (not
    'observation 0.0-1.0') and every point of the measured-vs-predicted panel is labelled."""
    rows = pd.DataFrame(
        {
            "label": ["smooth", "bumped_optimum"],
            "response": "mass_loss_mg",
            "measured": [142.5, 51.3],
            "u": [8.2, 2.95],
            "base": [142.5, 144.9],
            "after": [142.5, 51.3],
        }
    )
    fig = measured_vs_predicted_figure(rows, "ambiguous: two rows")
    top, bottom = fig.axes[0], fig.axes[1]
    assert [t.get_text() for t in bottom.get_xticklabels()] == ["smooth", "bumped_optimum"]
    assert bottom.get_xlabel() == "measured row"
    assert {t.get_text() for t in top.texts} == {"smooth", "bumped_optimum"}


def test_synthetic_measurements_are_marked(study: Study) -> None:
    frame = pd.DataFrame(
        {"kind": ["sliding"], "mass_loss_mg": [1.0], "u_mass_loss_mg": [0.1], "data_origin": ["synthetic"]}
    )
    data = parse_measured(frame, "made")
    assert data.synthetic and any("synthetic data" in n for n in data.notes)
    with pytest.raises(Exception, match="data_origin = 'lab': allowed values are measured, synthetic"):
        parse_measured(frame.assign(data_origin="lab"), "made")


# ------------------------------------------------------------------------------ 4. grit's floor
def test_grit_cannot_explain_bumps_that_wear_more(study: Study, tmp_path: Path, fake_engine) -> None:
    """Truth: bumps wear 1.8 x the smooth plate (contact fatigue per load cycle, not a library effect).
    Grit can only make the smooth plate wear more than the stalk alone (its floor on the runs), so it
    cannot lower the smooth plate below the bumped one: it is not named, its range starts at the
    floor and the verdict is 'unexplained'.  (With the prior alone, K_3/K >= 1, the fake model reaches
    the ratio 1.8 at K_3/K ~ 1.1: grit abrading less than the contact it replaces.)"""
    rows = {"id": ["smooth", "bumped"], **PAPER_ROWS}
    path = _write(tmp_path / "fatigue.csv", rows, [100.0, 180.0], 0.03)
    result = workflow.reconcile(
        FakeSession(study, tmp_path / "study"), path, workflow.ReconcileOptions(effects=["wear_third_body_grit"])
    )
    p = result.payload()
    assert result.verdict == Verdict.UNEXPLAINED and p["effects"] == [], p["words"]
    grit = p["candidates"]["wear_third_body_grit"]
    lo, hi = grit["fit_range"]
    assert lo > 1.0 and hi == 30.0
    assert grit["at_bound"] and grit["theta"] == pytest.approx(lo, rel=1e-6)
    assert grit["p_value"] > 0.01  # no help at all
    assert any("abrades less than the contact it replaces" in a["reason"] for a in p["adapted_effects"])
