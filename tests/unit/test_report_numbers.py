"""The page's numbers and words: significant digits and display units, Markdown as HTML, the
saturation flag of a model the data cannot test, the aliasing explained once, the printed
width of a PNG."""

from __future__ import annotations

import io
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from bionic import rsm
from bionic.report import markdown, numbers, printsize, wording
from bionic.report.html import png_width_in
from bionic.report.model_check import check_model
from bionic.rsm.summary import ALIASING_WORDS, saturation


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (2.19962e-17, "2.2 × 10⁻¹⁷"),
        (0.002, "0.002"),
        (1811354168.249724, "1.811 × 10⁹"),
        (142.5, "142.5"),
        (0.0627712, "0.06277"),
        (-0.0627712, "-0.06277"),
        (103.84, "103.8"),
        (12.0, "12"),
        (12345.6, "12346"),
        (0.00012, "1.2 × 10⁻⁴"),
        (0.0, "0"),
        (7, "7"),
        ("17", "17"),
        ("0.00123456", "0.001235"),
        ("free text", "free text"),
        (math.nan, ""),
        (None, ""),
    ],
)
def test_significant_digits(value: object, text: str) -> None:
    assert numbers.sig(value) == text


def test_tables_show_display_units_by_column_and_by_named_row() -> None:
    columns = numbers.display_table(pd.DataFrame({"archard_volume_m3": [2.19962e-17], "stroke_m": [0.002]}))
    assert list(columns.columns) == ["Archard wear volume (simulated window) (mm³)", "Stroke (mm)"]
    assert list(columns.iloc[0]) == ["2.2 × 10⁻⁸", "2"]
    rows = numbers.display_table(
        pd.DataFrame(
            {
                "metric": ["vibration_amplitude_m", "mass_loss_mg", "hardness_Pa", "free text"],
                "smooth": [2.81e-5, 4.27, 2.0e9, 1.0],
            }
        )
    )
    assert list(rows["Metric"]) == [
        "Vibration amplitude of the stalk (mm)",
        "Mass loss over the test duration (mg)",
        "Plate hardness H (MPa)",
        "free text",
    ]
    assert list(rows["Smooth"]) == ["0.0281", "4.27", "2000", "1"]


def test_markdown_tables_become_html_tables_and_nothing_raw_passes() -> None:
    text = "# Title\n\n**Verdict: ok** with `K`\n\n| a | b |\n|---|---|\n| 1 | <script> |\n\n- one\n- two\n"
    out = markdown.to_html(text)
    assert "<h3>Title</h3>" in out and "<b>Verdict: ok</b>" in out and "<code>K</code>" in out
    assert "<table><thead><tr><th>a</th><th>b</th></tr></thead><tbody><tr><td>1</td><td>&lt;script&gt;</td>" in out
    assert "<ul><li>one</li><li>two</li></ul>" in out and "<script>" not in out and "|" not in out
    assert markdown.plain("the `mass_loss_mg` of **K**") == "the mass_loss_mg of K"


def _ccd(model: str, noise: float = 0.01) -> rsm.ResponseSurface:
    """A face-centred CCD of two factors (9 distinct points, 5 centre replicates)."""
    points = [(-1, -1), (1, -1), (-1, 1), (1, 1), (-1, 0), (1, 0), (0, -1), (0, 1)] + [(0, 0)] * 5
    x = np.array(points, float)
    rng = np.random.default_rng(4)
    y = 1 + 0.3 * x[:, 0] - 0.2 * x[:, 1] + 0.4 * x[:, 0] ** 2 + 0.1 * x[:, 0] ** 2 * x[:, 1]
    data = pd.DataFrame({"D": 3 + x[:, 0], "S": 2 + x[:, 1], "y_N": y + noise * rng.standard_normal(len(y))})
    return rsm.fit_response_surface(data, ["D", "S"], "y_N", model=model, ranges={"D": (2, 4), "S": (1, 3)})


def test_a_model_with_one_lack_of_fit_df_is_saturated_the_quadratic_is_not() -> None:
    cubic = saturation(_ccd("reduced-cubic"))
    assert (cubic.terms, cubic.distinct_points, cubic.lack_of_fit_df) == (8, 9, 1)
    assert cubic.saturated and "nearly saturated" in cubic.describe() and "lack-of-fit df 1" in cubic.describe()
    quadratic = saturation(_ccd("quadratic"))
    assert quadratic.lack_of_fit_df == 3 and not quadratic.saturated


def test_the_report_headlines_the_testable_model_of_a_saturated_fit() -> None:
    surface = _ccd("reduced-cubic")
    frame = surface.data.assign(point_type="factorial")
    optimum = surface.optimize("min")
    analysis = {
        "response": "y_N",
        "model": surface.model,
        "letters": surface.letters,
        "terms": surface.term_names,
        "coefficients_coded": dict(zip(surface.term_names, surface.params_coded.tolist())),
        "optimum": {"goal": "min", "x": optimum.x, "predicted": optimum.predicted, "interval": list(optimum.interval)},
    }

    factors = (SimpleNamespace(name="D", low=2.0, high=4.0), SimpleNamespace(name="S", low=1.0, high=3.0))
    study = SimpleNamespace(design=SimpleNamespace(factors=factors))  # the study's fields check_model reads
    check = check_model({"analyses": [analysis]}, frame, study, "y_N")  # type: ignore[arg-type]  # a stand-in study
    assert check is not None and check.flagged
    assert check.testable is not None and check.testable.model == "quadratic" and check.testable.lack_of_fit_df == 3
    words = check.headline()
    assert words.startswith("FLAGGED") and "largest model the data can test: quadratic" in words
    assert f"R² {check.testable.r2:.3f}" in words


def test_aliasing_is_explained_at_its_first_mention_only() -> None:
    first = ["warning: Cubic model is aliased: A^3 = A; B^3 = B", "other"]
    second = [f"wear-optimal: warning: Cubic model is aliased: A^3 = A; B^3 = B ({ALIASING_WORDS})"]
    wording.explain_aliases_once([first, second])
    assert first[0].endswith(f"({ALIASING_WORDS})") and first[1] == "other"
    assert second == ["wear-optimal: warning: Cubic model is aliased: A^3 = A; B^3 = B"]


def test_png_width_is_read_from_its_resolution() -> None:
    fig = printsize.new_figure("single", 2.0)
    fig.subplots().plot([0, 1], [0, 1])
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=150)
    assert png_width_in(buffer.getvalue()) == pytest.approx(3.5, abs=0.01)
    assert png_width_in(b"not a png") is None
