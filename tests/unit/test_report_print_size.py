"""Every figure `bionic report` makes is print-ready: one or two journal columns wide (3.5 or
7 in) and no text under 7 pt at that size, walked over the matplotlib Figure's text artists of a
whole synthetic study's report (the figures are caught as the report saves them)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure
from test_report_workflow import make_design, make_optimum, make_real_calibration, study_of

from bionic.report import figures as fg
from bionic.report import printsize
from bionic.report.output import FigureOptions
from bionic.study import load_study
from bionic.workflows.hertz import run_hertz
from bionic.workflows.report import build_report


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


@pytest.mark.slow
def test_every_report_figure_is_one_or_two_columns_wide_with_text_of_7_pt_or_more(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    study = study_of()
    study_dir = tmp_path / study.name
    study_dir.mkdir()
    make_real_calibration(study, study_dir)
    make_design(study, study_dir, study.design.response)
    make_optimum(study, study_dir)
    run_hertz(load_study(None, overrides=["hertz.bump_radius_points=12"]), study_dir / "hertz")
    seen: dict[str, Figure] = {}
    save = FigureOptions.save

    def record(self: FigureOptions, fig: Any, png_path: Path) -> list[Path]:
        seen[Path(png_path).name] = fig
        return save(self, fig, png_path)

    monkeypatch.setattr(FigureOptions, "save", record)
    build_report(study, study_dir, command_args="s.yaml --workspace ws")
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
