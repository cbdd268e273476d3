"""`bionic hertz`: the sweep, its files, its scaling laws and the command line."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest

from bionic.app import main
from bionic.commands.envelope import flatten
from bionic.study import load_study
from bionic.workflows.hertz import HertzInputs, hertz_table, run_hertz, summarize

POINTS = ["--set", "hertz.bump_radius_points=12"]


def _table(*overrides: str) -> tuple[pd.DataFrame, HertzInputs]:
    study = load_study(None, overrides=["hertz.bump_radius_points=12", *overrides])
    inputs = HertzInputs.from_study(study)
    return hertz_table(inputs), inputs


def test_inputs_come_from_the_study_in_si() -> None:
    study = load_study(None, overrides=["stalk.outer_diameter_mm=6.0", "hertz.stalk_contact_length_mm=40"])
    inputs = HertzInputs.from_study(study)
    assert inputs.stalk_radius_m == pytest.approx(3.0e-3, rel=1e-12)
    assert inputs.stalk_length_m == pytest.approx(0.04, rel=1e-12)
    assert inputs.bump_radii_m[0] == pytest.approx(study.hertz.bump_radius_min_mm * 1e-3, rel=1e-12)
    assert inputs.bump_radii_m[-1] == pytest.approx(study.hertz.bump_radius_max_mm * 1e-3, rel=1e-12)


def test_bump_areas_grow_with_radius_and_stay_below_the_flat_plate() -> None:
    table, _ = _table()
    for body in ("stalk", "grain"):
        area = table[f"{body}_bump_area_mm2"]
        assert area.is_monotonic_increasing and (area.diff().dropna() > 0).all()
        assert (area < table[f"{body}_flat_area_mm2"]).all()
        assert table[f"{body}_bump_p0_MPa"].is_monotonic_decreasing
        # the Hamrock-Brewe cross-check stays within 2 % over the sweep (B/A <= 6 here)
        dev = (table[f"{body}_bump_area_hamrock_brewe_mm2"] / area - 1).abs()
        assert dev.max() < 0.02


def test_grain_ratio_depends_on_geometry_only() -> None:
    """Both grain areas scale as (Q/E*)^(2/3): their ratio is independent of load and modulus (1e-9)."""
    base, _ = _table()
    other, _ = _table("hertz.load_N=3.0", "hertz.grain_youngs_modulus_Pa=1.0e9")
    assert (other["grain_bump_area_ratio"] / base["grain_bump_area_ratio"] - 1).abs().max() < 1e-9
    scale = (3.0 / 0.5) ** (2 / 3)  # E* changes too; check the area scaling with load alone
    loaded, _ = _table("hertz.load_N=3.0")
    assert (loaded["grain_bump_area_mm2"] / base["grain_bump_area_mm2"] / scale - 1).abs().max() < 1e-9


def test_stalk_ratio_scales_with_load_to_the_one_sixth() -> None:
    """Line area ~ Q^(1/2), point area ~ Q^(2/3): the bump/flat ratio grows as Q^(1/6) (1e-9)."""
    base, _ = _table()
    loaded, _ = _table("hertz.load_N=4.0")
    expected = (4.0 / 0.5) ** (1 / 6)
    assert (loaded["stalk_bump_area_ratio"] / base["stalk_bump_area_ratio"] / expected - 1).abs().max() < 1e-9


def test_stalk_ratio_scales_with_contact_length_to_minus_one_half() -> None:
    """Only the line contact depends on L (area ~ L^(1/2)): L / 4 doubles the bump/flat ratio (1e-9)."""
    base, _ = _table()
    short, _ = _table("hertz.stalk_contact_length_mm=12.5")
    assert (short["stalk_bump_area_ratio"] / base["stalk_bump_area_ratio"] / 2.0 - 1).abs().max() < 1e-9
    assert (short["stalk_bump_area_mm2"] / base["stalk_bump_area_mm2"] - 1).abs().max() < 1e-12


def test_summary_states_the_trend_and_the_paper_readings() -> None:
    table, inputs = _table()
    summary = summarize(table, inputs)
    assert summary["stalk"]["bump_area_trend_with_radius"] == "increasing"
    assert summary["grain"]["bump_area_trend_with_radius"] == "increasing"
    readings = {r["reading"]: r for r in summary["readings"]}
    assert readings["literal"]["gives_decrease"] is False
    assert readings["endpoints"]["gives_decrease"] is True
    grain = summary["grain"]
    assert grain["change_flat_to_bump_at_max_pct"] == pytest.approx(
        100 * (table["grain_bump_area_mm2"].iloc[-1] / table["grain_flat_area_mm2"].iloc[0] - 1), rel=1e-12
    )
    assert summary["paper"]["stalk"]["change_pct"] == -50.0


def test_run_writes_csv_png_json(tmp_path: Path) -> None:
    study = load_study(None, overrides=["hertz.bump_radius_points=12"])
    result = run_hertz(study, tmp_path / "hertz")
    assert set(result.files) == {"csv", "png", "json"}
    csv = pd.read_csv(result.files["csv"])
    assert len(csv) == 12 and "bump_radius_mm" in csv and "stalk_bump_p0_MPa" in csv
    assert csv["stalk_bump_area_mm2"].to_numpy() == pytest.approx(
        result.table["stalk_bump_area_mm2"].to_numpy(), rel=1e-9
    )
    assert result.files["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads(result.files["json"].read_text())
    assert data["files"]["csv"] == str(result.files["csv"])
    assert not list((tmp_path / "hertz").glob(".*tmp"))  # no temp files left behind


def test_cli_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["hertz", "--json", "--workspace", str(tmp_path), *POINTS])
    out, _ = capsys.readouterr()
    assert code == 0
    data = flatten(json.loads(out))
    for key in ("csv", "png", "json"):
        assert Path(data["files"][key]).is_file()
        assert Path(data["files"][key]).parent == (tmp_path / "paper-default" / "hertz").resolve()
    assert math.isfinite(data["stalk"]["flat_area_mm2"]) and data["grain"]["ratio_bump_at_max_to_flat"] < 1


def test_cli_human_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["hertz", "--workspace", str(tmp_path), *POINTS])
    out, _ = capsys.readouterr()
    assert code == 0 and "stalk: flat plate A =" in out and "endpoints" in out and "hertz.png" in out


@pytest.mark.parametrize(
    "override, words",
    [
        ("hertz.bump_radius_min_mm=-1", ["hertz.bump_radius_min_mm", "-1", "greater than 0"]),
        ("hertz.grain_semi_axes_mm=[1, 2, 3]", ["hertz.grain_semi_axes_mm", "a >= b >= c"]),
        ("hertz.grain_semi_axes_mm=[3, 1, -1]", ["hertz.grain_semi_axes_mm", "> 0"]),
        ("stalk.outer_diameter_mm=-5", ["stalk.outer_diameter_mm", "greater than 0"]),
        ("hertz.bump_radius_max_mm=0.05", ["hertz.bump_radius_min_mm", "bump_radius_max_mm"]),
        ("hertz.load_N=0", ["hertz.load_N", "greater than 0"]),
        ("hertz.grain_poisson_ratio=0.7", ["hertz.grain_poisson_ratio", "less than 0.5"]),
    ],
)
def test_cli_bad_input_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], override: str, words: list[str]
) -> None:
    code = main(["hertz", "--workspace", str(tmp_path), "--set", override])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    for word in words:
        assert word in err
    assert not (tmp_path / "paper-default" / "hertz" / "hertz.csv").exists()


def test_paper_implied_inputs_reproduce_the_paper_numbers() -> None:
    """Feeding the implied inputs back gives the paper's four areas (1e-6): the inversion is right."""
    from bionic.geometry import hertz as hz
    from bionic.workflows.hertz import PAPER_FIG7, paper_implied_inputs

    _, inputs = _table()
    implied = paper_implied_inputs(inputs)
    axes = tuple(v * 1e-3 for v in implied["grain_semi_axes_mm"])
    flat = hz.ellipsoid_on_flat(inputs.load_N, axes, inputs.grain_E_eq_Pa).area_m2
    bump = hz.ellipsoid_on_sphere(inputs.load_N, axes, 10e-3, inputs.grain_E_eq_Pa).area_m2
    assert bump / flat == pytest.approx(0.0783 / 0.0983, rel=1e-6)
    q = implied["stalk_load_over_modulus_m2"] * inputs.stalk_E_eq_Pa  # same E*, scaled load
    length = implied["stalk_contact_length_mm"] * 1e-3
    line = hz.cylinder_on_flat(q, inputs.stalk_radius_m, length, inputs.stalk_E_eq_Pa)
    ell = hz.cylinder_on_sphere(q, inputs.stalk_radius_m, 10e-3, inputs.stalk_E_eq_Pa)
    assert line.area_m2 * 1e6 == pytest.approx(PAPER_FIG7["stalk"]["area_at_0_mm2"], rel=1e-6)
    assert ell.area_m2 * 1e6 == pytest.approx(PAPER_FIG7["stalk"]["area_at_10_mm2"], rel=1e-6)
