"""The report's "Which plate" section, table and figure from stored outputs (no engine).

The study folder is `wear_study.make_folder`'s: known force and wear responses with their optima
at different corners, analysed by the real `bionic optimize` code and confirmed by fake runs whose
means are the known responses at the optima.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.colors import to_hex
from wear_study import FORCE, SMOOTH, WEAR, archard_of, force_of, make_folder, wear_of

from bionic.report import figures as fg
from bionic.report import plates as pl
from bionic.report.output import FigureOptions
from bionic.report.sections import SECTIONS
from bionic.workflows import optimize as opt_flow
from bionic.workflows.report import build_report

#: one costly module fixture (many CLI processes / a whole study report): not in `make test-fast`
pytestmark = pytest.mark.slow
#: only the section under test, for the tests that read no other (`build_report(sections=...)`:
#: the sections share no state, test_report_sections.py)
PLATES_ONLY = tuple(spec for spec in SECTIONS if spec.key == "plates")
#: the plates section behind the page's first section (the tests read the front page before it)
PAPER_AND_PLATES = tuple(spec for spec in SECTIONS if spec.key in ("paper", "plates"))


@pytest.fixture(scope="module")
def confirmed(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    try:
        folder = make_folder(tmp_path_factory.mktemp("plates"), 2, mp)
    finally:
        mp.undo()
    folder.report = build_report(  # only what the tests read: the response-surface redraws cost ~3 CPU-s
        folder.study,
        folder.dir,
        command_args="--workspace ws",
        options=FigureOptions.parse("png,svg", 120),
        sections=PAPER_AND_PLATES,
    )
    folder.table = pd.read_csv(folder.report.report_dir / "which_plate.csv", keep_default_na=False, na_values=[""])
    return folder


def test_mechanism_of_names_the_mechanism_its_parameter_and_its_discretisation_flag() -> None:
    m = pl.mechanism_of("wear_pressure_power_m0p6_mass_loss_mg")
    assert (m.key, m.parameter, m.flagged) == ("pressure_power", "m = 0.6", False)
    assert "converged" in m.discretisation() and "3.7 %" in m.discretisation()
    t = pl.mechanism_of("wear_track_engagement_l0p3_mass_loss_mg")
    assert (t.key, t.parameter, t.flagged) == ("track_engagement", "lambda = 0.3 mm", True)
    assert t.discretisation().startswith("FLAGGED")
    assert pl.mechanism_of("mass_loss_mg").key == "archard"
    study_m = pl.mechanism_of("wear_pressure_power_run_in_mass_loss_mg", 0.4, 1.0)
    assert study_m.parameter == "m = 0.4 (wear.pressure_exponent)" and study_m.flagged  # 10.9 % > 10 %


def test_the_three_plates_carry_the_stored_optima_and_their_confirmation_runs(confirmed) -> None:
    """Each number of which_plate.csv against where it comes from: the optima of optimum.json, the
    other response predicted by its own fitted surface (1e-9), the confirmation means (= the known
    responses at the optimum: the fake runs' offsets cancel, 1e-9), the change vs smooth."""
    t = confirmed.table.set_index("plate")
    assert list(t.index) == ["smooth", "force-optimal", "wear-optimal"]
    fx, wx = confirmed.force.primary.optimum.x, confirmed.wear.primary.optimum.x
    assert fx == pytest.approx({"D": 2.0, "S": 1.0}, abs=0.05) and wx == pytest.approx({"D": 2.0, "S": 3.0}, abs=0.05)
    assert (t.loc["force-optimal", "D_mm"], t.loc["force-optimal", "S_mm"]) == pytest.approx((fx["D"], fx["S"]))
    assert (t.loc["wear-optimal", "D_mm"], t.loc["wear-optimal", "S_mm"]) == pytest.approx((wx["D"], wx["S"]))
    assert np.isnan(t.loc["smooth", "D_mm"]) and t.loc["smooth", "force_confirmed_N"] == SMOOTH[FORCE]
    assert t.loc["smooth", "wear_confirmed_mg"] == SMOOTH[WEAR]
    for plate, x, own, other in (
        ("force-optimal", fx, confirmed.force, confirmed.wear),
        ("wear-optimal", wx, confirmed.wear, confirmed.force),
    ):
        own_role, other_role = ("force", "wear") if own is confirmed.force else ("wear", "force")
        unit = {"force": "N", "wear": "mg"}
        assert t.loc[plate, f"{own_role}_predicted_{unit[own_role]}"] == pytest.approx(
            own.primary.optimum.predicted, rel=1e-9
        )
        expected = float(other.primary.surface.predict(x)[0])
        assert t.loc[plate, f"{other_role}_predicted_{unit[other_role]}"] == pytest.approx(expected, rel=1e-9)
        for role in ("force", "wear"):
            low, high = (
                t.loc[plate, f"{role}_interval_low_{unit[role]}"],
                t.loc[plate, f"{role}_interval_high_{unit[role]}"],
            )
            assert low < t.loc[plate, f"{role}_predicted_{unit[role]}"] < high
        known = {"force": force_of(x["D"], x["S"]), "wear": wear_of(x["D"], x["S"])}
        for role in ("force", "wear"):
            mean = t.loc[plate, f"{role}_confirmed_{unit[role]}"]
            assert mean == pytest.approx(known[role], rel=1e-9)
            smooth = SMOOTH[FORCE if role == "force" else WEAR]
            assert t.loc[plate, f"{role}_change_confirmed_percent"] == pytest.approx(
                100 * (mean - smooth) / smooth, rel=1e-9
            )
        assert t.loc[plate, "confirmation_runs"] == 2 and t.loc[plate, "on_edge"].startswith("yes")
    # the wear-optimal plate wears less and the force-optimal one carries less force per patch
    assert t.loc["wear-optimal", "wear_confirmed_mg"] < t.loc["force-optimal", "wear_confirmed_mg"]
    assert t.loc["force-optimal", "force_confirmed_N"] < t.loc["wear-optimal", "force_confirmed_N"]
    runs = pd.read_csv(confirmed.report.report_dir / "which_plate_runs.csv")
    assert len(runs) == 2 + 2 * 2 * 2  # smooth: one per response; 2 runs x 2 responses at each optimum


def test_which_plate_figure_shows_the_table(confirmed) -> None:
    """Bars = the confirmation means, diamonds = the predictions, Okabe-Ito colours, labels with units."""
    columns = pl.columns_for(FORCE, WEAR)
    table, runs = confirmed.table, pd.read_csv(confirmed.report.report_dir / "which_plate_runs.csv")
    fig = fg.plates_figure(
        table,
        runs,
        columns=columns,
        labels_by_role={"force": "Force (N)", "wear": "Wear (mg)"},
        factor_columns=["D_mm", "S_mm"],
    )
    axes = fig.axes
    assert len(axes) == 2 and axes[0].get_ylabel() == "Force (N)" and axes[1].get_ylabel() == "Wear (mg)"
    for ax, role in zip(axes, ("force", "wear")):
        heights = [p.get_height() for p in ax.patches]
        assert heights == pytest.approx(list(table[columns[f"{role}_confirmed"]]), rel=1e-12)
        assert [to_hex(p.get_facecolor()) for p in ax.patches] == [c.lower() for c in fg.OKABE_ITO[:3]]
        diamonds = [line for line in ax.get_lines() if line.get_marker() == "D"]
        assert diamonds and list(diamonds[0].get_ydata()) == pytest.approx(
            list(table[columns[f"{role}_predicted"]].dropna()), rel=1e-12
        )
    ticks = [t.get_text() for t in axes[0].get_xticklabels()]
    assert ticks[0] == "smooth" and ticks[2].startswith("wear-optimal\nD 2") and "S 3" in ticks[2]


def test_the_section_front_page_and_json_name_the_mechanism_and_the_caveat(confirmed) -> None:
    r = confirmed.report
    section = next(s for s in r.sections if s.key == "plates")
    assert section.status == "done" and not section.problems
    notes = " ".join(section.notes)
    # the default wear response: track engagement at lambda = 1 mm, flagged over the discretisation
    assert "abrasive engagement growing with the track length, lambda = 1 mm" in notes and "FLAGGED" in notes
    ratio = archard_of(2, 3) / SMOOTH["mass_loss_mg"]
    assert f"its bumped/smooth ratio is {ratio:.3g} at the wear-optimal plate" in notes
    # the synthetic wear falls by 4 mg per mm of S: the two optima differ far beyond the interval
    t = confirmed.table.set_index("plate")
    diff = t.loc["force-optimal", "wear_confirmed_mg"] - t.loc["wear-optimal", "wear_confirmed_mg"]
    assert f"the force-optimal plate wears {diff:.3g} mg more" in notes and "separates them" in notes
    assert r.headline["wear_optima_separated"] is True
    assert "is not an effect of" not in notes  # both factors move both synthetic responses
    assert r.headline["archard_ratio_at_wear_optimum"] == pytest.approx(ratio, rel=1e-9)
    assert r.headline["wear_response"] == WEAR and r.headline["wear_optimum_on_edge"] is True
    files = r.payload()["files"]
    for name in (
        "which_plate.png",
        "which_plate.svg",
        "which_plate.csv",
        "which_plate_summary.csv",
        "which_plate_runs.csv",
        "wear_confirmation.csv",
        "wear_fit_report.txt",
    ):
        assert name in files and Path(files[name]).is_file(), name
    page = r.html.read_text()
    assert 'id="plates"' in page and "Which plate" in page
    front = page[: page.index('id="paper"')]
    assert "Which plate" in front and "wear-optimal at D 2, S 3 mm" in front
    caveat = (
        f"gives no such drop: its bumped/smooth ratio is {ratio:.3g} at the wear-optimal plate's confirmation runs, "
        "so the wear-optimal plate is a prediction of the abrasive engagement growing with the track length"
    )
    assert html.escape(caveat) in front and caveat in notes  # one sentence, built once: front page and section
    assert "Wear response, predicted [95 % PI] (mg)" in page  # the table's human labels
    summary = pd.read_csv(r.report_dir / "which_plate_summary.csv", keep_default_na=False).set_index("plate")
    t = confirmed.table.set_index("plate")
    low, high = t.loc["wear-optimal", "wear_interval_low_mg"], t.loc["wear-optimal", "wear_interval_high_mg"]
    assert summary.loc["wear-optimal", "wear_predicted_interval_mg"].endswith(f"[{low:.4g}, {high:.4g}]")
    assert summary.loc["smooth", "wear_predicted_interval_mg"] == "" and summary.loc["smooth", "on_edge"] == ""


def test_separation_says_when_the_wear_does_not_tell_the_plates_apart() -> None:
    """Measured in the quick study: 45.76 vs 46.13 mg at the two optima, interval +/- 1.17 mg."""
    cols = pl.columns_for(FORCE, WEAR)
    table = pd.DataFrame(
        {
            "plate": ["smooth", "force-optimal", "wear-optimal"],
            cols["wear_confirmed"]: [131.7, 45.76, 46.13],
            cols["wear_low"]: [np.nan, 45.29, 44.97],
            cols["wear_high"]: [np.nan, 47.62, 47.31],
            cols["wear_predicted"]: [np.nan, 46.46, 46.14],
        }
    )
    sep = pl.wear_separation(table, FORCE, WEAR)
    assert sep.difference == pytest.approx(-0.37) and sep.half_width == pytest.approx(1.17)
    assert not sep.separated and sep.basis == "confirmation runs"
    text = pl.separation_text(sep, "mg")
    assert text.startswith("the force-optimal plate wears 0.37 mg less")
    assert text.endswith("within it, so the wear response does not tell the two plates apart")
    no_runs = table.assign(**{cols["wear_confirmed"]: [131.7, np.nan, np.nan]})
    assert pl.wear_separation(no_runs, FORCE, WEAR).basis == "predictions"


def test_a_confirmation_mean_outside_the_prediction_interval_is_named(confirmed) -> None:
    """Measured in the quick study: force per patch at the wear optimum 0.1295 N, interval
    [0.1159, 0.125]. In the synthetic study the wear surface (fitted to noisy points) misses the
    true wear at the force optimum (the runs' mean is the truth there, 45 mg)."""
    flagged = pl.outside_interval(confirmed.table, FORCE, WEAR)
    assert [(p, r) for p, r, *_ in flagged] == [("force-optimal", "wear")]
    assert flagged[0][2] == pytest.approx(wear_of(2.0, 1.0), rel=1e-9)
    section = next(s for s in confirmed.report.sections if s.key == "plates")
    assert any(n.startswith("force-optimal: the confirmation runs' mean of Mass loss") for n in section.notes)
    cols = pl.columns_for(FORCE, WEAR)
    table = confirmed.table.copy()
    row = table.index[table["plate"] == "wear-optimal"][0]
    table.loc[row, [cols["force_confirmed"], cols["force_low"], cols["force_high"]]] = [0.1295, 0.1159, 0.125]
    assert pl.outside_interval(table, FORCE, WEAR)[1:] == [("wear-optimal", "force", 0.1295, 0.1159, 0.125)]


def test_idle_factors_are_those_no_significant_term_involves() -> None:
    """The quick study's wear model: A p = 1e-8, B p = 0.40 -> S is idle; a factor that enters a
    significant interaction is not."""
    anova = pd.DataFrame(
        {
            "source": ["Model", "A", "B", "Residual", "Lack of Fit", "Pure Error", "Cor Total"],
            "p": [4e-8, 1e-8, 0.3990, np.nan, 0.18, np.nan, np.nan],
        }
    )
    assert pl.idle_factors(anova, {"A": "D", "B": "S"}) == {"S": pytest.approx(0.399)}
    with_ab = pd.concat([anova, pd.DataFrame({"source": ["AB"], "p": [0.01]})], ignore_index=True)
    assert pl.idle_factors(with_ab, {"A": "D", "B": "S"}) == {}
    assert pl.idle_factors(None, {"A": "D"}) == {}


def test_wear_response_none_switches_the_section_off(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    folder = make_folder(tmp_path, 0, None, "design.wear_response=none")
    assert folder.wear is None and not (folder.dir / opt_flow.RESPONSES_DIR).exists()
    result = build_report(folder.study, folder.dir, sections=PLATES_ONLY)
    section = next(s for s in result.sections if s.key == "plates")
    assert section.status == "missing" and "design.wear_response is none" in section.todo[0]


def test_without_the_wear_optimum_the_section_names_the_command(tmp_path: Path) -> None:
    folder = make_folder(tmp_path, 0, None)
    for path in (folder.dir / opt_flow.RESPONSES_DIR).rglob("*"):
        if path.is_file():
            path.unlink()
    result = build_report(folder.study, folder.dir, command_args="--workspace ws", sections=PLATES_ONLY)
    section = next(s for s in result.sections if s.key == "plates")
    assert section.status == "partial"
    assert f"bionic optimize --workspace ws --response {WEAR} --goal min --confirm 2" in section.todo[0]
    assert json.loads(json.dumps(result.payload()))["sections"]["plates"] == "partial"


def test_a_wear_optimum_for_the_most_wear_is_not_called_wear_optimal(tmp_path: Path) -> None:
    folder = make_folder(tmp_path, 0, None)
    path = opt_flow.response_dir(folder.dir, WEAR) / opt_flow.OPTIMUM_JSON
    payload = json.loads(path.read_text())
    payload["goal"] = "max"  # what `bionic optimize --response WEAR --goal max` records
    path.write_text(json.dumps(payload))
    result = build_report(folder.study, folder.dir, sections=PLATES_ONLY)
    section = next(s for s in result.sections if s.key == "plates")
    assert section.status == "partial"
    assert any("goal 'max'" in note and "not shown as the wear-optimal plate" in note for note in section.notes)
    assert "--goal min" in section.todo[0]


def test_the_plates_are_ranked_under_each_mechanism_from_the_same_runs(confirmed) -> None:
    """which_plate_mechanisms.csv: every plate under Archard (the fake runs' mass_loss_mg) and
    each value equal to the runs' own column mean (Archard needs no parameter), ranks 1..3."""
    path = confirmed.report.report_dir / "which_plate_mechanisms.csv"
    table = pd.read_csv(path)
    archard = table[table["mechanism"] == "Archard"].set_index("plate")
    assert set(archard.index) == {"smooth", "force-optimal", "wear-optimal"}
    confirmation = pd.read_csv(confirmed.dir / "confirmation.csv")
    runs = confirmation[confirmation["point_type"] == "confirmation"]["mass_loss_mg"]
    assert archard.loc["force-optimal", "mass_loss_mg"] == pytest.approx(runs.mean(), rel=1e-9)
    by_wear = archard.sort_values("mass_loss_mg")
    assert by_wear["rank"].is_monotonic_increasing and by_wear["rank"].iloc[0] == 1  # 1 = least wear
    assert (confirmed.report.report_dir / "which_plate_mechanisms.png").is_file()
