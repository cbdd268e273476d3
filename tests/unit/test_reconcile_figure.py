"""The reconcile figure (measured vs predicted) at print size: 7 in wide (the report's double
column, report/printsize.py), every text >= 7 pt, for one response and for several."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from bionic.reconcile.report import _measured_vs_predicted_figure
from bionic.report.printsize import DOUBLE_COLUMN_IN, MIN_FONT_PT, smallest_font_pt


@pytest.mark.parametrize("names", [["bending_modulus_Pa"], ["bending_modulus_Pa", "mass_loss_mg", "normal_force_N"]])
def test_the_reconcile_figure_prints_at_seven_inches_with_readable_text(names: list[str]) -> None:
    n = 4
    rows = pd.DataFrame(
        {
            "response": np.repeat(names, n),
            "measured": np.tile(np.linspace(1.0, 2.0, n), len(names)),
            "u": 0.05,
            "base": np.tile(np.linspace(1.1, 2.2, n), len(names)),
            "after": np.tile(np.linspace(1.0, 2.05, n), len(names)),
            "wall_mm": np.tile([0.5, 0.7, 0.9, 1.1], len(names)),
        }
    )
    trends = [{"condition": "wall_mm", "range": [0.5, 1.1], "p_value": 0.01}]
    fig = _measured_vs_predicted_figure(rows, names, "Measured vs predicted " * 6, trends)
    width_in, height_in = fig.get_size_inches()
    assert width_in == pytest.approx(DOUBLE_COLUMN_IN) and height_in < 8.5
    assert smallest_font_pt(fig) >= MIN_FONT_PT
    assert len(fig.axes) == 2 * len(names)
