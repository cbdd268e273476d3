"""The wear-stages section's figures (report/sections/wear_stages.py): the bump-height map and the
contact pressure / patch area against time, drawn from tables shaped like the workflow's
bump_heights.csv and wear_stages.csv (values chosen here, so each check has a known answer)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from bionic.report.sections.wear_stages import bump_height_map_figure, contact_time_figure


def _heights() -> pd.DataFrame:
    worn = np.array([0.0, 0.05, 0.11, 0.0])
    full = 1.4875
    return pd.DataFrame(
        {
            "bump": range(4),
            "x_mm": [-4.0, 0.0, 4.0, 8.0],
            "y_mm": [0.0, 3.0, 0.0, 3.0],
            "height_left_mm": full - worn,
            "worn_depth_mm": worn,
            "plateau_radius_mm": [0.0, 0.38, 0.56, 0.0],
        }
    )


def test_the_bump_map_colours_each_bump_by_its_worn_depth_and_outlines_the_worn_ones() -> None:
    fig = bump_height_map_figure(_heights(), 2.975)
    ax = fig.axes[0]
    (discs,) = ax.collections
    np.testing.assert_allclose(discs.get_array(), [0.0, 50.0, 110.0, 0.0])  # um
    assert discs.get_clim() == (0.0, 110.0)
    edges = discs.get_edgecolor()
    assert (edges[1] == edges[2]).all() and not (edges[0] == edges[1]).all()  # worn outlined, unworn grey
    assert "2 of 4 bumps worn" in ax.get_title() and "1.38-1.44 of 1.49 mm" in ax.get_title()
    assert ax.get_xlim()[0] <= -4.0 - 1.4875 and ax.get_xlim()[1] >= 8.0 + 1.4875


def test_an_unworn_plate_draws_without_a_height_range() -> None:
    heights = _heights().assign(worn_depth_mm=0.0, height_left_mm=1.4875)
    ax = bump_height_map_figure(heights, 2.975).axes[0]
    assert "0 of 4 bumps worn" in ax.get_title() and "height left" not in ax.get_title()


def test_contact_figure_draws_one_point_per_stage_and_plate_not_per_mechanism() -> None:
    rows = []
    for stage, time_h, pressure, area in ((1, 0.17, 4.24, 0.026), (2, 21.3, 2.44, 0.053), (3, 240.0, 1.77, 0.069)):
        for mechanism in ("archard", "pressure_power"):  # the same run's columns, twice
            rows.append((stage, time_h, "bumped", mechanism, pressure, area))
            rows.append((stage, time_h, "smooth", mechanism, 0.30, 1.72))
    table = pd.DataFrame(
        rows,
        columns=["stage", "time_h", "plate", "mechanism", "contact_pressure_mean_MPa", "patch_area_mean_mm2"],
    )
    pressure_ax, area_ax = contact_time_figure(table).axes[:2]
    bumped_p, smooth_p = pressure_ax.get_lines()
    np.testing.assert_allclose(bumped_p.get_xdata(), [0.17, 21.3, 240.0])
    np.testing.assert_allclose(bumped_p.get_ydata(), [4.24, 2.44, 1.77])
    np.testing.assert_allclose(smooth_p.get_ydata(), [0.30, 0.30, 0.30])
    np.testing.assert_allclose(area_ax.get_lines()[0].get_ydata(), [0.026, 0.053, 0.069])
    assert pressure_ax.get_xscale() == "log"
