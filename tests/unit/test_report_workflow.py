"""`bionic report` on synthetic study folders laid out as the real commands write them.

The folders are made with the producers' own code wherever it needs no engine: `plan_design`
(design table), `sliding_spec` (the run folder's inputs: plate.stl, plate_triangles.csv,
sliding_setup.json), `bionic optimize`'s `analyze` on the synthetic results.csv (optimum.json,
response_surface.png, anova.csv ...), `run_hertz`, the calibration plots. Only what the engine
and its post-processing write (timeseries.csv, wear tables, metrics.json, done.json) is
synthetic: known signals, so the report's numbers can be checked against them.
"""

from __future__ import annotations

import json
import math
import re
from html.parser import HTMLParser
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from matplotlib.image import imread

from bionic.app import main
from bionic.commands.envelope import flatten
from bionic.errors import DataError
from bionic.files import write_csv, write_json
from bionic.kinds import sliding as sl_flow
from bionic.report import figures as fg
from bionic.report.sections import SECTIONS
from bionic.report.sources import choose_runs, collect_runs
from bionic.report.vtk import read_vtk_polydata
from bionic.study import load_study
from bionic.workflows import calibrate as cal_flow
from bionic.workflows import doe as doe_flow
from bionic.workflows import optimize as opt_flow
from bionic.workflows.hertz import run_hertz
from bionic.workflows.report import REPORT_DIR, build_report

OVERRIDES = ["sliding.stalk_length_mm=20", "sliding.stroke_mm=4", "design.center_points=1"]
VIB_HZ = 250.0  # synthetic stalk vibration on bumped plates
VIB_MM = 0.02  # its amplitude [mm]
DT = 1.0e-7  # synthetic timestep [s]
SAMPLE_EVERY = 2000  # steps per time-series sample (5 kHz)


def only(*keys: str) -> tuple:
    """The report's sections with these keys, in page order: for a test that reads no other
    (`build_report(sections=...)`; the sections share no state, test_report_sections.py)."""
    return tuple(spec for spec in SECTIONS if spec.key in keys)


def study_of(*extra: str):
    return load_study(None, profile="quick", overrides=[*OVERRIDES, *extra])


def response_of(d_mm: float, s_mm: float) -> float:
    """A smooth synthetic response with its minimum inside D and at the low S edge."""
    return 0.2 + 0.03 * (d_mm - 3.2) ** 2 + 0.02 * (s_mm - 1.0) + 0.005 * (s_mm - 1.0) ** 2


def wear_of(d_mm: float, s_mm: float) -> float:
    """A synthetic wear response [mg] with its minimum at another corner (D 2, S 3) than the force's."""
    return 40.0 + 5.0 * (d_mm - 2.0) - 3.0 * (s_mm - 1.0) + 0.25 * (s_mm - 1.0) ** 2


WEAR_SMOOTH_MG = 130.0  # the synthetic smooth plate's wear response


def fake_run(study, folder: Path, seed: int, response: float | None) -> dict[str, float]:
    """A done sliding run folder: the real inputs (sliding_spec) and synthetic engine results."""
    spec = sl_flow.sliding_spec(study, seed)
    folder.mkdir(parents=True)
    for name, data in spec.inputs.items():
        (folder / name).write_bytes(data if isinstance(data, bytes) else data.encode())
    smooth = study.plate.kind == "smooth"
    n = 400
    steps = np.arange(1, n + 1) * SAMPLE_EVERY
    t = steps * DT
    steady = steps > 100 * SAMPLE_EVERY
    amp_m = 0.0 if smooth else VIB_MM * 1e-3
    z = 1.0e-3 + 2.0e-7 * t / t[-1] + amp_m * np.sin(2 * np.pi * VIB_HZ * t)
    force = 0.5039 + (0.0 if smooth else 0.03) * np.sin(2 * np.pi * 2 * VIB_HZ * t)
    ts = pd.DataFrame(
        {
            "step": steps,
            "t_s": np.round(t, 6),
            "y_m": 0.0,
            "vy_m_per_s": 0.1,
            "z_com_m": z,
            "z_track_m": z,
            "Fx_wall_N": 0.0,
            "Fy_wall_N": 0.0,
            "Fz_wall_N": force,
            "Fx_bumps_N": 0.0,
            "Fy_bumps_N": 0.0,
            "Fz_bumps_N": 0.0,
            "F_drive_N": 0.0,
            "F_load_N": 0.5,
            "z_load_m": 0.0,
            "F_normal_N": force,
            "F_friction_N": 0.15,
            "stroke": 0,
            "steady": steady,
        }
    )
    write_csv(ts, folder / sl_flow.TIMESERIES_CSV)
    tri = pd.read_csv(folder / "plate_triangles.csv")
    rng = np.random.default_rng(seed)
    touched = (np.abs(tri["y_m"]) < 3e-3) & (np.abs(tri["x_m"]) < 10e-3)
    volume = np.where(touched, rng.uniform(0, 1e-18, len(tri)), 0.0)
    wear = tri.assign(
        archard_volume_m3=volume,
        archard_depth_m=volume / tri["area_m2"],
        contact_time_s=touched * 1e-3,
        finnie_integral_N_m=0.0,
    )
    write_csv(wear, folder / sl_flow.WEAR_TRIANGLES_CSV)
    setup = json.loads(spec.inputs[sl_flow.SETUP_FILE])
    centres = np.asarray(setup["bump_centres_m"], float).reshape(-1, 3)
    bodies = pd.DataFrame(
        {"body": np.arange(len(centres) + 1), "x_m": np.r_[np.nan, centres[:, 0]], "y_m": np.r_[np.nan, centres[:, 1]]}
    )
    bodies["archard_volume_m3"] = [wear.loc[wear["body"] == b, "archard_volume_m3"].sum() for b in bodies["body"]]
    bodies["finnie_integral_N_m"] = 0.0
    bodies["contact_samples"] = 10
    bodies["normal_impulse_N_s"] = 1e-4
    write_csv(bodies, folder / sl_flow.WEAR_BODIES_CSV)
    (folder / "timeseries.txt").write_text("# synthetic\n")
    (folder / "params.json").write_text(json.dumps({"hash": f"synthetic-{folder.name}", "kind": "sliding"}))
    done = {
        "hash": f"synthetic-{folder.name}",
        "finished": 1.7e9 + seed,
        "outputs": {"timeseries.txt": (folder / "timeseries.txt").stat().st_size},
    }
    (folder / "done.json").write_text(json.dumps(done))
    steady_time = float(steady.sum() * SAMPLE_EVERY * DT)
    archard = float(volume.sum())
    plate = setup["plate"]
    metrics = {
        "normal_force_total_mean_N": float(force[steady].mean()),
        "normal_force_per_contact_mean_N": 0.0126 if smooth else (response if response is not None else 0.17),
        "normal_force_per_patch_mean_N": 0.5039 if smooth else 0.1,
        "contacts_mean": 40.0 if smooth else 3.0,
        "contact_patches_mean": 1.0 if smooth else 5.0,
        "contact_time_fraction": 1.0 if smooth else 0.15,
        "friction_force_mean_N": 0.159,
        "friction_coefficient": 0.3153,
        "sliding_distance_m": 0.004,
        "vibration_amplitude_m": amp_m,
        "vibration_frequency_Hz": 0.0 if smooth else VIB_HZ,
        "archard_volume_m3": archard,
        "archard_expected_m3": archard,
        "steady_time_s": steady_time,
        "mass_loss_mg": archard / steady_time * 240 * 3600 * 7850 * 1e6,
        "archard_mass_loss_mg": 0.0,
        "finnie_integral_N_m": 0.0,
        "load_N": 0.5,
        "stalk_weight_N": 0.0039,
        "sliding_friction": 0.3153,
        "archard_K": 1e-5,
        "hardness_Pa": 1.618e9,
        "test_duration_h": 240.0,
        "timestep_s": DT,
        "speed_m_per_s": 0.1,
        "stroke_m": 0.004,
        "strokes": 2.0,
        "n_bumps": float(plate["n_bumps"]),
        "bump_diameter_m": 0.0 if smooth else float(plate["bump_diameter_m"]),
        "bump_pitch_m": 0.0 if smooth else float(plate["bump_pitch_m"]),
        "seed": float(seed),
        "plate_smooth": 1.0 if smooth else 0.0,
        "slice_spacing_m": 5e-4,
    }
    if response is not None:
        metrics[study.design.response] = response
    metrics[study.design.wear_response] = (
        WEAR_SMOOTH_MG if smooth else wear_of(study.plate.bump_diameter_mm, study.plate.bump_spacing_mm)
    )
    sl_flow.KIND.store(folder, metrics)  # metrics.json current for this done.json
    return metrics


def make_design(study, study_dir: Path, response_name: str) -> pd.DataFrame:
    """results.csv as `bionic doe` writes it, each row with its (synthetic) run folder."""
    table = doe_flow.plan_design(study)
    factors = doe_flow.design_factors(study)
    rows = []
    for i, row in table.iterrows():
        point = doe_flow.point_study(study, row, factors)
        value = None if row["point_type"] == "baseline" else response_of(row["D"], row["S"])
        folder = study_dir / "sliding" / f"sliding-{i:012x}"
        metrics = fake_run(point, folder, int(row["seed"]), value)
        rows.append({**metrics, "run_folder": str(folder), "status": "done"})
    results = pd.concat([table, pd.DataFrame(rows).drop(columns=["seed"])], axis=1)
    write_csv(results, study_dir / doe_flow.RESULTS_CSV)
    return results


def make_calibration(study_dir: Path) -> None:
    d = np.linspace(0, 0.5, 11)
    curves = pd.concat(
        [
            pd.DataFrame({"run": f"run {i}", "deflection_mm": d, "force_N": k * d})
            for i, k in enumerate((2.0, 2.5, 3.0), start=1)
        ]
    )
    fg.plot_force_deflection(curves, study_dir / cal_flow.CURVES_PNG)
    x, y = np.linspace(1, 4, 9), np.linspace(1, 4, 7)
    fg.plot_response_contour(
        x,
        y,
        0.7 * x[None, :] + 0.0 * y[:, None],
        study_dir / cal_flow.SURFACE_PNG,
        x_label="k_n [1e12 N/m^3]",
        y_label="k_t [1e12 N/m^3]",
        z_label="E_eq [GPa]",
    )
    write_csv(
        pd.DataFrame({"run": [1, 2], "k_n": [1e12, 4e12], "E_eq_Pa": [7e8, 2.8e9]}), study_dir / cal_flow.DESIGN_CSV
    )
    write_csv(pd.DataFrame({"Source": ["Model", "A"], "p": [1e-6, 1e-6]}), study_dir / cal_flow.ANOVA_CSV)
    write_json(
        {
            "target_modulus_Pa": 1.814e9,
            "predicted_modulus_Pa": 1.8139e9,
            "prediction_interval_Pa": [1.8e9, 1.83e9],
            "verified_modulus_Pa": 1.8201e9,
            "relative_error": 0.0034,
            "tolerance": 0.01,
            "within_tolerance": True,
            "normal_stiffness_N_per_m3": 1.82e12,
            "tangential_stiffness_N_per_m3": 2.5e12,
            "identifiable": {"k_n": True, "k_t": False},
            "identifiability": "k_t is not identifiable here",
            "shear_deflection_share": 0.004,
            "EI_N_m2": 0.08,
            "GA_N": 1e4,
            "runs": 11,
            "fit": {"r2": 0.9999, "adj_r2": 0.9998, "pred_r2": 0.9995},
            "fit_warnings": [],
            "engine_wall_time_s": 30.0,
            "stalk": {},
        },
        study_dir / cal_flow.CALIBRATION_JSON,
    )


def make_optimum(study, study_dir: Path) -> dict:
    session = SimpleNamespace(study=study, study_dir=study_dir)
    report = opt_flow.analyze(opt_flow.study_request(session), study_dir)
    opt_flow.wear_analysis(session)  # the wear response into responses/<name>/ (no confirmation: no engine)
    return report.optimum_payload()


@pytest.fixture(scope="module")
def full_study(tmp_path_factory):
    """A complete synthetic study: calibration, design + smooth baseline, optimize, hertz."""
    study = study_of()
    study_dir = tmp_path_factory.mktemp("ws") / study.name
    study_dir.mkdir()
    make_calibration(study_dir)
    results = make_design(study, study_dir, study.design.response)
    optimum = make_optimum(study, study_dir)
    run_hertz(load_study(None, overrides=["hertz.bump_radius_points=12"]), study_dir / "hertz")
    result = build_report(study, study_dir, command_args="s.yaml --workspace ws")
    return SimpleNamespace(study=study, dir=study_dir, results=results, optimum=optimum, report=result)


class _Page(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.urls: list[str] = []
        self.images: list[str] = []
        self.sections: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        values = dict(attrs)
        for key in ("src", "href"):
            if values.get(key):
                self.urls.append(values[key] or "")
        if tag == "img":
            self.images.append(values.get("src") or "")
        if tag == "section":
            self.sections.append(values.get("id") or "")


def parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


@pytest.mark.slow
def test_full_study_fills_every_section_and_every_png_is_an_image(full_study) -> None:
    r = full_study.report
    status = {s.key: s.status for s in r.sections}
    assert status == {
        "paper": "done",
        "calibration": "done",
        "sliding": "done",
        "response_surface": "done",
        "optimum": "done",
        "plates": "partial",
        "wear": "done",
        "wear_stages": "missing",
        "hertz": "done",
        "reconcile": "missing",
        "definitions": "done",
    }  # plates: no confirmation runs without the engine
    assert r.html == full_study.dir / REPORT_DIR / "report.html"
    pngs = sorted(p.name for p in r.report_dir.glob("*.png"))
    assert pngs == sorted(
        [
            "calibration_force_deflection.png",
            "calibration_surface.png",
            "sliding_time_series.png",
            "sliding_spectrum.png",
            "response_surface.png",
            "predicted_vs_actual.png",
            "residuals.png",
            "optimum.png",
            "which_plate.png",
            "which_plate_mechanisms.png",
            "wear_bars.png",
            "wear_map.png",
            "bump_wear_bumped.png",
            "hertz.png",
        ]
    )
    for png in r.report_dir.glob("*.png"):
        image = imread(png)
        assert image.shape[0] > 200 and image.shape[1] > 300, png.name
    page = parse(r.html)
    assert len(page.images) == len(pngs)  # every figure is embedded, nothing else is an image
    assert all(u.startswith(("data:", "#")) for u in page.urls)  # self-contained: no external reference
    assert page.sections == [
        "paper",
        "calibration",
        "sliding",
        "response_surface",
        "optimum",
        "plates",
        "wear",
        "wear_stages",
        "hertz",
        "reconcile",
        "definitions",
    ]
    text = r.html.read_text()
    assert (
        "Not run yet (optional): compare with measurements. Produce with bionic reconcile s.yaml --workspace ws" in text
    )
    assert set(r.payload()["files"]) >= {"html", "wear.csv", "paper_vs_simulation.csv", "plate_wear_bumped.vtk"}
    assert not list(full_study.dir.glob(".report-*"))  # no staging folder left


def test_the_bumped_run_is_the_design_point_nearest_the_optimum(full_study) -> None:
    """The optimum of the synthetic response is near D 3.2, S 1 (edge): the report shows the
    design run at D 3, S 1 (coded 0, -1), and the design's smooth baseline."""
    x = full_study.optimum["x"]
    assert x["D"] == pytest.approx(3.2, abs=0.1) and x["S"] == pytest.approx(1.0, abs=1e-6)
    runs = pd.read_csv(full_study.report.report_dir / "sliding_runs.csv").set_index("metric")
    assert runs.loc["bump_diameter_m", "bumped"] == pytest.approx(3e-3)
    results = full_study.results
    row = results[(results["D"] == 3.0) & (results["S"] == 1.0)].iloc[0]
    assert runs.loc["seed", "bumped"] == row["seed"]
    assert full_study.report.headline["bumped_run"] == row["run_folder"]
    base = results[results["point_type"] == "baseline"].iloc[0]
    assert full_study.report.headline["smooth_run"] == base["run_folder"]


def test_fig9_series_and_spectrum_recover_the_synthetic_vibration(full_study) -> None:
    """Displacement = tracked height minus its linear trend: the synthetic sine's amplitude within
    2 % (trend removed exactly), its frequency at the spectrum's peak within one bin."""
    series = pd.read_csv(full_study.report.report_dir / "sliding_time_series.csv")
    bumped = series[series["case"] == "bumped"]
    assert bumped["time_s"].iloc[0] == 0.0
    assert np.diff(bumped["time_s"]) == pytest.approx(SAMPLE_EVERY * DT, rel=1e-12)  # exact, from step x timestep
    assert math.sqrt(2) * bumped["displacement_mm"].std(ddof=0) == pytest.approx(VIB_MM, rel=0.02)
    assert series.loc[series["case"] == "smooth", "displacement_mm"].abs().max() < 1e-9
    spectrum = pd.read_csv(full_study.report.report_dir / "sliding_spectrum.csv")
    b = spectrum[spectrum["case"] == "bumped"].reset_index(drop=True)
    peak = b.loc[b["amplitude_mm"].idxmax()]
    resolution = 1.0 / (len(bumped) * SAMPLE_EVERY * DT)
    assert abs(peak["frequency_Hz"] - VIB_HZ) <= resolution
    assert peak["amplitude_mm"] == pytest.approx(VIB_MM, rel=0.5)  # Hann scalloping of an off-bin tone


def test_wear_table_vtk_and_maps_carry_the_run_values(full_study) -> None:
    """Archard volume over the test duration = simulated volume x duration / steady time (1e-9, the
    CSV keeps 10 digits);
    the VTK's cell data are the run's per-triangle values in STL order (exact to 17 digits)."""
    r = full_study.report
    wear = pd.read_csv(r.report_dir / "wear.csv").set_index("case")
    for case in ("smooth", "bumped"):
        folder = Path(r.headline[f"{case}_run"])
        metrics = json.loads((folder / "metrics.json").read_text())
        expected = metrics["archard_volume_m3"] / metrics["steady_time_s"] * 240 * 3600 * 1e9
        assert wear.loc[case, "archard_volume_mm3"] == pytest.approx(expected, rel=1e-9)
        vtk = read_vtk_polydata(r.report_dir / f"plate_wear_{case}.vtk")
        triangles = pd.read_csv(folder / "wear_triangles.csv")
        assert vtk.triangles.shape == (len(triangles), 3)
        np.testing.assert_array_equal(vtk.cell_data["archard_depth_m"], triangles["archard_depth_m"].to_numpy())
        np.testing.assert_array_equal(vtk.cell_data["body"], triangles["body"].to_numpy(dtype=float))
        scale = 240 * 3600 / metrics["steady_time_s"]
        np.testing.assert_allclose(
            vtk.cell_data["archard_depth_test_m"], triangles["archard_depth_m"] * scale, rtol=1e-12
        )
        # every VTK point is a corner of the plate STL (metres)
        assert vtk.points[:, 2].min() >= -1e-12 and vtk.points[:, 2].max() <= 1.5e-3 + 1e-9
    bumps = pd.read_csv(r.report_dir / "wear_bumps_bumped.csv")
    bodies = pd.read_csv(Path(r.headline["bumped_run"]) / "wear_bodies.csv")
    assert bumps["archard_volume_m3"].sum() == pytest.approx(
        bodies.loc[bodies["body"] > 0, "archard_volume_m3"].sum(), rel=1e-12
    )
    bump_vtk = read_vtk_polydata(r.report_dir / "plate_wear_bumped.vtk")
    first_bump = bump_vtk.cell_data["body"] == 1
    assert np.allclose(bump_vtk.cell_data["body_archard_volume_m3"][first_bump], bodies.loc[1, "archard_volume_m3"])


def test_paper_table_and_definitions(full_study) -> None:
    """Paper numbers next to the study's; the total-force row says why it cannot drop; the
    definitions name the design response and the sliding module's averaging."""
    table = pd.read_csv(full_study.report.report_dir / "paper_vs_simulation.csv", keep_default_na=False)
    assert (table["simulation"] != "").all()
    smooth = table[table["quantity"] == "smooth plate: mean normal force"].iloc[0]
    assert smooth["paper"] == "0.5047" and float(smooth["simulation"]) == pytest.approx(0.5039, rel=1e-4)
    bumped = table[table["quantity"].str.startswith("bumped plate (D 3, S 1)")].iloc[0]
    assert "cannot drop under a constant load" in bumped["comment"] and "contacts -92 %" in bumped["comment"]
    optimum = table[table["quantity"] == "optimum plate"].iloc[0]
    assert "edge of the design region" in optimum["comment"] and "S at its low limit" in optimum["comment"]
    definitions = pd.read_csv(full_study.report.report_dir / "definitions.csv")
    first = definitions.iloc[0]
    assert first["term"] == "design response" and first["definition"].startswith(full_study.study.design.response)
    terms = set(definitions["term"])
    assert {"steady window", "time averages", "contact time fraction", "vibration"} <= terms


def test_optimum_figure_data(full_study) -> None:
    """Fig. 11 rows: each factor over the design's range with the optimum's value; the response
    ramp from the observed min to max with the prediction and the smooth plate."""
    from bionic.report.tables import optimum_ramps

    ramps, d = optimum_ramps(full_study.optimum, full_study.results, full_study.study)
    by_name = {r.name: r for r in ramps}
    assert (by_name["D"].low, by_name["D"].high) == (2.0, 4.0) and by_name["D"].unit == "mm"
    assert by_name["S"].value == pytest.approx(1.0)
    resp = by_name[full_study.study.design.response]
    design = full_study.results[full_study.results["point_type"] != "baseline"]
    assert resp.low == pytest.approx(design[resp.name].min()) and resp.high == pytest.approx(design[resp.name].max())
    assert d == pytest.approx(min(1.0, (resp.high - resp.value) / (resp.high - resp.low)), rel=1e-12)
    assert resp.reference == pytest.approx(full_study.optimum["baseline"])


def test_empty_study_says_not_run_yet_with_commands(tmp_path: Path) -> None:
    study = study_of()
    study_dir = tmp_path / study.name
    study_dir.mkdir()
    result = build_report(study, study_dir, command_args="my.yaml")
    status = {s.key: s.status for s in result.sections}
    assert status["paper"] == "missing" and status["definitions"] == "done"
    assert all(
        status[k] == "missing"
        for k in ("calibration", "sliding", "response_surface", "optimum", "wear", "hertz", "reconcile")
    )
    text = result.html.read_text()
    for command in (
        "bionic calibrate my.yaml",
        "bionic doe my.yaml",
        "bionic optimize my.yaml",
        "bionic hertz my.yaml",
        "bionic simulate my.yaml --plate smooth",
    ):
        assert command in text, command
    table = pd.read_csv(result.report_dir / "paper_vs_simulation.csv", keep_default_na=False)
    assert (table["simulation"] == "").all()  # never an invented number
    assert table["comment"].str.startswith("not run yet: bionic").all()
    assert not list(result.report_dir.glob("*.png"))


def test_missing_study_folder_is_a_one_line_error(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="does not exist"):
        build_report(study_of(), tmp_path / "nope")


def test_simulate_runs_only(tmp_path: Path) -> None:
    """Without a design, the report uses `bionic simulate` runs: the smooth one and the bumped run
    nearest the paper's D 3 / S 1 (no optimum); response surface and optimum say not run yet."""
    study_dir = tmp_path / "paper-default"
    fake_run(study_of("plate.kind=smooth"), study_dir / "sliding" / "sliding-aaaaaaaaaaaa", 0, None)
    fake_run(study_of("plate.bump_diameter_mm=3.0"), study_dir / "sliding" / "sliding-bbbbbbbbbbbb", 0, None)
    fake_run(study_of("plate.bump_diameter_mm=2.0"), study_dir / "sliding" / "sliding-cccccccccccc", 0, None)
    result = build_report(study_of(), study_dir, sections=only("sliding", "response_surface", "optimum", "wear"))
    status = {s.key: s.status for s in result.sections}
    assert status["sliding"] == "done" and status["wear"] == "done"
    assert status["response_surface"] == "missing" and status["optimum"] == "missing"
    assert result.headline["bumped_run"].endswith("sliding-bbbbbbbbbbbb")
    sliding = next(s for s in result.sections if s.key == "sliding")
    assert any("nearest bumped run to the paper's representative plate (D = 3, S = 1)" in n for n in sliding.notes)


def test_only_done_runs_inside_the_study_folder_count(tmp_path: Path) -> None:
    """A run without a valid done.json is not shown; a results row pointing outside the study
    folder is looked up under the study's own sliding/ by name, else skipped with a note."""
    study = study_of()
    study_dir = tmp_path / study.name
    smooth = study_dir / "sliding" / "sliding-000000000001"
    bumped = study_dir / "sliding" / "sliding-000000000002"
    fake_run(study_of("plate.kind=smooth"), smooth, 0, None)
    fake_run(study, bumped, 0, 0.2)
    done = json.loads((bumped / "done.json").read_text())
    (bumped / "done.json").write_text(json.dumps({**done, "hash": "other"}))  # not done any more
    results = pd.DataFrame(
        {
            "run": [1, 2, 3],
            "point_type": ["center", "baseline", "center"],
            "D": [3.0, np.nan, 3.0],
            "S": [1.0, np.nan, 1.0],
            "seed": [1, 1, 2],
            "run_folder": [str(bumped), f"/elsewhere/{smooth.name}", "/elsewhere/sliding-0000000000ff"],
        }
    )
    notes: list[str] = []
    runs = collect_runs(study_dir, study, results, None, notes)
    assert [r.folder for r in runs] == [smooth.resolve()]
    assert any("not done" in n for n in notes) and any("sliding-0000000000ff" in n for n in notes)
    choice = choose_runs(runs, study, None)
    assert choice.bumped is None and choice.smooth is not None and choice.smooth.origin == "design"


def test_confirmation_run_is_preferred_at_the_optimum(tmp_path: Path) -> None:
    study = study_of()
    study_dir = tmp_path / study.name
    design = study_dir / "sliding" / "sliding-000000000001"
    confirm = study_dir / "sliding" / "sliding-000000000002"
    fake_run(study_of("plate.bump_diameter_mm=3.0"), design, 1, 0.2)
    fake_run(study_of("plate.bump_diameter_mm=3.2"), confirm, 10001, 0.19)
    results = pd.DataFrame(
        {"run": [1], "point_type": ["axial"], "D": [3.0], "S": [1.0], "seed": [1], "run_folder": [str(design)]}
    )
    confirmation = pd.DataFrame(
        {
            "run": [1],
            "point_type": ["confirmation"],
            "D": [3.2],
            "S": [1.0],
            "seed": [10001],
            "run_folder": [str(confirm)],
        }
    )
    runs = collect_runs(study_dir, study, results, confirmation)
    choice = choose_runs(runs, study, {"x": {"D": 3.2, "S": 1.0}})
    assert choice.bumped.folder == confirm.resolve() and choice.distance_coded == pytest.approx(0.0)
    assert choice.target_kind == "optimum" and "confirmation run 1" in choice.reason_bumped
    choice = choose_runs(runs, study, None)  # no optimum: nearest D 3 / S 1
    assert choice.bumped.folder == design.resolve()


def test_unreadable_file_is_a_problem_of_its_section_not_of_the_report(tmp_path: Path) -> None:
    study = study_of()
    study_dir = tmp_path / study.name
    (study_dir / "hertz").mkdir(parents=True)
    (study_dir / "hertz" / "hertz.json").write_text("{not json")
    (study_dir / cal_flow.CURVES_PNG).write_bytes(b"not a png")
    result = build_report(study, study_dir)
    status = {s.key: s for s in result.sections}
    assert status["calibration"].status == "problem" and "not a PNG" in status["calibration"].problems[0]
    assert status["hertz"].status == "problem" and "hertz.json: not readable JSON" in status["hertz"].problems[0]
    assert status["sliding"].status == "missing" and not status["sliding"].problems  # the others are built as usual
    assert "Problem:" in result.html.read_text()


def test_failed_calibration_is_shown_as_a_problem(tmp_path: Path) -> None:
    study = study_of()
    study_dir = tmp_path / study.name
    study_dir.mkdir()
    write_json(
        {"target_modulus_Pa": 1.814e9, "verified_modulus_Pa": 1.9e9, "relative_error": 0.047, "fit": {}},
        study_dir / cal_flow.FAILED_JSON,
    )
    section = next(s for s in build_report(study, study_dir).sections if s.key == "calibration")
    assert (
        section.status == "problem"
        and "+4.70 %" in section.problems[0]
        and "calibration.json was not written" in section.problems[0]
    )


def test_a_failed_build_keeps_the_previous_report(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Staging + swap: an error while building leaves the old report untouched and no staging."""
    import bionic.workflows.report as flow

    study = study_of()
    study_dir = tmp_path / study.name
    study_dir.mkdir()
    first = build_report(study, study_dir)
    before = first.html.read_bytes()

    def boom(*args, **kwargs):
        raise KeyboardInterrupt  # a killed build (Ctrl-C) mid-way

    monkeypatch.setattr(flow, "write_html", boom)
    with pytest.raises(KeyboardInterrupt):
        build_report(study, study_dir)
    assert first.html.read_bytes() == before
    assert not list(study_dir.glob(".report-*"))
    monkeypatch.undo()
    (study_dir / ".report-new-999999999-deadbeef").mkdir()  # left by a process that no longer runs
    build_report(study, study_dir)
    assert not list(study_dir.glob(".report-*"))


def test_wear_table_that_does_not_match_the_plate_is_a_problem(tmp_path: Path) -> None:
    study_dir = tmp_path / "paper-default"
    folder = study_dir / "sliding" / "sliding-aaaaaaaaaaaa"
    fake_run(study_of(), folder, 0, None)
    wear = pd.read_csv(folder / "wear_triangles.csv")
    write_csv(wear.iloc[:-1], folder / "wear_triangles.csv")
    section = next(s for s in build_report(study_of(), study_dir, sections=only("wear")).sections if s.key == "wear")
    assert section.status == "problem" and re.search(r"\d+ rows for \d+ triangles", section.problems[0])


def test_cli_report_json_and_out(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ws = tmp_path / "ws"
    study_dir = ws / "paper-default"
    fake_run(study_of("plate.kind=smooth"), study_dir / "sliding" / "sliding-aaaaaaaaaaaa", 0, None)
    out = tmp_path / "copy.html"
    code = main(["report", "--workspace", str(ws), "--out", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    payload = flatten(json.loads(captured.out))
    assert payload["sections"]["sliding"] == "partial" and payload["files"]["out"] == str(out)
    assert out.read_bytes() == Path(payload["html"]).read_bytes()
    assert any("--plate bumped" in t for t in payload["not_run_yet"]["sliding"])
    for name, path in payload["files"].items():
        assert Path(path).is_file(), name
    code = main(["report", "--workspace", str(tmp_path / "empty")])
    assert code == 2 and "error: study folder" in capsys.readouterr().err


def test_metric_definitions_are_the_ones_docs_sliding_defines() -> None:
    """The report's definitions name only metrics that docs/sliding.md defines (no drift)."""
    from bionic.report.paper import METRIC_DEFINITIONS

    docs = (Path(__file__).parents[2] / "docs" / "sliding.md").read_text()
    table = docs.split("## Metrics", 1)[1].split("\n## ", 1)[0]
    for name in METRIC_DEFINITIONS:
        assert f"`{name}`" in table, name
    assert "**This is the design response by default (`design.response`).**" in table
    assert load_study(None).design.response == "normal_force_per_patch_mean_N"


def test_a_bumped_run_with_other_settings_than_the_smooth_run_comes_last(tmp_path: Path) -> None:
    """A confirmation run at the optimum but with another stroke (e.g. made after a code change)
    loses to a design run with the smooth run's settings; alone, it is shown with a note."""
    study = study_of()
    study_dir = tmp_path / study.name
    smooth, design, confirm = (study_dir / "sliding" / f"sliding-00000000000{i}" for i in (1, 2, 3))
    fake_run(study_of("plate.kind=smooth"), smooth, 1, None)
    fake_run(study_of("plate.bump_diameter_mm=3.0"), design, 2, 0.2)
    metrics = fake_run(study_of("plate.bump_diameter_mm=3.2"), confirm, 10001, 0.19)
    sl_flow.KIND.store(confirm, {**metrics, "stroke_m": 0.008})
    results = pd.DataFrame(
        {
            "run": [1, 2],
            "point_type": ["axial", "baseline"],
            "D": [3.0, np.nan],
            "S": [1.0, np.nan],
            "seed": [2, 1],
            "run_folder": [str(design), str(smooth)],
        }
    )
    confirmation = pd.DataFrame(
        {
            "run": [1],
            "point_type": ["confirmation"],
            "D": [3.2],
            "S": [1.0],
            "seed": [10001],
            "run_folder": [str(confirm)],
        }
    )
    runs = collect_runs(study_dir, study, results, confirmation)
    choice = choose_runs(runs, study, {"x": {"D": 3.2, "S": 1.0}})
    assert choice.bumped.folder == design.resolve() and choice.differences == []
    alone = [r for r in runs if r.folder != design.resolve()]
    choice = choose_runs(alone, study, {"x": {"D": 3.2, "S": 1.0}})
    assert choice.bumped.folder == confirm.resolve()
    assert choice.differences == ["stroke_m: smooth 0.004, bumped 0.008"]


def test_source_names_are_the_producers_files(full_study) -> None:
    """Every file name a section reads (its SECTION.reads) is one the producers wrote into the synthetic
    study (made with their own code and constants); only reconcile, the optional wear stages
    (`bionic wear-stages`) and the failed calibration are absent here."""
    from bionic.report.sections import SECTIONS

    absent = {"calibration_failed.json", "confirmation.csv", "responses/*/confirmation.csv"}
    assert sum(len(spec.reads) for spec in SECTIONS) > 30
    for spec in SECTIONS:
        for name in spec.reads:
            if spec.key in ("reconcile", "wear_stages") or name in absent:
                continue
            found = list(full_study.dir.glob(name))
            assert found, f"{spec.key}: {name}"


@pytest.mark.slow
def test_a_failing_section_leaves_none_of_its_files(
    full_study, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import shutil

    from bionic.report import tables

    study_dir = tmp_path / full_study.study.name
    shutil.copytree(full_study.dir, study_dir, ignore=shutil.ignore_patterns(REPORT_DIR))

    def broken(*args, **kwargs):
        raise DataError("synthetic failure after the first figures")

    monkeypatch.setattr(tables, "plate_wear", broken)
    result = build_report(full_study.study, study_dir, sections=only("sliding", "wear"))  # the failing one, another
    wear = next(s for s in result.sections if s.key == "wear")
    assert wear.status == "problem" and "synthetic failure" in wear.problems[0]
    assert not (result.report_dir / "wear_bars.png").exists() and not (result.report_dir / "wear.csv").exists()
    assert "wear_bars.png" not in result.files and (result.report_dir / "sliding_time_series.png").is_file()


def test_reconcile_section_when_present(tmp_path: Path) -> None:
    """reconcile/ as `bionic reconcile` named its files before one folder per measured file (the older
    layout): verdict shown, the Markdown report inline (the per-file layout: test_reconcile_edges.py)."""
    from bionic.reconcile import workflow as rec_flow

    study = study_of()
    folder = tmp_path / study.name / "reconcile"
    folder.mkdir(parents=True)
    write_json(
        {"verdict": "effect", "words": "rolling friction 0.2 explains the gap", "files": {}},
        folder / rec_flow.RECONCILE_JSON,
    )
    (folder / rec_flow.REPORT_MD).write_text("# Reconcile\n\nthe gap shrinks from 40 % to 3 %\n")
    write_csv(pd.DataFrame({"label": ["a"], "measured": [1.0], "predicted": [0.9]}), folder / rec_flow.ROWS_CSV)
    write_csv(pd.DataFrame({"effect": ["rolling"], "bic": [3.0]}), folder / rec_flow.CANDIDATES_CSV)
    fg.plot_force_deflection(
        pd.DataFrame({"run": ["a", "a"], "deflection_mm": [0, 1], "force_N": [0, 1]}), folder / rec_flow.PLOT_PNG
    )
    result = build_report(study, tmp_path / study.name)
    section = next(s for s in result.sections if s.key == "reconcile")
    from bionic.report.sections.reconcile import OLDER_LAYOUT

    assert section.status == "done" and section.notes == [
        f"reconcile/: verdict effect: rolling friction 0.2 explains the gap ({OLDER_LAYOUT})"
    ]  # the older one-folder layout: still shown, and said to be that layout
    assert [i.name for i in section.items] == [
        "reconcile_measured_vs_predicted.png",
        "reconcile.md",
        "reconcile_rows.csv",
        "reconcile_candidates.csv",
        "reconcile.json",
    ]
    assert "the gap shrinks from 40 % to 3 %" in result.html.read_text()
    assert result.headline["reconcile_verdict"] == "effect"


def make_real_calibration(study, study_dir: Path) -> dict:
    """calibration_design.csv and calibration.json as `bionic calibrate` writes them (its design,
    fit and solve on a synthetic E_eq(k_n, k_t)), without curves or the producer's surface PNG."""
    table = cal_flow.plan_calibration(study)
    rng = np.random.default_rng(7)
    kn, kt = table[cal_flow.KN].to_numpy(), table[cal_flow.KT].to_numpy()
    table[cal_flow.RESPONSE] = 1.814e9 * (kn / 2.5e12) ** 0.9 * (
        1 + 0.01 * (kt / 2.5e12 - 1)
    ) + 2e6 * rng.standard_normal(len(table))
    write_csv(table, study_dir / cal_flow.DESIGN_CSV)
    region = cal_flow.design_region(table)
    surface = cal_flow._fit(table, study, region)
    solution = cal_flow._solve(surface, study, region, kt_identifiable=False)
    cal = study.calibration
    summary = {
        "target_modulus_Pa": study.bending.target_modulus_Pa,
        "normal_stiffness_N_per_m3": solution[cal_flow.KN],
        "tangential_stiffness_N_per_m3": solution[cal_flow.KT],
        "predicted_modulus_Pa": float(surface.predict(solution)[0]),
        "fit": surface.statistics(),
        "design": {
            "variant": cal.ccd_variant,
            "center_points": cal.center_points,
            "model": cal.model,
            "factorial_levels": {
                cal_flow.KN: list(cal.normal_stiffness_range_N_per_m3),
                cal_flow.KT: list(cal.tangential_stiffness_range_N_per_m3),
            },
            "region": {k: list(v) for k, v in region.items()},
        },
        "verified_modulus_Pa": 1.82e9,
        "relative_error": 0.0033,
        "tolerance": 0.01,
        "within_tolerance": True,
        "runs": len(table),
    }
    write_json(summary, study_dir / cal_flow.CALIBRATION_JSON)
    return summary


def test_an_older_study_keeps_the_copied_figures_and_says_so(full_study) -> None:
    """full_study's calibration.json records no design (as before calibrate wrote it): its
    surface is the producer's PNG, PNG only, and the page says why it is not redrawn."""
    section = next(s for s in full_study.report.sections if s.key == "calibration")
    assert any(
        n.startswith("calibration_surface.png: copied as bionic calibrate drew it") and "older study" in n
        for n in section.notes
    )
    assert (full_study.report.report_dir / "calibration_surface.png").read_bytes() == (
        full_study.dir / cal_flow.SURFACE_PNG
    ).read_bytes()
    assert not (full_study.report.report_dir / "calibration_surface.svg").exists()
    assert (full_study.report.report_dir / "response_surface.svg").exists() is False  # default: PNG only
    assert imread(full_study.report.report_dir / "residuals.png").shape[1] == pytest.approx(7.0 * 200, abs=2)
