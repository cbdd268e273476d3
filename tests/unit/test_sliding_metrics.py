"""Sliding metrics on synthetic data: schedule, vibration, contacts, time-series reading."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bionic.errors import EngineError, ParseError
from bionic.kinds.sliding import read_sliding_metrics
from bionic.metrics.sliding import (
    Schedule,
    contact_metrics,
    force_metrics,
    read_timeseries,
    vibration,
)

SCHEDULE = Schedule(
    timestep_s=1e-6,
    settle_steps=100,
    stroke_steps=1000,
    strokes=3,
    sample_every=100,
    contact_every=200,
    speed_m_per_s=0.1,
)


def test_transient_can_be_shorter_than_a_stroke() -> None:
    short = Schedule(1e-6, 100, 1000, 3, 100, 200, 0.1, transient_steps=300)
    assert short.steady_start_step == 400
    assert short.steady_time_s == pytest.approx(2700e-6)


def test_schedule_marks_settling_strokes_and_the_steady_window() -> None:
    steps = np.array([100, 200, 1100, 1200, 2100, 3100])
    assert list(SCHEDULE.stroke_of_step(steps)) == [-1, 0, 0, 1, 1, 2]
    assert SCHEDULE.steady_start_step == 1100 and SCHEDULE.total_steps == 3100
    assert SCHEDULE.steady_time_s == pytest.approx(2000e-6)
    contact = SCHEDULE.contact_steps()
    assert contact[0] == 1200 and contact[-1] == 3000 and np.all(np.diff(contact) == 200)


def test_vibration_of_a_sine_returns_its_amplitude_and_frequency() -> None:
    t = np.arange(0, 0.4, 1e-4)
    z = 0.003 + 2e-5 * np.sin(2 * np.pi * 50 * t) + 1e-3 * t  # plus a drift that is detrended
    amp, freq, spectrum = vibration(t, z, min_frequency_Hz=5.0)
    assert amp == pytest.approx(2e-5, rel=0.02)
    assert freq == pytest.approx(50.0, abs=2.5)  # within one frequency bin (1/T)
    assert spectrum["frequency_Hz"].iloc[-1] == pytest.approx(5000.0, rel=1e-3)


def test_a_still_stalk_has_no_vibration_frequency() -> None:
    t = np.arange(0, 0.1, 1e-4)
    amp, freq, _ = vibration(t, np.full_like(t, 0.002))
    assert amp < 1e-12 and freq == 0.0


def _timeseries_file(path: Path, normal: float, friction: float) -> None:
    rows = []
    for step in range(100, SCHEDULE.total_steps + 1, 100):
        stroke = SCHEDULE.stroke_of_step(np.array([step]))[0]
        v = 0.0 if stroke < 0 else (0.1 if stroke % 2 == 0 else -0.1)
        rows.append(
            [
                step,
                step * 1e-6,
                0.0,
                v,
                0.002,
                0.001,
                0.0,
                -friction * np.sign(v),
                normal * 0.25,
                0.0,
                0.0,
                normal * 0.75,
                -friction * np.sign(v),
                0.5,
                0.0,
            ]
        )
    header = (
        "# TimeStep v_t v_ys v_vys v_zcom v_ztrack c_fwall[1] c_fwall[2] c_fwall[3] v_fxb v_fyb v_fzb "
        "v_fdrive v_fload v_zload"
    )
    path.write_text(
        "# Time-averaged data for fix series\n"
        + header
        + "\n"
        + "\n".join(" ".join(f"{x:.9g}" for x in r) for r in rows)
        + "\n"
    )


def test_force_metrics_average_the_steady_window(tmp_path: Path) -> None:
    path = tmp_path / "timeseries.txt"
    _timeseries_file(path, normal=0.51, friction=0.16)
    ts = read_timeseries(path, SCHEDULE)
    m = force_metrics(ts)
    assert m["normal_force_total_mean_N"] == pytest.approx(0.51)
    assert m["normal_force_bumps_mean_N"] == pytest.approx(0.51 * 0.75)
    assert m["friction_force_mean_N"] == pytest.approx(0.16)
    assert m["friction_coefficient"] == pytest.approx(0.16 / 0.51)
    assert m["drive_force_mean_N"] == pytest.approx(0.16)
    assert m["steady_time_s"] == pytest.approx(SCHEDULE.steady_time_s)
    assert m["sliding_distance_m"] == pytest.approx(0.1 * SCHEDULE.steady_time_s)


def test_timeseries_without_the_deck_columns_is_a_parse_error(tmp_path: Path) -> None:
    path = tmp_path / "timeseries.txt"
    path.write_text("# TimeStep v_t\n100 0.0001\n")
    with pytest.raises(ParseError, match="missing time series columns"):
        read_timeseries(path, SCHEDULE)


def test_contact_counts_patches_and_time_fraction() -> None:
    slice_of_atom = np.repeat(np.arange(10), 2)  # 10 slices x 2 bottom spheres
    rows = []
    # step 1200: slices 0-3 and 6-7 touch the flat plate (2 patches), atom 19 touches bump 5 through
    # two triangles (one contact), atom 20 touches bump 5 too (same patch)
    for atom in (1, 3, 5, 7, 13, 15):
        rows.append((1200, atom, 0, -1, 0.01))
    rows += [(1200, 19, 5, 10, 0.02), (1200, 19, 5, 11, 0.01), (1200, 20, 5, 12, 0.03)]
    # step 1400: one bump, one sphere
    rows.append((1400, 2, 7, -1, 0.5))
    contacts = pd.DataFrame(rows, columns=["step", "atom", "body", "triangle", "fn_N"])
    steps = np.array([1200, 1400, 1600])  # 1600: nothing touches
    bottom = np.arange(1, 21)
    m, per_step = contact_metrics(contacts, steps, bottom, slice_of_atom)
    assert list(per_step["contacts"]) == [8, 1, 0]
    assert list(per_step["patches"]) == [3, 1, 0]
    assert m["contacts_mean"] == pytest.approx(9 / 3)
    assert m["contact_patches_mean"] == pytest.approx(4 / 3)
    total = 6 * 0.01 + 0.06 + 0.5
    assert m["normal_force_per_contact_mean_N"] == pytest.approx(total / 9)
    assert m["normal_force_per_patch_mean_N"] == pytest.approx(total / 4)
    assert m["contact_time_fraction"] == pytest.approx(9 / (20 * 3))
    assert m["bumps_touched"] == 2


def test_metrics_of_a_run_that_is_not_done_are_refused(tmp_path: Path) -> None:
    with pytest.raises(EngineError, match="not done"):
        read_sliding_metrics(tmp_path)


def test_contact_time_fraction_over_bump_columns_ignores_how_many_spheres_touch() -> None:
    """A column is engaged when any of its bumps touches, however many spheres touch it."""
    columns = np.array([-0.004, 0.0, 0.004])
    rows = [  # step, atom, body, triangle, fn, contact point x
        (10, 1, 1, -1, 0.1, -0.0041),
        (10, 2, 1, -1, 0.1, -0.0039),  # column 0 by two spheres
        (10, 3, 2, -1, 0.2, 0.0001),  # column 1
        (20, 4, 3, -1, 0.3, 0.0039),  # column 2
    ]
    contacts = pd.DataFrame(rows, columns=["step", "atom", "body", "triangle", "fn_N", "cx_m"])
    m, _ = contact_metrics(contacts, np.array([10, 20, 30]), np.arange(1, 5), None, columns)
    assert m["contact_time_fraction"] == pytest.approx(3 / 9)
    smooth = pd.DataFrame([(10, 1, 0, -1, 0.5, 0.0), (20, 1, 0, -1, 0.5, 0.0)], columns=contacts.columns)
    m, _ = contact_metrics(smooth, np.array([10, 20]), np.arange(1, 5), None, np.array([]))
    assert m["contact_time_fraction"] == 1.0
