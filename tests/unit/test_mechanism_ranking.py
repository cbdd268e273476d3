"""The plates ranked under each wear mechanism (report/mechanism_ranking.py), on tables made here
whose answer is known: the parameter that gives the paper's -64 % solved on the grid, a ranking
that flips between laws, ties inside the runs' scatter, and a law that cannot reach -64 %."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from bionic.metrics.mechanisms import registry
from bionic.report import mechanism_ranking as mr

PRESSURE = registry.law("pressure_power")
TRACK = registry.law("track_engagement")
RUN_IN = registry.law("pressure_power_run_in")


def _row(
    point_type: str, D: float, S: float, archard: float, pressure, track, run_in=None, left: float = 1.0
) -> dict[str, float | str]:
    """One results row: each curve law's mass loss on its grid from a function of the parameter
    (the run-in: 0.3 + 0.5 m of the pressure law's smooth level unless given) and the run-in's
    least height left (``left`` at every m)."""
    row: dict[str, float | str] = {"point_type": point_type, "D": D, "S": S, "mass_loss_mg": archard}
    run_in = run_in or (lambda m: pressure(m) if point_type == "baseline" else 100.0 * (0.3 + 0.5 * m))
    for law, f in ((PRESSURE, pressure), (TRACK, track), (RUN_IN, run_in)):
        for v in law.parameter.grid:
            row[law.curve_column(v)] = f(v)
    for v in RUN_IN.parameter.grid:
        row[RUN_IN.height_left_column(v)] = math.nan if point_type == "baseline" else left
    return row


def _tables(track_ratio_b: float = 0.2) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """results (baseline + a design run at the paper's plate), and two plates' confirmation runs.
    Pressure: bumped/smooth = 0.2 + 0.5 m on the paper's plate (-64 % at m = 0.32); plate A wears
    less than B under pressure, B less than A under track engagement."""
    smooth = _row("baseline", math.nan, math.nan, 10.0, lambda m: 100.0, lambda l: 10.0)
    paper = _row("center", 2.975, 1.0, 10.0, lambda m: 100.0 * (0.2 + 0.5 * m), lambda l: 10.0 * math.exp(-l))
    far = _row("factorial", 4.0, 3.0, 10.0, lambda m: 100.0, lambda l: 10.0)
    results = pd.DataFrame([smooth, paper, far])
    a = pd.DataFrame(
        [
            _row("confirmation", 2.0, 1.0, 10.2, lambda m: 30.0, lambda l: 10.0 * 0.5, lambda m: 40.0, 0.6),
            _row("confirmation", 2.0, 1.0, 10.3, lambda m: 30.3, lambda l: 10.0 * 0.5, lambda m: 40.2, 0.55),
        ]
    )
    b = pd.DataFrame(
        [
            _row("confirmation", 2.0, 3.0, 11.0, lambda m: 50.0, lambda l: 10.0 * track_ratio_b, lambda m: 35.0, 0.0),
            _row("confirmation", 2.0, 3.0, 11.1, lambda m: 50.5, lambda l: 10.0 * track_ratio_b, lambda m: 35.1, 0.1),
        ]
    )
    return results, a, b


def test_the_parameter_that_gives_the_paper_change_is_solved_on_the_grid() -> None:
    results, _, _ = _tables()
    smooth = results[results["point_type"] == "baseline"]
    paper = mr.nearest_to_paper(results)
    assert paper is not None and float(paper["D"].iloc[0]) == 2.975
    m = mr.parameter_for_change(PRESSURE, smooth, paper, -64.0)
    assert m == pytest.approx(0.32, abs=1e-9)  # linear in m, so interpolation is exact
    lam = mr.parameter_for_change(TRACK, smooth, paper, -64.0)
    # exp(-lambda) = 0.36 at lambda = 1.0217; piecewise-linear between grid values 1 and 2
    grid = np.array(TRACK.parameter.grid)
    ratio = np.exp(-grid)
    assert lam == pytest.approx(float(np.interp(-0.36, -ratio, grid)), rel=1e-9)
    assert 1.0 < lam < 2.0


def test_a_ranking_that_flips_between_mechanisms_is_said_so() -> None:
    results, a, b = _tables()
    ranking = mr.rank_plates(results, (("A", a), ("B", b)))
    best = ranking.best_by_mechanism
    assert best["Archard"] == "smooth"  # Archard: bumps do not wear less
    pressure = next(k for k in best if k.startswith("pressure power"))
    track = next(k for k in best if k.startswith("track engagement"))
    assert best[pressure] == "A" and best[track] == "B"
    assert ranking.flips
    assert "depends on the mechanism" in ranking.sentence()
    rows = ranking.table.set_index(["mechanism", "plate"])
    assert rows.loc[(pressure, "A"), "change_vs_smooth_percent"] == pytest.approx(-69.85, abs=0.01)
    assert rows.loc[(track, "B"), "rank"] == 1 and rows.loc[(track, "A"), "rank"] == 2


def test_plates_inside_their_runs_scatter_share_a_rank() -> None:
    results, a, b = _tables(track_ratio_b=0.5 * 1.004)  # B within 0.4 % of A: below the 1 % floor
    ranking = mr.rank_plates(results, (("A", a), ("B", b)))
    track = next(k for k in ranking.best_by_mechanism if k.startswith("track engagement"))
    assert ranking.best_by_mechanism[track] == "A = B"
    rows = ranking.table[ranking.table["mechanism"] == track].set_index("plate")
    assert rows.loc["A", "rank"] == rows.loc["B", "rank"] == 1
    assert rows.loc["A", "tied_with"] == "B"


def test_a_law_that_cannot_reach_the_paper_change_is_left_out_with_a_reason() -> None:
    results, a, b = _tables()
    cols = [PRESSURE.curve_column(v) for v in PRESSURE.parameter.grid]
    results.loc[results["point_type"] == "center", cols] = 90.0  # ratio 0.9 at every m
    run_in = [RUN_IN.curve_column(v) for v in RUN_IN.parameter.grid]
    results.loc[results["point_type"] == "center", run_in] = 42.0  # ratio 0.42 at every m
    ranking = mr.rank_plates(results, (("A", a), ("B", b)))
    assert not any(k.startswith("pressure power") for k in ranking.best_by_mechanism)
    assert len(ranking.left_out) == 2 and all("not a surviving mechanism" in line for line in ranking.left_out)
    assert "pressure power law dh/ds" in ranking.left_out[0] and "run-in" in ranking.left_out[1]


def test_a_law_whose_caps_wear_flat_reports_the_height_left_and_a_plate_worn_flat() -> None:
    """The run-in (-64 % at m = 0.12 on the paper's plate) ranks B first (35 vs 40 mg), and B's
    most worn bump is flat at the end of the test: the sentence says so, and A keeps 55 %."""
    results, a, b = _tables()
    ranking = mr.rank_plates(results, (("A", a), ("B", b)))
    run_in = next(k for k in ranking.best_by_mechanism if k.startswith("pressure power run in"))
    assert run_in.endswith("m = 0.12")
    assert ranking.best_by_mechanism[run_in] == "B"
    rows = ranking.table[ranking.table["mechanism"] == run_in].set_index("plate")
    assert rows.loc["A", "height_left_fraction"] == pytest.approx(0.55)
    assert rows.loc["B", "height_left_fraction"] == 0.0
    assert math.isnan(rows.loc["smooth", "height_left_fraction"])
    assert f"{run_in}: B (-65 % vs smooth), a bump worn flat within the test" in ranking.sentence()
    # laws that do not wear the caps flat have no height
    assert (
        ranking.table[~ranking.table["mechanism"].str.startswith("pressure power run in")]["height_left_fraction"]
        .isna()
        .all()
    )


def test_without_a_design_run_only_archard_is_ranked_and_the_reason_is_given() -> None:
    results, a, b = _tables()
    ranking = mr.rank_plates(results[results["point_type"] == "baseline"], (("A", a), ("B", b)))
    assert list(ranking.best_by_mechanism) == ["Archard"]
    assert ranking.left_out and "cannot be set" in ranking.left_out[0]
