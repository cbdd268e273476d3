"""`bionic optimize` on CSV files: the Design-Expert-like report, optimum.json, plots, --json,
study results with a smooth baseline, several responses, and one-line errors for bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_rsm import MONTGOMERY  # noqa: E402  (tests/unit is on sys.path under pytest's rootdir)

from bionic import doe
from bionic.app import main
from bionic.commands.envelope import flatten
from bionic.errors import DesignError
from bionic.files import json_plain
from bionic.study import load_study
from bionic.workflows import optimize as flow


def run_cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def chem_csv(tmp_path: Path) -> Path:
    path = tmp_path / "chem.csv"
    MONTGOMERY.to_csv(path, index=False)
    return path


def _paper_like_results(tmp_path: Path, seed: int = 0) -> Path:
    """A results.csv as `bionic doe` writes it: 14-run face CCD + the smooth baseline."""
    table = doe.design_table([doe.Factor("D", 2.0, 4.0), doe.Factor("S", 1.0, 3.0)], "ccd", center_points=6)
    rng = np.random.default_rng(seed)
    a, b = table["coded_D"], table["coded_S"]
    table["normal_force_total_mean_N"] = 0.20 - 0.03 * a + 0.04 * b + 0.02 * a * a + rng.normal(0, 0.002, len(table))
    table["contacts_mean"] = 5 + 2 * a - b + rng.normal(0, 0.05, len(table))
    table["point_type"] = table["point_type"].astype(str)
    base = {"point_type": "baseline", "normal_force_total_mean_N": 0.5047, "contacts_mean": 9.0}
    table = pd.concat([table, pd.DataFrame([base])], ignore_index=True)
    path = tmp_path / "results.csv"
    table.to_csv(path, index=False)
    return path


def test_optimize_csv_prints_design_expert_report_and_writes_everything(
    capsys: pytest.CaptureFixture[str], chem_csv: Path, tmp_path: Path
) -> None:
    out_dir = tmp_path / "out"
    code, out, err = run_cli(
        capsys,
        "optimize",
        "--data",
        str(chem_csv),
        "--factors",
        "time_min,temp_F",
        "--response",
        "yield_pct",
        "--goal",
        "max",
        "--range",
        "time_min=80:90",
        "--range",
        "temp_F=170:180",
        "--out",
        str(out_dir),
    )
    assert code == 0, err
    for heading in (
        "Fit summary: sequential model sums of squares",
        "Lack-of-fit tests",
        "Model summary statistics",
        "Suggested model: quadratic",
        "ANOVA for the quadratic model",
        "Coefficients in coded units",
        "Final equation in natural units",
        "Optimum (max)",
        "Stationary point",
        "a maximum",
    ):
        assert heading in out, heading
    assert "Cubic vs Quadratic" in out and "Aliased" in out
    optimum = json.loads((out_dir / "optimum.json").read_text())
    assert optimum["goal"] == "max"
    assert optimum["x"]["time_min"] == pytest.approx(86.95, abs=0.01)
    assert optimum["x"]["temp_F"] == pytest.approx(176.53, abs=0.01)
    assert optimum["predicted"] == pytest.approx(80.21, abs=0.005)
    lo, hi = optimum["interval"]
    assert lo < optimum["predicted"] < hi
    assert optimum["on_edge"] is False
    for name in (
        "response_surface.png",
        "predicted_vs_actual.png",
        "residuals.png",
        "anova.csv",
        "coefficients_coded.csv",
        "coefficients_natural.csv",
        "fit_summary_sequential.csv",
        "fit_summary_lack_of_fit.csv",
        "fit_summary_models.csv",
        "diagnostics.csv",
        "fit_report.txt",
    ):
        path = out_dir / name
        assert path.is_file() and path.stat().st_size > 0, name
    assert (out_dir / "response_surface.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    anova = pd.read_csv(out_dir / "anova.csv")
    assert list(anova["source"])[:2] == ["Model", "A"]
    assert not list(tmp_path.rglob(".*.tmp"))  # atomic writes leave no temporary files


def test_optimize_json_is_one_object_with_headline_numbers_and_paths(
    capsys: pytest.CaptureFixture[str], chem_csv: Path, tmp_path: Path
) -> None:
    code, out, _ = run_cli(
        capsys,
        "optimize",
        "--data",
        str(chem_csv),
        "--factors",
        "time_min,temp_F",
        "--response",
        "yield_pct",
        "--goal",
        "max",
        "--out",
        str(tmp_path / "o"),
        "--json",
    )
    assert code == 0
    envelope = json.loads(out)
    assert envelope["command"] == "optimize" and envelope["ok"] is True and envelope["headline"]["model"] == "quadratic"
    payload = flatten(envelope)
    assert payload["model"] == "quadratic" and payload["r2"] == pytest.approx(0.98277, abs=1e-5)
    assert payload["stationary_point"]["kind"] == "maximum"
    for key, path in payload["files"].items():
        assert Path(path).is_file(), key
    assert set(payload["files"]) >= {
        "optimum_json",
        "response_surface_png",
        "predicted_vs_actual_png",
        "residuals_png",
        "anova",
    }


def test_study_style_results_with_baseline_edge_optimum_and_warnings(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """... and, analysed as the quick study's own design (its D and S ranges), the edge optimum's
    next region is in optimum.json and the text report, each written once (not rewritten)."""
    path = _paper_like_results(tmp_path)
    goals = flow.parse_goals("min", None, 1)
    request = flow.csv_request(
        path, ["D", "S"], ["normal_force_total_mean_N"], goals, {"D": (2.0, 4.0), "S": (1.0, 3.0)}
    )
    written: list[str] = []
    for name, path_arg in (("write_json", 1), ("atomic_write_text", 0)):  # every write of optimum.json / the text
        real = getattr(flow, name)
        monkeypatch.setattr(
            flow, name, lambda *a, _r=real, _i=path_arg, **k: written.append(Path(a[_i]).name) or _r(*a, **k)
        )
    report = flow.analyze(request, tmp_path / "out", study=load_study(None, profile="quick"))
    assert written.count("optimum.json") == 1 and written.count(flow.REPORT_TXT) == 1, written
    assert report.next_region is not None and report.files["next_region_yaml"].is_file()
    a = report.primary
    assert len(a.surface.data) == 14  # the baseline row is the reference, not data
    assert a.baseline == pytest.approx(0.5047)
    assert a.optimum.on_edge and a.optimum.edge.get("S") == "low"
    assert a.change_vs_baseline_percent == pytest.approx(100 * (a.optimum.predicted - 0.5047) / 0.5047)
    assert any("A^3 = A" in w for w in a.warnings)  # the paper's cubic terms are aliased here
    text = flow.render_text(report)
    assert "on the edge of the region: YES - S at its low limit" in text
    assert "smooth plate (baseline)" in text
    saved = json.loads((tmp_path / "out" / "optimum.json").read_text())
    assert saved["change_vs_baseline_percent"] == pytest.approx(a.change_vs_baseline_percent)
    assert "Next design region" in text and "S 1-3 -> " in text
    assert saved["files"]["next_region_yaml"].endswith("next_region.yaml")


@pytest.mark.slow
def test_target_goal_and_backward_elimination(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = _paper_like_results(tmp_path)
    code, out, err = run_cli(
        capsys,
        "optimize",
        "--data",
        str(path),
        "--factors",
        "D,S",
        "--response",
        "normal_force_total_mean_N",
        "--goal",
        "target:0.2",
        "--backward",
        "--out",
        str(tmp_path / "t"),
        "--json",
    )
    assert code == 0, err
    payload = flatten(json.loads(out))
    assert payload["predicted"] == pytest.approx(0.2, abs=1e-9)
    assert "backward" in payload["model"]
    code, out, err = run_cli(
        capsys,
        "optimize",
        "--data",
        str(path),
        "--factors",
        "D,S",
        "--response",
        "normal_force_total_mean_N",
        "--goal",
        "target",
        "--target",
        "0.25",
        "--out",
        str(tmp_path / "t2"),
        "--json",
    )
    assert code == 0, err
    assert flatten(json.loads(out))["predicted"] == pytest.approx(0.25, abs=1e-9)


@pytest.mark.slow
def test_two_responses_desirability(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = _paper_like_results(tmp_path)
    code, out, err = run_cli(
        capsys,
        "optimize",
        "--data",
        str(path),
        "--factors",
        "D,S",
        "--response",
        "normal_force_total_mean_N,contacts_mean",
        "--goal",
        "min,max",
        "--out",
        str(tmp_path / "d"),
        "--json",
    )
    assert code == 0, err
    payload = flatten(json.loads(out))
    assert 0 < payload["desirability"]["desirability"] <= 1
    assert (tmp_path / "d" / "contacts_mean_anova.csv").is_file()
    saved = json.loads((tmp_path / "d" / "optimum.json").read_text())
    assert saved["goal"] == "desirability" and set(saved["responses"]) == {"normal_force_total_mean_N", "contacts_mean"}


def test_study_without_results_says_run_doe_first(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run_cli(capsys, "optimize", "--workspace", str(tmp_path / "ws"))
    assert code == 2
    assert "results.csv: no such file (run `bionic doe STUDY` first, or give --data FILE)" in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "edit,args,message",
    [
        (None, ["--response", "nope"], "column 'nope' is missing from the data"),
        ("text", [], "column 'yield_pct', data row 3: the cell = 'n/a' is not a finite number"),
        ("few", ["--model", "quadratic"], "model quadratic has 6 terms but the data have 4 runs"),
        ("one-level", [], "factor 'temp_F' has one level (175) in the data"),
        (None, ["--model", "cubic"], "model cubic is aliased in this design"),
        (None, ["--goal", "best"], "--goal: goal = 'best': allowed are min, max, target:VALUE"),
        (None, ["--goal", "target"], "--goal target: give the value with --target VALUE"),
        (None, ["--range", "time_min=90:80"], "--range 'time_min=90:80': LOW must be below HIGH"),
        (None, ["--model", "quartic"], "--model 'quartic': allowed are auto, linear"),
    ],
)
def test_bad_input_is_one_line_error(capsys: pytest.CaptureFixture[str], tmp_path: Path, edit, args, message) -> None:
    data = MONTGOMERY.copy()
    if edit == "text":
        data = data.astype({"yield_pct": object})
        data.loc[2, "yield_pct"] = "n/a"
    elif edit == "few":
        data = data.iloc[[0, 1, 2, 3]]
    elif edit == "one-level":
        data = data.assign(temp_F=175.0)
    path = tmp_path / "bad.csv"
    data.to_csv(path, index=False)
    base = [
        "optimize",
        "--data",
        str(path),
        "--factors",
        "time_min,temp_F",
        "--response",
        "yield_pct",
        "--out",
        str(tmp_path / "o"),
    ]
    if "--response" in args:
        base = base[:5] + base[7:]
    code, out, err = run_cli(capsys, *base, *args)
    assert code == 2, (out, err)
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o" / "optimum.json").exists()


def test_unreadable_csv(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "empty.csv"
    path.write_text("")
    code, _, err = run_cli(capsys, "optimize", "--data", str(path), "--factors", "a,b", "--response", "y")
    assert code == 2 and "not a readable CSV table" in err


def test_unit_of_study_fields() -> None:
    assert flow.unit_of("plate.bump_diameter_mm") == "mm"
    assert flow.unit_of("stalk.bond_normal_stiffness_N_per_m3") == "N/m3"
    assert flow.unit_of("sliding.strokes") == ""


def test_json_plain_has_no_nan() -> None:
    cleaned = json_plain({"a": float("nan"), "b": [np.float64(1.5), math.inf], "c": Path("/x")})
    assert cleaned == {"a": None, "b": [1.5, None], "c": "/x"}
    json.dumps(cleaned, allow_nan=False)


@pytest.mark.slow
def test_insignificant_model_is_flagged(tmp_path: Path) -> None:
    """Constant load, total normal force: the factors explain nothing and the report says so."""
    table = doe.design_table([doe.Factor("D", 2.0, 4.0), doe.Factor("S", 1.0, 3.0)], "ccd", center_points=6)
    table["y"] = 0.5096 + np.random.default_rng(4).normal(0, 1e-5, len(table))
    request = flow.OptimizeRequest(table, ["D", "S"], ["y"], ["min"], {"D": (2.0, 4.0), "S": (1.0, 3.0)})
    report = flow.analyze(request, tmp_path)
    assert any("the model is not significant" in w for w in report.primary.warnings)


# ------------------------------------------------------------------ flat responses (real numbers)
QUICK_STUDY = Path(__file__).parents[1] / "fixtures" / "quick_study_results.csv"  # the quick study's results.csv


def _quick_design() -> pd.DataFrame:
    table = pd.read_csv(QUICK_STUDY)
    return table[table["point_type"] != "baseline"].reset_index(drop=True)


def test_flat_response_of_the_quick_study_is_refused_with_its_numbers(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Constant load: the total normal force spreads 0.37 % across the design, as much as the
    centre replicates scatter; optimising it would optimise noise."""
    code, out, err = run_cli(
        capsys,
        "optimize",
        "--data",
        str(QUICK_STUDY),
        "--factors",
        "D,S",
        "--response",
        "normal_force_total_mean_N",
        "--out",
        str(tmp_path / "o"),
    )
    assert code == 2, (out, err)
    assert len(err.strip().splitlines()) == 1
    for words in (
        "response normal_force_total_mean_N is flat",
        "spans 0.506047 to 0.512082",
        "replicate scatter of s.d. 0.00164 (5 pure-error df)",
        "signal/noise 1.14",
        "F = 1.5, p = 0.34 >= 0.05",
        "less than 1 % of its mean",
        "normal_force_per_patch_mean_N (13.9)",
        "--allow-flat",
    ):
        assert words in err, words
    assert not (tmp_path / "o" / "optimum.json").exists()


@pytest.mark.slow
def test_allow_flat_analyses_it_and_says_so_first(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, err = run_cli(
        capsys,
        "optimize",
        "--data",
        str(QUICK_STUDY),
        "--factors",
        "D,S",
        "--response",
        "normal_force_total_mean_N",
        "--allow-flat",
        "--out",
        str(tmp_path / "o"),
        "--json",
    )
    assert code == 0, err
    payload = flatten(json.loads(out))
    assert payload["flat_responses"] == ["normal_force_total_mean_N"]
    assert payload["signal"]["flat"] is True and payload["signal"]["p"] > 0.05
    assert payload["warnings"][0].startswith("normal_force_total_mean_N is flat")
    assert "Signal vs scatter: FLAT" in (tmp_path / "o" / "fit_report.txt").read_text()


@pytest.mark.slow
def test_moving_response_of_the_quick_study_is_optimised(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, err = run_cli(
        capsys,
        "optimize",
        "--data",
        str(QUICK_STUDY),
        "--factors",
        "D,S",
        "--response",
        "normal_force_per_patch_mean_N",
        "--out",
        str(tmp_path / "o"),
        "--json",
    )
    assert code == 0, err
    payload = flatten(json.loads(out))
    assert payload["flat_responses"] == []
    signal = payload["signal"]
    assert signal["flat"] is False and signal["p"] < 1e-4
    assert signal["signal_to_noise"] == pytest.approx(13.9, abs=0.05)
    assert not any("is flat" in w for w in payload["warnings"])


def test_the_flat_rule_is_the_one_way_anova_of_the_design_points() -> None:
    """F and p agree with scipy's one-way ANOVA of the runs grouped by (D, S)."""
    from scipy import stats

    from bionic import rsm

    data = _quick_design()
    for response in ("normal_force_total_mean_N", "normal_force_per_patch_mean_N", "friction_coefficient"):
        groups = [g[response].to_numpy() for _, g in data.groupby(["D", "S"])]
        F, p = stats.f_oneway(*groups)
        signal = rsm.response_signal(data, ["D", "S"], response)
        assert signal.F == pytest.approx(F, rel=1e-9) and signal.p == pytest.approx(p, rel=1e-9)
        centre = data.loc[data["point_type"] == "center", response]
        assert signal.scatter_sd == pytest.approx(centre.std(ddof=1), rel=1e-9)  # one replicated point
        assert signal.within_scatter == (p >= rsm.FLAT_P)
    assert rsm.response_signal(data, ["D", "S"], "friction_coefficient").flat  # p = 0.21: also noise here


def test_without_replicates_the_relative_spread_decides() -> None:
    from bionic import rsm

    data = _quick_design()
    single = data.drop(index=data.index[data["point_type"] == "center"][1:]).reset_index(drop=True)
    total = rsm.response_signal(single, ["D", "S"], "normal_force_total_mean_N")
    patch = rsm.response_signal(single, ["D", "S"], "normal_force_per_patch_mean_N")
    assert total.scatter_df == 0 and not total.has_scatter
    assert total.relative_spread < rsm.FLAT_RELATIVE_SPREAD and total.flat
    assert patch.relative_spread > 0.1 and not patch.flat


def test_a_response_moving_less_than_one_percent_is_flat_even_when_its_replicates_agree() -> None:
    """Engine numbers of a reduced design (2x2 factorial + 2 centre runs, 20 mm stalk, 2 strokes):
    the two centre seeds agree to 5e-6 N, so the F test calls the 0.4 % range of the total force
    real; the floor does not (a short window biases each geometry a little).  The force per patch
    of the same runs moves by 35 %."""
    from bionic import rsm

    data = pd.DataFrame(
        {
            "D": [2.0, 4.0, 2.0, 4.0, 3.0, 3.0],
            "S": [1.0, 1.0, 3.0, 3.0, 2.0, 2.0],
            "total": [0.5043205115, 0.5035091466, 0.502272929, 0.5043243075, 0.5037016256, 0.5037063132],
            "per_patch": [0.1361106194, 0.150477188, 0.1739937973, 0.3086672624, 0.1629866715, 0.1642449901],
        }
    )
    total, patch = (rsm.response_signal(data, ["D", "S"], r) for r in ("total", "per_patch"))
    assert total.p < 0.05 and not total.within_scatter  # the F test alone would optimise it
    assert total.below_floor and total.flat and total.relative_spread == pytest.approx(0.0015, abs=5e-5)
    assert not patch.flat and patch.relative_spread > 0.3


def test_columns_set_by_the_factors_are_not_offered_as_responses() -> None:
    from bionic import rsm

    moving = [s.response for s in rsm.moving_responses(_quick_design(), ["D", "S"], ["run", "std_order", "seed"])]
    assert "normal_force_per_patch_mean_N" in moving and "contact_patches_mean" in moving
    for setting in ("n_bumps", "bump_diameter_m", "bump_pitch_m", "mesh_triangles", "coded_D"):
        assert setting not in moving, setting
    assert "normal_force_total_mean_N" not in moving and "friction_coefficient" not in moving


@pytest.mark.slow
def test_a_study_analysis_reports_a_flat_response_instead_of_failing(tmp_path: Path) -> None:
    data = _quick_design()
    request = flow.OptimizeRequest(
        data, ["D", "S"], ["normal_force_total_mean_N"], ["min"], {"D": (2.0, 4.0), "S": (1.0, 3.0)}
    )  # on_flat="report", as the study runs it
    report = flow.analyze(request, tmp_path)
    assert report.flat_responses == ["normal_force_total_mean_N"]
    assert json.loads((tmp_path / "optimum.json").read_text())["flat_responses"] == ["normal_force_total_mean_N"]
    with pytest.raises(DesignError, match="is flat"):
        flow.analyze(
            flow.OptimizeRequest(data, ["D", "S"], ["normal_force_total_mean_N"], ["min"], on_flat="refuse"),
            tmp_path / "refused",
        )


def test_the_study_default_response_moves_on_the_quick_study() -> None:
    from bionic import rsm
    from bionic.study.design import DesignSection

    response = DesignSection().response
    signal = rsm.response_signal(_quick_design(), ["D", "S"], response)
    assert not signal.flat and signal.signal_to_noise > 10


def test_a_mechanisms_parameter_scan_is_not_suggested_as_a_response() -> None:
    """The wear-mechanism curve columns (a parameter scan per run) never crowd the responses that
    move out of the refusal's list."""
    from bionic.metrics.mechanisms import curve_columns
    from bionic.workflows import optimize as flow

    data = _quick_design()
    scan = curve_columns()
    moving_scan = {name: data["normal_force_per_patch_mean_N"] * (10.0 + k) for k, name in enumerate(scan)}
    data = pd.concat([data, pd.DataFrame(moving_scan)], axis=1)  # strongly moving columns, as the real curves are
    request = flow.OptimizeRequest(data, ["D", "S"], ["normal_force_total_mean_N"], ["min"])
    moving = [s.response for s in flow.moving_responses(request)]
    assert moving and not set(moving) & set(scan)
    assert "normal_force_per_patch_mean_N" in moving[:5]
