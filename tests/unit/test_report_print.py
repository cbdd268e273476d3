"""Print-ready report pieces: labels with units, figure formats and dpi, the spectral-peak
criterion, the wear raster (volume conserved, one colour scale), the calibration legend, the
front page's flat-response check, CSV columns of one type."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.image import imread

from bionic.errors import StudyError
from bionic.report import figures as fg
from bionic.report import labels
from bionic.report.front import MOVES_OVER_SCATTER, response_movement
from bionic.report.output import FigureOptions
from bionic.report.tables import calibration_summary


def test_labels_have_units_and_fall_back_readably() -> None:
    assert labels.label("normal_force_per_patch_mean_N") == "Normal force per contact patch (N)"
    assert labels.label("archard_volume_m3") == "Archard wear volume (simulated window) (m³)"
    assert labels.label("some_new_metric_Hz") == "Some new metric (Hz)"  # unknown: unit from the suffix
    assert labels.label("contacts_mean") == "Contacts (mean number)"  # dimensionless: no empty brackets
    shown = labels.display_frame(pd.DataFrame({"metric": ["mass_loss_mg", "free text"], "smooth": [1.0, 2.0]}))
    assert list(shown.columns) == ["Metric", "Smooth"]
    assert list(shown["Metric"]) == ["Mass loss over the test duration (mg)", "free text"]


def test_figure_options_write_every_format_at_the_dpi(tmp_path: Path) -> None:
    options = FigureOptions.parse("svg,pdf", 300)
    assert options.formats == ("png", "svg", "pdf") and options.dpi == 300
    d = np.linspace(0, 0.2, 20)
    fig = fg.force_deflection_figure(pd.DataFrame({"run": "a", "deflection_mm": d, "force_N": 8 * d}))
    paths = options.save(fig, tmp_path / "curves.png")
    assert [p.suffix for p in paths] == [".png", ".svg", ".pdf"]
    width_in = fig.get_size_inches()[0]
    assert imread(paths[0]).shape[1] == pytest.approx(width_in * 300, abs=2)
    assert paths[1].read_text().lstrip().startswith(("<?xml", "<svg"))
    assert "<text" in paths[1].read_text()  # text stays text (svg.fonttype none)
    assert paths[2].read_bytes().startswith(b"%PDF")
    for bad, dpi in (("png,tiff", 200), ("png", 10), ("", 5000)):
        with pytest.raises(StudyError):
            FigureOptions.parse(bad, dpi)


def test_a_peak_is_named_only_above_the_noise() -> None:
    rng = np.random.default_rng(3)
    t = np.arange(4096) / 10000.0
    noise = 1e-17 * rng.standard_normal(t.size)  # a smooth plate's round-off
    f, a = fg.amplitude_spectrum(t, noise, pad=8)
    assert fg.spectral_peak(f, a, 400.0) is None
    white = 1e-3 * rng.standard_normal(t.size)  # large but structureless
    f, a = fg.amplitude_spectrum(t, white, pad=8)
    assert fg.spectral_peak(f, a, 2000.0) is None
    tone = white + 0.05 * np.sin(2 * np.pi * 50.0 * t)
    f, a = fg.amplitude_spectrum(t, tone, pad=8)
    peak = fg.spectral_peak(f, a, 400.0)
    assert peak is not None and peak[0] == pytest.approx(50.0, abs=0.5) and peak[1] == pytest.approx(0.05, rel=0.05)
    series = {
        "smooth": pd.DataFrame({"time_s": t, "displacement_mm": noise}),
        "bumped": pd.DataFrame({"time_s": t, "displacement_mm": tone}),
    }
    names = [line.get_label() for line in fg.spectrum_figure(series, max_frequency_Hz=400).axes[0].lines]
    assert "no peak above the noise" in names[0] and "peak 0.05" in names[1] and len(names) == 3  # + marker


def _strip() -> np.ndarray:
    """Two unit right triangles forming a 1 x 1 mm square at (0..1, 0..1), corners in mm."""
    return np.array([[[0, 0, 0], [1, 0, 0], [1, 1, 0]], [[0, 0, 0], [1, 1, 0], [0, 1, 0]]], dtype=float)


def test_raster_conserves_the_volume_and_shows_no_checkerboard() -> None:
    vol = np.array([2.0, 2.0])  # um mm^2 each: a uniform 4 um deep square
    xe, ye, depth = fg.rasterise_wear(_strip(), vol, (-1.0, 2.0, -1.0, 2.0), bin_mm=0.25)
    assert (depth * 0.25**2).sum() == pytest.approx(4.0, rel=1e-12)
    inside = depth[4:8, 4:8]  # the 16 bins covering the square
    assert inside.min() == pytest.approx(4.0, rel=0.25) and inside.max() == pytest.approx(4.0, rel=0.25)
    assert depth[:3].sum() == 0 and depth[:, :3].sum() == 0


def test_wear_maps_share_one_colour_scale_and_outline_bumps() -> None:
    panels = [
        {"title": "smooth", "vectors_mm": _strip(), "volume": np.array([1.0, 1.0])},
        {"title": "bumped", "vectors_mm": _strip(), "volume": np.array([10.0, 0.0]), "bumps": [(0.5, 0.5, 1.0)]},
    ]
    fig = fg.wear_maps_figure(panels, label="depth (µm)", extent_mm=(-1, 2, -1, 2))
    maps = [ax for ax in fig.axes if ax.collections and ax.get_label() != "<colorbar>"]
    norms = {id(ax.collections[0].norm) for ax in maps}
    assert len(maps) == 2 and len(norms) == 1  # one norm object: one scale
    assert len(maps[1].patches) == 1 and not maps[1].patches[0].get_fill()
    assert [t.get_text() for t in maps[0].texts] == ["(a)"]


def test_calibration_legend_groups_replicates_and_draws_the_target() -> None:
    d = np.linspace(0, 0.2, 20)
    rows = [
        ("run 1", "k_n 1, k_t 1: E_eq 1 GPa", 4.0),
        ("run 2", "centre (mean of 2)", 8.0),
        ("run 3", "centre (mean of 2)", 8.1),
        ("verification", "verification", 7.8),
    ]
    curves = pd.concat(
        [pd.DataFrame({"run": r, "label": lab, "deflection_mm": d, "force_N": k * d}) for r, lab, k in rows]
    )
    fig = fg.force_deflection_figure(
        curves, target_stiffness_N_per_m=7800.0, target_label="target", highlight="verification"
    )
    ax = fig.axes[0]
    assert len(ax.lines) == 5  # 4 runs + the target line
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == ["k_n 1, k_t 1: E_eq 1 GPa", "centre (mean of 2)", "verification", "target"]
    assert ax.lines[1].get_color() == ax.lines[2].get_color() != ax.lines[0].get_color()
    assert ax.lines[3].get_color() == "k"
    np.testing.assert_allclose(ax.lines[4].get_ydata(), [0.0, 7800.0 * 0.2e-3])


def test_flat_response_is_detected_against_the_replicates() -> None:
    rng = np.random.default_rng(0)
    kinds = ["factorial"] * 4 + ["axial"] * 4 + ["center"] * 6 + ["baseline"]
    flat = 0.51 + 0.001 * rng.standard_normal(len(kinds))
    moving = np.linspace(0.06, 0.13, len(kinds)) + 0.001 * rng.standard_normal(len(kinds))
    results = pd.DataFrame(
        {"point_type": kinds, "normal_force_total_mean_N": flat, "normal_force_per_patch_mean_N": moving}
    )
    found = {name: span / sd for name, span, sd in response_movement(results)}
    assert found["normal_force_total_mean_N"] < MOVES_OVER_SCATTER < found["normal_force_per_patch_mean_N"]


def test_calibration_summary_value_column_holds_numbers_only() -> None:
    table = calibration_summary({"target_modulus_Pa": 1.8e9, "relative_error": -0.0015, "within_tolerance": True})
    assert pd.api.types.is_float_dtype(table["value"])
    assert "within the tolerance" in table.set_index("quantity").loc["verification error", "note"]


def test_study_stamps_store_paths_relative_to_the_study_folder(tmp_path: Path) -> None:
    """A step stamp (steps/<step>.json) names its files relative to the study folder, so a copied
    study folder is still up to date; a file outside it keeps its absolute path."""
    import shutil

    from bionic.workflows.study import _digests, _files_of, _up_to_date

    study = tmp_path / "a" / "s"
    (study / "report").mkdir(parents=True)
    (study / "report" / "report.html").write_text("x")
    outside = tmp_path / "elsewhere.txt"
    outside.write_text("y")
    files = _files_of(
        {
            "files": {
                "html": str(study / "report" / "report.html"),
                "other": str(outside),
                "gone": str(study / "missing.csv"),
            }
        },
        study,
    )
    assert files == {"html": "report/report.html", "other": str(outside.resolve())}
    stamp = {"inputs": "h", "files": {"html": files["html"]}, "digests": _digests({"html": files["html"]}, study)}
    copy = tmp_path / "b" / "s"
    shutil.copytree(study, copy)
    shutil.rmtree(study)
    assert _up_to_date(stamp, "h", copy) and not _up_to_date(stamp, "h", study)


def test_front_page_with_an_unverified_calibration() -> None:
    """calibrate with verification off writes verified_modulus_Pa: null; the front page says so."""
    from bionic.report.front import build_front, calibration_finding
    from bionic.study import load_study

    study = load_study(None, profile="quick")
    calibration = {
        "verified_modulus_Pa": None,
        "target_modulus_Pa": 1.814e9,
        "relative_error": None,
        "normal_stiffness_N_per_m3": 1.8e12,
        "identifiable": {"k_n": True, "k_t": False},
    }
    page = build_front(study, study_file=None, engine=None, findings=calibration_finding(calibration))
    ((text, caveat),) = [(t, c) for name, t, c in page.findings if name == "Calibration"]
    assert "not verified" in text and "1.814 GPa" in text and "k_t is not identifiable" in caveat


def test_front_page_flags_discretisation_dependent_vibration() -> None:
    """Runs whose metrics say the vibration does not converge with the strands get the caveat."""
    from bionic.report.front import _vibration_caveat

    assert "discretisation" in _vibration_caveat({"vibration_discretisation_dependent": 1.0})
    assert _vibration_caveat({"vibration_discretisation_dependent": 0.0}) == ""
    assert _vibration_caveat({}) == ""  # runs made before the flag existed
