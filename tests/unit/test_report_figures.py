"""Report figures on small synthetic tables: what is drawn, labels with units, PNG files, errors."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import PolyCollection
from matplotlib.image import imread

from bionic.errors import DataError
from bionic.report import figures as fg
from bionic.study import load_study
from bionic.workflows.hertz import PAPER_FIG7, HertzInputs, hertz_table

UNIT = re.compile(r"\([^)]+\)|\[[^\]]+\]")


def _png_ok(path: Path) -> None:
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = imread(path)
    assert image.shape[0] > 200 and image.shape[1] > 300
    assert not list(path.parent.glob(".*.tmp"))


def _labels_have_units(fig, categorical_x: bool = False) -> None:
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>":
            continue
        for text in (ax.get_ylabel(),) if categorical_x else (ax.get_xlabel(), ax.get_ylabel()):
            if text:
                assert UNIT.search(text), f"label without unit: {text!r}"


def _series(amplitude_mm: float, freq_Hz: float, force_N: float) -> pd.DataFrame:
    t = np.arange(2000) / 1000.0  # 1 kHz for 2 s: 0.5 Hz bins
    return pd.DataFrame(
        {
            "time_s": t,
            "normal_force_N": force_N + 0.05 * np.sin(2 * np.pi * 7 * t),
            "displacement_mm": amplitude_mm * np.sin(2 * np.pi * freq_Hz * t),
        }
    )


def test_force_deflection(tmp_path: Path) -> None:
    d = np.linspace(0, 0.5, 11)
    curves = pd.concat(
        [pd.DataFrame({"run": f"run{i}", "deflection_mm": d, "force_N": k * d}) for i, k in enumerate((2.0, 3.0, 4.0))]
    )
    fig = fg.force_deflection_figure(curves)
    ax = fig.axes[0]
    assert len(ax.lines) == 3
    np.testing.assert_allclose(ax.lines[2].get_ydata(), 4.0 * d)
    assert ax.get_xlabel() == "Midpoint deflection (mm)" and ax.get_ylabel() == "Indenter force (N)"
    _png_ok(fg.plot_force_deflection(curves, tmp_path / "fd.png"))


def test_response_contour_with_points_optimum_and_target(tmp_path: Path) -> None:
    x, y = np.linspace(1, 4, 9), np.linspace(1, 4, 7)
    z = 0.5 * x[None, :] + 0.3 * y[:, None]
    points = pd.DataFrame({"x": [1, 4, 1, 4, 2.5], "y": [1, 1, 4, 4, 2.5]})
    fig = fg.response_contour_figure(
        x,
        y,
        z,
        x_label="normal stiffness [TN/m³]",
        y_label="shear stiffness [TN/m³]",
        z_label="E [GPa]",
        points=points,
        optimum=(2.0, 3.0),
        target=2.0,
    )
    _labels_have_units(fig)
    offsets = [c.get_offsets() for c in fig.axes[0].collections if len(c.get_offsets()) in (1, 5)]
    assert any(np.allclose(o, points.to_numpy()) for o in offsets)
    path = fg.plot_response_contour(x, y, z, tmp_path / "rs.png", x_label="a [-]", y_label="b [-]", z_label="E [GPa]")
    _png_ok(path)
    with pytest.raises(DataError, match="shape"):
        fg.response_contour_figure(x, y, z.T, x_label="a", y_label="b", z_label="c")


def test_sliding_time_series_fig9(tmp_path: Path) -> None:
    series = {"smooth": _series(0.01, 40.0, 0.5), "bumped": _series(0.05, 120.0, 0.17)}
    fig = fg.sliding_time_series_figure(series)
    force_ax, disp_ax = fig.axes[:2]
    assert len(force_ax.lines) == 2 and len(disp_ax.lines) == 2
    assert "mean 0.5 N" in force_ax.lines[0].get_label() and "mean 0.17 N" in force_ax.lines[1].get_label()
    _labels_have_units(fig)
    _png_ok(fg.plot_sliding_time_series(series, tmp_path / "fig9.png"))


def test_amplitude_spectrum_recovers_a_sine_to_1e9() -> None:
    """On-bin sine: the Hann-windowed, gain-corrected spectrum peaks at A and f exactly (1e-9)."""
    t = np.arange(2000) / 1000.0
    x = 0.3 + 0.25 * np.sin(2 * np.pi * 40.0 * t) + 0.1 * np.cos(2 * np.pi * 125.5 * t)
    freq, amp = fg.amplitude_spectrum(t, x)
    assert freq[1] == pytest.approx(0.5, rel=1e-12)
    i40, i125 = np.argmin(abs(freq - 40.0)), np.argmin(abs(freq - 125.5))
    assert amp[i40] == pytest.approx(0.25, rel=1e-9) and amp[i125] == pytest.approx(0.1, rel=1e-9)
    assert amp[0] == pytest.approx(0.0, abs=1e-12)  # mean removed
    far = (np.abs(freq - 40) > 2) & (np.abs(freq - 125.5) > 2)
    assert amp[far].max() < 1e-9  # Hann: leakage of on-bin tones stays in the neighbouring bins


def test_one_spectrum_the_metric_peak_is_the_plotted_peak() -> None:
    """The report plots `metrics.sliding.amplitude_spectrum`, the spectrum the vibration metric
    takes its frequency from: an off-bin, noisy displacement on a trend gives the metric's
    frequency at the plotted spectrum's peak (the same bin), and the run's PSD (spectrum.csv) is
    scipy's Hann periodogram of the signal (1e-12)."""
    from scipy import signal

    from bionic.metrics import sliding as sm

    assert fg.amplitude_spectrum is sm.amplitude_spectrum
    rng = np.random.default_rng(5)
    t = np.arange(1001) * 2e-4
    z = 1e-3 + 3e-7 * t / t[-1] + 2e-5 * np.sin(2 * np.pi * 263.0 * t) + 1e-7 * rng.standard_normal(t.size)
    amplitude, frequency, spectrum = sm.vibration(t, z)
    freq, amp = fg.amplitude_spectrum(t, signal.detrend(z) * 1e3, pad=fg.SPECTRUM_PAD)
    assert frequency == freq[np.argmax(amp)] and abs(frequency - 263.0) < 1.0
    fs = 1.0 / float(np.median(np.diff(t)))
    f0, p0 = signal.periodogram(z, fs=fs, window="hann", detrend="linear", scaling="density", nfft=8 * t.size)
    assert np.array_equal(spectrum["frequency_Hz"].to_numpy(), f0)
    assert np.allclose(spectrum["psd_m2_per_Hz"].to_numpy(), p0, rtol=0, atol=1e-12 * p0.max())


def test_zero_padded_spectrum_finds_an_off_bin_peak() -> None:
    """A 50 Hz sine over 0.035 s (bins 28.6 Hz apart): unpadded the peak sits on a bin (57 Hz);
    padded 8 x within an eighth of a bin of 50 Hz, the on-bin values unchanged (1e-12)."""
    t = np.arange(350) / 10000.0
    x = 0.07 * np.sin(2 * np.pi * 50.0 * t)
    f1, a1 = fg.amplitude_spectrum(t, x)
    f8, a8 = fg.amplitude_spectrum(t, x, pad=8)
    resolution = 1.0 / (t.size * (t[1] - t[0]))
    assert abs(f1[np.argmax(a1)] - 50.0) > resolution / 4
    assert abs(f8[np.argmax(a8)] - 50.0) <= resolution / 8
    assert np.allclose(a8[::8][: a1.size], a1, rtol=0, atol=1e-12)
    with pytest.raises(DataError, match="pad"):
        fg.amplitude_spectrum(t, x, pad=0)


def test_spectrum_figure_and_bad_sampling(tmp_path: Path) -> None:
    series = {"smooth": _series(0.01, 40.0, 0.5), "bumped": _series(0.05, 120.0, 0.17)}
    fig = fg.spectrum_figure(series, max_frequency_Hz=300)
    labels = [line.get_label() for line in fig.axes[0].lines]
    labels = [t for t in labels if not t.startswith("_")]  # the peak markers have no legend entry
    assert "at 40 Hz" in labels[0] and "at 120 Hz" in labels[1] and "0.05 mm" in labels[1]
    _labels_have_units(fig)
    _png_ok(fg.plot_spectrum(series, tmp_path / "spec.png"))
    t = np.sort(np.random.default_rng(1).uniform(0, 1, 100))
    with pytest.raises(DataError, match="uniformly spaced"):
        fg.amplitude_spectrum(t, np.sin(t))


def test_wear_bars_show_measured_values_next_to_simulated(tmp_path: Path) -> None:
    simulated = pd.DataFrame(
        {"case": ["smooth", "optimum"], "archard_volume_mm3": [0.02, 0.008], "mass_loss_mg": [150.0, 60.0]}
    )
    fig = fg.wear_bars_figure(simulated)
    vol_ax, mass_ax = fig.axes[:2]
    assert [p.get_height() for p in vol_ax.patches] == pytest.approx([0.02, 0.008])
    heights = [p.get_height() for p in mass_ax.patches]
    assert heights == pytest.approx([150.0, 60.0, 142.5, 51.3])  # simulated, then measured (paper 3.3)
    texts = [t.get_text() for t in mass_ax.texts]
    assert "142.5 ± 8.2" in texts and "51.3" in texts
    assert [t.get_text() for t in mass_ax.get_legend().get_texts()] == ["simulated", "measured (paper 3.3)"]
    _labels_have_units(fig, categorical_x=True)
    _png_ok(fg.plot_wear_bars(simulated, tmp_path / "fig12.png"))
    with pytest.raises(DataError, match="archard_volume_mm3"):
        fg.wear_bars_figure(simulated.drop(columns="archard_volume_mm3"))


def test_wear_map_colours_each_triangle(tmp_path: Path) -> None:
    pts = np.array([[0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]], float)
    tris = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    values = np.array([0.1, 0.4, 0.2, 0.9])
    fig = fg.wear_map_figure(pts, tris, values)
    polys = [c for c in fig.axes[0].collections if isinstance(c, PolyCollection)]
    assert len(polys) == 1 and np.array_equal(polys[0].get_array(), values)
    _labels_have_units(fig)
    _png_ok(fg.plot_wear_map(pts, tris, values, tmp_path / "map.png"))
    with pytest.raises(DataError, match="3 values for 4 triangles"):
        fg.wear_map_figure(pts, tris, values[:3])


def test_bump_map(tmp_path: Path) -> None:
    bumps = pd.DataFrame({"x_mm": [0, 4, 8, 2, 6], "y_mm": [0, 0, 0, 3.46, 3.46], "wear_um": [1, 2, 3, 4, 5.0]})
    fig = fg.bump_map_figure(bumps, "wear_um", label="wear depth [µm]", diameter_mm=3.0)
    assert len(fig.axes[0].patches) == 5 and fig.axes[0].patches[0].get_radius() == pytest.approx(1.5)
    _png_ok(fg.plot_bump_map(bumps, "wear_um", tmp_path / "bumps.png", label="wear depth [µm]"))


def test_hertz_figure_from_the_real_table(tmp_path: Path) -> None:
    table = hertz_table(HertzInputs.from_study(load_study(None, overrides=["hertz.bump_radius_points=15"])))
    fig = fg.hertz_figure(table, paper=PAPER_FIG7)
    grain_ax, stalk_ax = fig.axes[0], fig.axes[1]
    assert grain_ax.get_title().startswith("(a) grain") and stalk_ax.get_title().startswith("(b) stalk")
    np.testing.assert_allclose(stalk_ax.lines[0].get_ydata(), table["stalk_bump_area_mm2"])
    paper_marks = [ln for ln in stalk_ax.lines if ln.get_label().startswith("paper")]
    assert list(paper_marks[0].get_ydata()) == [7.26, 3.63]
    _labels_have_units(fig)
    _png_ok(fg.plot_hertz(table, tmp_path / "fig7.png"))


def test_missing_column_is_named() -> None:
    with pytest.raises(DataError, match="column 'force_N' missing"):
        fg.force_deflection_figure(pd.DataFrame({"run": ["a"], "deflection_mm": [0.1]}))
    with pytest.raises(DataError, match="empty"):
        fg.force_deflection_figure(pd.DataFrame({"run": [], "deflection_mm": [], "force_N": []}))
    with pytest.raises(DataError, match="displacement_mm"):
        fg.sliding_time_series_figure({"smooth": pd.DataFrame({"time_s": [0.0], "normal_force_N": [1.0]})})


def test_optimum_ramps_fig11(tmp_path: Path) -> None:
    """Factor rows at the optimum's value (d = 1 inside the range); the response row on its
    min-goal ramp d = (high - y) / (high - low), with interval and reference; the overall bar."""
    ramps = [
        fg.Ramp("D", "mm", 2.0, 4.0, 2.975),
        fg.Ramp("S", "mm", 1.0, 3.0, 1.0),
        fg.Ramp(
            "normal_force_N",
            "N",
            0.15,
            0.35,
            0.2,
            goal="min",
            interval=(0.18, 0.22),
            reference=0.5,
            reference_label="smooth plate",
        ),
    ]
    assert ramps[2].desirability(0.2)[0] == pytest.approx(0.75, rel=1e-12)
    assert ramps[0].desirability([1.9, 3.0])[0] == 0.0 and ramps[0].desirability(3.0)[0] == 1.0
    fig = fg.optimum_ramps_figure(ramps, desirability=0.75, title="optimum")
    axes = fig.axes
    assert len(axes) == 4
    marker = [ln for ln in axes[2].lines if ln.get_label() == "optimum"][0]
    assert list(marker.get_xdata()) == [0.2] and list(marker.get_ydata()) == pytest.approx([0.75])
    # the smooth plate (0.5, far right of the 0.15-0.35 ramp) is named with its value at the edge,
    # and the ramp keeps the row's width instead of being squashed beside it
    assert "smooth plate: 0.5 N →" in [t.get_text() for t in axes[2].texts]
    assert axes[2].get_xlim()[1] < 0.5
    assert axes[3].patches[0].get_width() == pytest.approx(0.75)
    _labels_have_units(fig)
    _png_ok(fg.plot_optimum_ramps(ramps, tmp_path / "fig11.png", desirability=0.75))
    with pytest.raises(DataError, match="low < high"):
        fg.optimum_ramps_figure([fg.Ramp("D", "mm", 2.0, 2.0, 2.0)])


def test_wear_map_extent_and_labels(tmp_path: Path) -> None:
    pts = np.array([[0, 0], [10, 0], [0, 10], [10, 10]], float)
    tris = np.array([[0, 1, 3], [0, 3, 2]])
    fig = fg.wear_map_figure(pts, tris, np.array([1.0, 0.0]), extent_mm=(2, 8, 1, 9))
    assert fig.axes[0].get_xlim() == (2, 8) and fig.axes[0].get_ylim() == (1, 9)
    bars = fg.wear_bars_figure(
        pd.DataFrame({"case": ["smooth"], "archard_volume_mm3": [1.0]}), volume_label="Archard volume over 240 h [mm³]"
    )
    assert bars.axes[0].get_ylabel() == "Archard volume over 240 h [mm³]"
    spec = fg.spectrum_figure({"bumped": _series(0.05, 120.0, 0.17)}, title="my spectrum")
    assert spec.axes[0].get_title() == "my spectrum"
