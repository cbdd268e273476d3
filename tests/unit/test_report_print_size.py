"""Every figure `bionic report` makes is print-ready: one or two journal columns wide (3.5 or
7 in) and no text under 7 pt at that size, walked over the matplotlib Figure's text artists of a
whole synthetic study's report (the figures are caught as the report saves them); the same report,
built once at --format png,svg,pdf --dpi 150, shows the response surfaces redrawn in every format at
that resolution.  Only the figures whose vector files a test reads (`VECTOR_CHECKED`) are saved
as SVG and PDF; every other one as its PNG at that resolution (FigureOptions.save writing every
format is test_report_print.py's test; the vector renders of the rest cost ~10 CPU-s and were
never read)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure
from matplotlib.image import imread
from test_report_workflow import make_design, make_optimum, make_real_calibration, study_of

from bionic.report import figures as fg
from bionic.report import printsize
from bionic.report.output import FigureOptions
from bionic.study import load_study
from bionic.workflows.hertz import run_hertz
from bionic.workflows.report import build_report

#: the resolution of the module's one report build (not the 200 dpi default: the PNG sizes must follow it)
DPI = 150
#: the figures whose SVG and PDF the format test reads: the only ones saved in the vector formats
VECTOR_CHECKED = ("calibration_surface", "response_surface", "predicted_vs_actual", "residuals")


@pytest.fixture(scope="module")
def drawn(tmp_path_factory: pytest.TempPathFactory) -> SimpleNamespace:
    """A whole synthetic study (the calibration as `bionic calibrate` writes it, no producer's
    surface PNG to copy) reported once in every format at `DPI`; every Figure the report saves is
    caught by its PNG name (the tests only read them)."""
    study = study_of()
    study_dir = tmp_path_factory.mktemp("print") / study.name
    study_dir.mkdir()
    make_real_calibration(study, study_dir)
    make_design(study, study_dir, study.design.response)
    optimum = make_optimum(study, study_dir)
    run_hertz(load_study(None, overrides=["hertz.bump_radius_points=12"]), study_dir / "hertz")
    seen: dict[str, Figure] = {}
    save = FigureOptions.save

    def record(self: FigureOptions, fig: Any, png_path: Path) -> list[Path]:
        seen[Path(png_path).name] = fig
        options = self if Path(png_path).stem in VECTOR_CHECKED else FigureOptions(("png",), self.dpi)
        return save(options, fig, png_path)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(FigureOptions, "save", record)
        result = build_report(
            study, study_dir, command_args="s.yaml --workspace ws", options=FigureOptions.parse("png,svg,pdf", DPI)
        )
    return SimpleNamespace(study=study, optimum=optimum, result=result, seen=seen)


def test_the_helper_makes_only_the_two_widths_and_finds_the_smallest_text() -> None:
    fig = printsize.new_figure("single", 2.0)
    assert tuple(fig.get_size_inches()) == (3.5, 2.0)
    assert printsize.new_figure("double", 99.0).get_size_inches()[1] == printsize.MAX_HEIGHT_IN
    with pytest.raises(ValueError, match="single, double"):
        printsize.new_figure("wide", 3.0)  # type: ignore[arg-type]  # the wrong width on purpose
    ax = fig.subplots()
    ax.set_title("title", fontsize=9)
    ax.text(0.5, 0.5, "tiny", fontsize=5)
    ax.text(0.5, 0.2, "hidden", fontsize=3, visible=False)  # invisible text does not count
    fig.draw_without_rendering()
    assert printsize.smallest_font_pt(fig) == 5


def test_a_printable_figure_keeps_the_print_scale_when_drawn_outside_it() -> None:
    """`printable` does not draw the figure (savefig does, outside the rc context): the ticks
    made at save time still have the print scale's label size and length (they copy the first
    tick, made under PRINT_RC)."""
    import io

    @printsize.printable
    def one_axes() -> Figure:
        fig = printsize.new_figure("single", 2.5)
        ax = fig.subplots()
        ax.plot([0.0, 1.0, 2.0], [1.0, 10.0, 100.0])  # nothing here touches a tick
        return fig

    fig = one_axes()
    fig.savefig(io.BytesIO(), format="png", dpi=50)  # the default rc here: 10 pt ticks, 3.5 pt long
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            ticks = axis.get_major_ticks()
            assert len(ticks) > 1
            assert {t.label1.get_fontsize() for t in ticks} == {printsize.PRINT_RC["xtick.labelsize"]}
            assert {t.tick1line.get_markersize() for t in axis.get_major_ticks()} == {
                printsize.PRINT_RC["xtick.major.size"]
            }
    assert printsize.smallest_font_pt(fig) >= printsize.MIN_FONT_PT


@pytest.mark.slow
def test_every_report_figure_is_one_or_two_columns_wide_with_text_of_7_pt_or_more(drawn: SimpleNamespace) -> None:
    seen = dict(drawn.seen)
    expected = {
        "calibration_surface.png",
        "sliding_time_series.png",
        "sliding_spectrum.png",
        "response_surface.png",
        "predicted_vs_actual.png",
        "residuals.png",
        "optimum.png",
        "wear_bars.png",
        "wear_map.png",
        "bump_wear_bumped.png",
        "hertz.png",
    }
    assert expected <= set(seen), f"figures not drawn by the report: {sorted(expected - set(seen))}"
    d = np.linspace(0.0, 0.2, 20)  # the bending curves need engine runs: drawn here directly
    seen["calibration_force_deflection.png"] = fg.force_deflection_figure(
        pd.DataFrame({"run": np.repeat(["a", "b"], 20), "deflection_mm": np.tile(d, 2), "force_N": np.tile(8 * d, 2)}),
        target_stiffness_N_per_m=8000.0,
    )
    for name, fig in seen.items():
        width, height = fig.get_size_inches()
        assert width in (printsize.SINGLE_COLUMN_IN, printsize.DOUBLE_COLUMN_IN), f"{name}: {width} in wide"
        assert height <= printsize.MAX_HEIGHT_IN, f"{name}: {height} in high"
        texts = list(printsize.texts(fig))
        assert texts, f"{name}: no text at all"
        small = [(t.get_text(), t.get_fontsize()) for t in texts if t.get_fontsize() < printsize.MIN_FONT_PT]
        assert not small, f"{name}: text under {printsize.MIN_FONT_PT:g} pt: {small[:5]}"


@pytest.mark.slow
def test_the_response_surfaces_are_redrawn_in_every_format_at_the_dpi(drawn: SimpleNamespace) -> None:
    """The calibration surface and the design's Fig. 10, predicted-vs-actual and residuals are
    refitted from the study folder and drawn as PNG, SVG and PDF at --dpi (PNG pixels = inches x
    dpi, not the producers' 120 dpi copies), with human labels and panel letters."""
    result = drawn.result
    sizes_in = {
        "calibration_surface": (3.5, 4.4),
        "response_surface": (7.0, 3.6),
        "predicted_vs_actual": (3.5, 3.5),
        "residuals": (7.0, 2.7),
    }  # the builders' print sizes (one or two columns wide, bionic.report.printsize)
    assert set(sizes_in) == set(VECTOR_CHECKED)
    for stem, (width_in, height_in) in sizes_in.items():
        png = result.report_dir / f"{stem}.png"
        assert imread(png).shape[:2] == (pytest.approx(height_in * DPI, abs=2), pytest.approx(width_in * DPI, abs=2))
        svg = (result.report_dir / f"{stem}.svg").read_text()
        assert svg.lstrip().startswith(("<?xml", "<svg")) and "<text" in svg
        assert (result.report_dir / f"{stem}.pdf").read_bytes().startswith(b"%PDF")
        assert {f"{stem}.png", f"{stem}.svg", f"{stem}.pdf"} <= set(result.files)
    svg = (result.report_dir / "calibration_surface.svg").read_text()
    assert "Bond normal stiffness k_n (10¹² N/m³)" in svg and "Equivalent elastic modulus E_eq (GPa)" in svg
    assert "target 1.814 GPa" in svg and "solution: k_n" in svg
    svg = (result.report_dir / "response_surface.svg").read_text()
    assert "Bump diameter D (mm)" in svg and "(a)" in svg and "(b)" in svg
    assert all(f"({c})" in (result.report_dir / "residuals.svg").read_text() for c in "abc")
    sections = {s.key: s for s in result.sections}
    assert not any("copied as" in n for key in ("calibration", "response_surface") for n in sections[key].notes)
    # the refit is the surface the optimize step chose: its R^2 as optimum.json records it
    stats = drawn.optimum["statistics"]
    title = f"{drawn.optimum['model']}: R² {stats['r2']:.4f}, adj. {stats['adj_r2']:.4f}"
    assert title in (result.report_dir / "predicted_vs_actual.svg").read_text()
