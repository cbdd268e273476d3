"""`bionic report`: gather a study folder into `<study_dir>/report/`: a self-contained HTML page,
every figure as PNG, every table as CSV, the plate wear as VTK for ParaView.

Built only from files the other commands wrote (SOURCES below names them, imported from the
modules that write them); a part whose files are missing says "not run yet" and the command that
makes it. Nothing is simulated here. The whole report is assembled in a hidden staging folder
and then swapped in place of the old `report/` (two renames), so a killed `bionic report` leaves
the previous report or none, never half of one; every file inside is written atomically too.

Definitions (docs/report.md): the runs shown are chosen by `bionic.report.sources.choose_runs`;
Fig. 9 shows the steady window (after the transient) of each run's timeseries.csv, time from
the start of that window, the stalk's normal displacement as the tracked sphere's height minus
its linear trend (the quantity `vibration_amplitude_m` is computed from); wear "over the test
duration" is the simulated Archard rate times `wear.test_duration_h`, as `mass_loss_mg` is.
"""

from __future__ import annotations

import math
import os
import shutil
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

import pandas as pd

from bionic import rsm
from bionic.errors import BionicError, DataError
from bionic.report import figures as fg
from bionic.report import paper as paper_table
from bionic.report import plates as pl
from bionic.report import sources as src
from bionic.report import labels
from bionic.report import rsm_plots
from bionic.report import tables as tb
from bionic.report.output import FigureOptions
from bionic.files import atomic_write_bytes, json_plain, write_csv
from bionic.report.front import build_front
from bionic.report.html import Item, Section, write_html
from bionic.report.vtk import write_plate_vtk
from bionic.study import Study
from bionic.reconcile import workflow as rec_flow
from bionic.workflows import calibrate as cal_flow
from bionic.workflows import doe as doe_flow
from bionic.workflows import hertz as hertz_flow
from bionic.workflows import optimize as opt_flow
from bionic.kinds.sliding import FILES as SLIDING_FILES, KIND as SLIDING

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session

REPORT_DIR = "report"
REPORT_HTML = "report.html"
HERTZ_DIR = "hertz"
RECONCILE_DIR = "reconcile"
_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

#: what each section is built from, relative to the study folder (the producers' own names)
SOURCES: dict[str, tuple[str, ...]] = {
    "calibration": (cal_flow.CALIBRATION_JSON, cal_flow.FAILED_JSON, cal_flow.CURVES_PNG, cal_flow.SURFACE_PNG,
                    cal_flow.DESIGN_CSV, cal_flow.ANOVA_CSV),
    "sliding": (doe_flow.RESULTS_CSV, opt_flow.CONFIRMATION_CSV, f"{SLIDING.name}/*/{SLIDING_FILES['timeseries_csv']}",
                f"{SLIDING.name}/*/{SLIDING_FILES['metrics']}"),
    "response_surface": (opt_flow.OPTIMUM_JSON, "response_surface.png", "predicted_vs_actual.png", "residuals.png",
                         "anova.csv", "fit_summary_models.csv", "fit_summary_sequential.csv",
                         "fit_summary_lack_of_fit.csv", "coefficients_coded.csv", "coefficients_natural.csv",
                         "diagnostics.csv", opt_flow.REPORT_TXT, doe_flow.RESULTS_CSV),
    "optimum": (opt_flow.OPTIMUM_JSON, doe_flow.RESULTS_CSV, opt_flow.CONFIRMATION_CSV),
    "plates": (opt_flow.OPTIMUM_JSON, opt_flow.CONFIRMATION_CSV, doe_flow.RESULTS_CSV,
               f"{opt_flow.RESPONSES_DIR}/*/{opt_flow.OPTIMUM_JSON}",
               f"{opt_flow.RESPONSES_DIR}/*/{opt_flow.CONFIRMATION_CSV}"),
    "wear": (f"{SLIDING.name}/*/{SLIDING_FILES['wear_triangles_csv']}", f"{SLIDING.name}/*/{SLIDING_FILES['wear_bodies_csv']}",
             f"{SLIDING.name}/*/{SLIDING_FILES['plate_stl']}"),
    "hertz": (f"{HERTZ_DIR}/{hertz_flow.PNG_NAME}", f"{HERTZ_DIR}/{hertz_flow.CSV_NAME}",
              f"{HERTZ_DIR}/{hertz_flow.JSON_NAME}"),
    "reconcile": tuple(f"{RECONCILE_DIR}/{name}" for name in (rec_flow.RECONCILE_JSON, rec_flow.REPORT_MD,
                                                               rec_flow.ROWS_CSV, rec_flow.CANDIDATES_CSV,
                                                               rec_flow.PLOT_PNG)),
}

@dataclass
class ReportResult:
    """What `bionic report` wrote and found."""

    html: Path
    report_dir: Path
    sections: list[Section]
    files: dict[str, Path]
    headline: dict[str, Any] = field(default_factory=dict)
    out: Path | None = None

    def payload(self) -> dict[str, Any]:
        files = {name: str(path) for name, path in self.files.items()}
        files["html"] = str(self.html)
        if self.out is not None:
            files["out"] = str(self.out)
        return json_plain({
            "html": str(self.html), "report_dir": str(self.report_dir),
            "sections": {s.key: s.status for s in self.sections},
            "not_run_yet": {s.key: s.todo for s in self.sections if s.todo},
            "problems": {s.key: s.problems for s in self.sections if s.problems},
            "headline": self.headline, "files": files})


def folder_note(response: str) -> str:
    """Where a single response's analysis lives, as the report names it."""
    return f"{opt_flow.RESPONSES_DIR}/{response}/{opt_flow.OPTIMUM_JSON}"


class _Builder:
    """Collects the report's files in a staging folder and the sections that show them."""

    def __init__(self, study: Study, study_dir: Path, staging: Path, command_args: str,
                 options: FigureOptions) -> None:
        self.study = study
        self.options = options
        self.study_dir = Path(study_dir)
        self.staging = staging
        self.args = command_args
        self.files: list[str] = []
        self.headline: dict[str, Any] = {}
        self.choice: src.RunChoice | None = None
        self.optimum: dict[str, Any] | None = None
        self.calibration: dict[str, Any] | None = None
        self.hertz: dict[str, Any] | None = None
        self.results: pd.DataFrame | None = None
        self.confirmation: pd.DataFrame | None = None
        self.wear_optimum: dict[str, Any] | None = None
        self.wear_confirmation: pd.DataFrame | None = None
        self.plates: pd.DataFrame | None = None
        self.mechanism: pl.Mechanism | None = None
        self.archard_ratio: float | None = None
        self.separation: pl.Separation | None = None
        self.idle: dict[str, dict[str, float]] = {}
        self.run_notes: list[str] = []
        self.problems: dict[str, list[str]] = {}

    # ------------------------------------------------------------------ helpers
    def cmd(self, command: str) -> str:
        return f"{command} {self.args}".strip()

    def source(self, relative: str) -> Path | None:
        path = src.inside(self.study_dir, self.study_dir / relative)
        return path if path is not None and path.is_file() else None

    def copy(self, relative: str, name: str) -> bool:
        """Copy a producer's file into the report (PNG and CSV checked first); False if absent."""
        path = self.source(relative)
        if path is None:
            return False
        data = path.read_bytes()
        if name.endswith(".png") and not data.startswith(_PNG_MAGIC):
            raise DataError(f"{path}: not a PNG file")
        if name.endswith(".csv"):
            src.read_csv_file(path)  # raises DataError if unreadable
        atomic_write_bytes(self.staging / name, data)
        self.files.append(name)
        return True

    def csv(self, frame: pd.DataFrame, name: str) -> str:
        write_csv(frame, self.staging / name)
        self.files.append(name)
        return name

    def figure(self, build: Callable[..., Any], name: str, *args: Any, **kwargs: Any) -> str:
        """Draw a figure (`build` returns a matplotlib Figure) and save it in every requested
        format (`--format`, `--dpi`); returns the PNG's name (the page shows the PNG)."""
        for written in self.options.save(build(*args, **kwargs), self.staging / name):
            self.files.append(written.name)
        return name

    # ------------------------------------------------------------------ inputs
    def _read(self, reader: Callable[[Path], Any], relative: str, sections: tuple[str, ...]) -> Any:
        try:
            return reader(self.study_dir / relative)
        except (BionicError, OSError) as exc:
            for key in sections:
                self.problems.setdefault(key, []).append(str(exc))
            return None

    def load(self) -> None:
        """Read the shared inputs once; an unreadable file becomes a problem of the sections that
        use it (the others are built as usual)."""
        self.calibration = self._read(src.read_json_file, cal_flow.CALIBRATION_JSON, ("calibration", "paper"))
        self.optimum = self._read(src.read_json_file, opt_flow.OPTIMUM_JSON, ("response_surface", "optimum", "paper"))
        self.results = self._read(src.read_csv_file, doe_flow.RESULTS_CSV, ("sliding", "response_surface", "wear"))
        self.confirmation = self._read(src.read_csv_file, opt_flow.CONFIRMATION_CSV, ("optimum", "sliding"))
        self.hertz = self._read(src.read_json_file, f"{HERTZ_DIR}/{hertz_flow.JSON_NAME}", ("hertz", "paper"))
        wear = self.wear_response
        if wear != "none":
            folder = opt_flow.response_dir(Path("."), wear).as_posix()
            self.wear_optimum = self._read(src.read_json_file, f"{folder}/{opt_flow.OPTIMUM_JSON}", ("plates",))
            self.wear_confirmation = self._read(src.read_csv_file, f"{folder}/{opt_flow.CONFIRMATION_CSV}",
                                                ("plates",))
        try:
            runs = src.collect_runs(self.study_dir, self.study, self.results, self.confirmation, self.run_notes)
        except (BionicError, OSError) as exc:
            runs = []
            for key in ("sliding", "wear", "paper"):
                self.problems.setdefault(key, []).append(f"sliding runs: {exc}")
        self.choice = src.choose_runs(runs, self.study, self.optimum)

    @property
    def response(self) -> str:
        if self.optimum and self.optimum.get("response"):
            return str(self.optimum["response"])
        return self.study.design.response

    @property
    def wear_response(self) -> str:
        return self.study.design.wear_response

    # ---------------------------------------------------------------- sections
    def calibration_section(self) -> Section:
        s = Section("calibration", "Stalk calibration: force-deflection curves, E response surface, verification",
                    self.cmd("bionic calibrate"))
        failed = src.read_json_file(self.study_dir / cal_flow.FAILED_JSON)
        summary = self.calibration or failed
        design = src.read_csv_file(self.study_dir / cal_flow.DESIGN_CSV)
        curves, target, target_text = tb.calibration_curves(self.study_dir, design, summary)
        if len(curves):
            self.figure(fg.force_deflection_figure, "calibration_force_deflection.png", curves,
                        "Three-point bending: calibration design and verification", target_stiffness_N_per_m=target,
                        target_label=target_text, legend_title="bond stiffnesses k_n, k_t (10¹² N/m³)",
                        highlight=str(curves["label"].iloc[-1])
                        if (curves["run"] == "verification").any() else None)
            shown = [True]
        else:
            shown = [self.copy(cal_flow.CURVES_PNG, "calibration_force_deflection.png")]
        shown.append(self._calibration_surface(summary, design, s))
        if shown[0]:
            s.items.append(Item("calibration_force_deflection.png",
                                "Three-point bending of the design runs (legend: bond stiffnesses and the measured "
                                "equivalent modulus; centre replicates share a colour), the verification run (black) "
                                "and the target modulus' line (dashed)"))
        if shown[1]:
            s.items.append(Item("calibration_surface.png", "E_eq response surface over the bond stiffnesses, "
                                "design points, solution (star) and the target iso-line"))
        if summary:
            s.items.append(Item(self.csv(tb.calibration_summary(summary), "calibration_summary.csv"),
                                "calibration and verification"))
            if summary.get("identifiability"):
                s.notes.append(str(summary["identifiability"]))
            s.notes += [f"warning: {w}" for w in summary.get("fit_warnings", [])]
        if self.copy(cal_flow.DESIGN_CSV, "calibration_design.csv"):
            s.items.append(Item("calibration_design.csv", "design runs and their E_eq", inline=False))
        if self.copy(cal_flow.ANOVA_CSV, "calibration_anova.csv"):
            s.items.append(Item("calibration_anova.csv", "ANOVA of the E_eq model"))
        if failed and not self.calibration:
            s.problems.append(f"the verification run missed the target ({_pct_text(failed.get('relative_error'))}); "
                              f"{cal_flow.CALIBRATION_JSON} was not written (see {cal_flow.FAILED_JSON})")
            s.status = "problem"
            return s
        _status(s, [summary is not None, *shown], "the calibration (calibration.json and its plots)")
        return s

    def _calibration_surface(self, summary: dict[str, Any] | None, design: pd.DataFrame | None,
                             s: Section) -> bool:
        """The E_eq response surface refitted from the design table and calibration.json's model and
        ranges (every format and dpi); else the PNG bionic calibrate drew, said so in the page."""
        name = "calibration_surface.png"
        try:
            surface = _refit_calibration(summary, design)
        except (BionicError, KeyError, ValueError, TypeError, IndexError) as exc:
            if not self.copy(cal_flow.SURFACE_PNG, name):
                return False
            s.notes.append(f"{name}: copied as bionic calibrate drew it (PNG only, its resolution), not redrawn "
                           f"in the report's formats: {exc}")
            return True
        summary = summary or {}  # not None: _refit_calibration refuses that
        tera = (1e12, "10¹² N/m³")
        solution = {cal_flow.KN: float(summary["normal_stiffness_N_per_m3"]),
                    cal_flow.KT: float(summary["tangential_stiffness_N_per_m3"])}
        self.figure(rsm_plots.target_contour_figure, name, surface, float(summary["target_modulus_Pa"]), solution,
                    scale={cal_flow.KN: tera, cal_flow.KT: tera, cal_flow.RESPONSE: (1e9, "GPa")},
                    title=f"E_eq response surface ({surface.model} model) and the target modulus")
        return True

    def sliding_section(self) -> Section:
        s = Section("sliding", "Sliding: normal force smooth vs bumped, the stalk's normal displacement (Fig. 9) "
                    "and its spectrum", self.cmd("bionic doe"))
        choice = self.choice
        s.notes += self.run_notes
        runs = [(case, run) for case, run in (("smooth", choice.smooth), ("bumped", choice.bumped)) if run]
        if choice.smooth:
            s.notes.append(f"smooth: {choice.smooth.describe()}: {choice.reason_smooth}")
        if choice.bumped:
            s.notes.append(f"bumped: {choice.reason_bumped}")
        if choice.differences:
            s.notes.append("the two runs differ in settings: " + "; ".join(choice.differences))
        series = {case: tb.fig9_frame(run) for case, run in runs}
        if series:
            self.figure(fg.sliding_time_series_figure, "sliding_time_series.png", series)
            s.items.append(Item("sliding_time_series.png", "Fig. 9: (a) normal force of the bottom on the stalk, "
                                "(b) the tracked sphere's height about its linear trend, steady window"))
            limit = tb.spectrum_limit([run for _, run in runs], series)
            self.figure(fg.spectrum_figure, "sliding_spectrum.png", series, max_frequency_Hz=limit,
                        title="Amplitude spectrum of the stalk's normal displacement (Hann window)")
            s.items.append(Item("sliding_spectrum.png", "single-sided amplitude spectrum of the displacement in "
                                f"Fig. 9b, zero-padded {fg.SPECTRUM_PAD} x (interpolated between bins, as for the "
                                "dominant vibration frequency). A maximum is called a peak (triangle) only if it is "
                                f"at least {fg.PEAK_OVER_NOISE:g} x the median amplitude of the whole spectrum (up to "
                                "Nyquist: the noise floor) and at "
                                f"least {fg.PEAK_FLOOR_MM * 1e6:g} nm; otherwise the legend says 'no peak above the "
                                "noise'"))
            table = pd.concat([f.assign(case=c) for c, f in series.items()], ignore_index=True)
            s.items.append(Item(self.csv(table[["case", "time_s", "normal_force_N", "displacement_mm"]],
                                         "sliding_time_series.csv"), "the plotted time series", inline=False))
            spectra = []
            for c, f in series.items():
                freq, amp = fg.amplitude_spectrum(f["time_s"].to_numpy(), f["displacement_mm"].to_numpy(),
                                                  pad=fg.SPECTRUM_PAD)
                spectra.append(pd.DataFrame({"case": c, "frequency_Hz": freq, "amplitude_mm": amp}))
            s.items.append(Item(self.csv(pd.concat(spectra, ignore_index=True), "sliding_spectrum.csv"),
                                "the plotted spectra", inline=False))
            s.items.append(Item(self.csv(tb.compare_runs(choice), "sliding_runs.csv"),
                                "metrics of the runs shown (steady-window averages, metrics.json)", full=True))
        for case, run in runs:
            s.items += self._snapshots(case, run, s)
        for case, run in runs:
            self.headline[f"{case}_run"] = str(run.folder)
            for key in ("normal_force_total_mean_N", "normal_force_per_contact_mean_N", "contact_time_fraction",
                        "vibration_amplitude_m", "mass_loss_mg"):
                self.headline[f"{case}_{key}"] = run.metrics.get(key)
        if self.results is not None:
            design = self.results
            s.notes.append(f"{len(design)} runs in {doe_flow.RESULTS_CSV} (bionic doe)")
        if not choice.smooth:
            s.todo.append(f"Not run yet: the smooth plate. Produce with {self.cmd('bionic doe')} "
                          f"(or {self.cmd('bionic simulate')} --plate smooth).")
        if not choice.bumped:
            s.todo.append(f"Not run yet: a bumped plate. Produce with {self.cmd('bionic doe')} "
                          f"(or {self.cmd('bionic simulate')} --plate bumped).")
        s.status = "done" if len(runs) == 2 else "partial" if runs else "missing"
        return s

    def _snapshots(self, case: str, run: src.SlidingRun, s: Section) -> list[Item]:
        """Fig. 9a: snapshot frames of the run's trajectory dump (if the study asked for one)."""
        from bionic.report import trajectory as traj

        path = run.folder / traj.TRAJECTORY_DUMP
        if not path.is_file():
            return []
        frames = traj.read_trajectory(path)
        chosen = traj.pick_frames(frames)
        if not chosen:
            return []
        dt = float(run.metrics.get("timestep_s", math.nan))
        name = f"sliding_snapshots_{case}.png"
        self.figure(traj.snapshots_figure, name, chosen, dt,
                    title=f"{case}: the stalk seen along its axis, contact and disengagement")
        for written in traj.write_vtk_frames(chosen, self.staging, f"trajectory_{case}"):
            self.files.append(written.name)
        s.notes.append(f"{case}: {len(frames)} trajectory frames in {run.folder.name}/{traj.TRAJECTORY_DUMP} "
                       "(LAMMPS dump custom: OVITO opens it as is); the snapshots are also trajectory_"
                       f"{case}_<step>.vtk point clouds for ParaView (Glyph filter, scale by radius)")
        return [Item(name, f"Fig. 9a ({case}): the frames with the most and the fewest stalk spheres touching "
                           "the plate and two more evenly in time; stalk spheres blue, touching vermilion, "
                           "bump spheres grey")]

    def response_surface_section(self) -> Section:
        s = Section("response_surface", "Response surface and contour with design points and optimum (Fig. 10)",
                    self.cmd("bionic optimize"))
        prefix = _prefix(self.optimum)
        figures = (("response_surface.png", "Fig. 10: fitted response over the factors (3D and contour), design "
                    "points (size: replicates) and the optimum (star)"),
                   ("predicted_vs_actual.png", "predicted vs actual responses"),
                   ("residuals.png", "externally studentized residuals: (a) normal probability, (b) vs predicted, "
                    "(c) vs run order"))
        try:
            surface, optimum = _refit_design(self.optimum, self.results, self.study, self.response)
        except (BionicError, KeyError, ValueError, TypeError, IndexError) as exc:
            surface, optimum, reason = None, None, str(exc)
        shown = []
        for name, caption in figures:
            if surface is not None:  # redrawn: every format and dpi of the report
                build = {"response_surface.png": _surface_or_line, "predicted_vs_actual.png":
                         lambda f, _o: rsm_plots.predicted_vs_actual_figure(f),
                         "residuals.png": lambda f, _o: rsm_plots.residuals_figure(f)}[name]
                self.figure(build, name, surface, optimum)
            elif not self.copy(prefix + name, name):
                continue
            s.items.append(Item(name, caption))
            shown.append(name)
        if shown and surface is None:
            s.notes.append(f"{', '.join(shown)}: copied as bionic optimize drew them (PNG only, its resolution), "
                           f"not redrawn in the report's formats: {reason}")
        if self.optimum:
            stats = self.optimum.get("statistics") or {}
            s.notes.append(f"response: {labels.label(self.response)}, model {self.optimum.get('model')}: "
                           f"R^2 {_g(stats.get('r2'))}, "
                           f"adj. R^2 {_g(stats.get('adj_r2'))}, pred. R^2 {_g(stats.get('pred_r2'))}, "
                           f"{stats.get('df_resid', '?')} residual df")
            s.notes += [f"warning: {w}" for w in self.optimum.get("warnings", [])]
        for name, caption, inline in (("anova.csv", "ANOVA of the chosen model", True),
                                      ("fit_summary_models.csv", "fit summary: model statistics", True),
                                      ("fit_summary_sequential.csv", "fit summary: sequential sums of squares", False),
                                      ("fit_summary_lack_of_fit.csv", "fit summary: lack of fit", False),
                                      ("coefficients_coded.csv", "coefficients in coded units", True),
                                      ("coefficients_natural.csv", "coefficients in natural units", False),
                                      ("diagnostics.csv", "per-run diagnostics", False)):
            if self.copy(prefix + name, name):
                s.items.append(Item(name, caption, inline))
        if self.copy(opt_flow.REPORT_TXT, "fit_report.txt"):
            s.items.append(Item("fit_report.txt", "the whole printed analysis (bionic optimize)", inline=False))
        if self.results is not None:
            self.copy(doe_flow.RESULTS_CSV, "design_results.csv")
            s.items.append(Item(self.csv(tb.design_points(self.results, self.study, self.response),
                                         "design_points.csv"), "design points and their response"))
            s.items.append(Item("design_results.csv", "every metric of every design run (results.csv)", inline=False))
        else:
            s.todo.append(f"Not run yet: the design. Produce with {self.cmd('bionic doe')}.")
        if not self.optimum:
            s.todo.append(f"Not run yet: the response-surface analysis. Produce with {self.cmd('bionic optimize')}.")
        _status(s, [self.results is not None, self.optimum is not None, "response_surface.png" in shown], "")
        return s

    def optimum_section(self) -> Section:
        s = Section("optimum", "Optimisation result (Fig. 11)", self.cmd("bionic optimize"))
        if not self.optimum:
            s.todo.append(f"Not run yet: the optimisation. Produce with {self.cmd('bionic optimize')}.")
            return s
        opt = self.optimum
        ramps, desirability = tb.optimum_ramps(opt, self.results, self.study)
        self.figure(fg.optimum_ramps_figure, "optimum.png", ramps, desirability=desirability,
                    title=f"Optimum ({opt.get('goal')}) of {labels.label(str(opt.get('response')))}")
        s.items.append(Item("optimum.png", "Fig. 11: factor values at the optimum within the design range, "
                            "predicted response on its desirability ramp with the 95 % prediction interval, "
                            "smooth plate dashed"))
        s.items.append(Item(self.csv(tb.optimum_table(opt), "optimum.csv"), "the optimum"))
        if opt.get("on_edge") and not any("edge" in str(n) for n in opt.get("notes", []) or []):
            s.notes.append("the optimum lies on the edge of the design region ("
                           + ", ".join(f"{k} at its {v} limit" for k, v in (opt.get("edge") or {}).items())
                           + "): the best plate may lie outside the studied range")
        for note in opt.get("notes", []) or []:
            s.notes.append(str(note))
        if self.copy(opt_flow.CONFIRMATION_CSV, "confirmation.csv"):
            s.items.append(Item("confirmation.csv", "confirmation runs at the optimum (bionic optimize --confirm)",
                                inline=False))
        else:
            s.notes.append(f"no confirmation runs: {self.cmd('bionic optimize')} --confirm 2 runs them")
        self.headline.update({"optimum": opt.get("x"), "optimum_predicted": opt.get("predicted"),
                              "optimum_interval": opt.get("interval"), "optimum_on_edge": opt.get("on_edge"),
                              "change_vs_baseline_percent": opt.get("change_vs_baseline_percent")})
        s.status = "done"
        return s

    def plates_section(self) -> Section:
        """Which plate: the smooth, the force-optimal and the wear-optimal plate in one table and
        figure (both responses predicted and confirmed at each), with the wear mechanism named."""
        wear = self.wear_response
        s = Section("plates", "Which plate: smooth, force-optimal and wear-optimal", self.cmd("bionic study"))
        if wear == "none":
            s.todo.append("Switched off: design.wear_response is none, so only the design response is optimised. "
                          f"Produce with {self.cmd('bionic study')} --set design.wear_response=COLUMN.")
            return s
        force = self.response
        if not self.optimum:
            s.todo.append(f"Not run yet: the design response's optimum. Produce with {self.cmd('bionic optimize')} "
                          "--confirm 2 (or bionic study).")
        if self.wear_optimum and self.wear_optimum.get("goal") != "min":
            s.notes.append(f"{folder_note(wear)} holds an optimum for goal {self.wear_optimum.get('goal')!r}, "
                           "not the least wear: not shown as the wear-optimal plate.")
            self.wear_optimum = None
        if not self.wear_optimum:
            s.todo.append(f"Not run yet: the wear optimum ({wear}). Produce with {self.cmd('bionic optimize')} "
                          f"--response {wear} --goal min --confirm 2 (or bionic study).")
        if not self.optimum or not self.wear_optimum:
            s.status = "partial" if self.optimum or self.wear_optimum else "missing"
            return s
        surfaces: dict[str, rsm.ResponseSurface | None] = {}
        for role, optimum, response in (("force", self.optimum, force), ("wear", self.wear_optimum, wear)):
            try:
                surfaces[role] = _refit_design(optimum, self.results, self.study, response)[0]
            except (BionicError, KeyError, ValueError, TypeError, IndexError) as exc:
                surfaces[role] = None
                s.notes.append(f"{labels.describe(response)}: not predicted at the other optimum ({exc})")
        factors = [(f.name, opt_flow.unit_of(f.path)) for f in self.study.design.factors]
        table, runs = pl.which_plate_table(
            force, wear, factors, force_optimum=pl.Optimum(self.optimum, self.confirmation),
            wear_optimum=pl.Optimum(self.wear_optimum, self.wear_confirmation), surfaces=surfaces,
            results=self.results)
        self.plates = table
        columns = pl.columns_for(force, wear)
        factor_columns = [f"{n}_{u}" if u else n for n, u in factors]
        self.figure(fg.plates_figure, "which_plate.png", table, runs, columns=columns,
                    labels_by_role={"force": labels.label(force), "wear": labels.label(wear)},
                    factor_columns=factor_columns)
        s.items.append(Item("which_plate.png", "The smooth, the force-optimal and the wear-optimal plate: (a) "
                            f"{labels.describe(force)}, (b) {labels.describe(wear)}; bars: mean of the runs at the "
                            "plate (confirmation runs; smooth: its baseline run), dots: single runs, diamonds: the "
                            "response surface's prediction with its 95 % prediction interval of one run, text: "
                            "change vs smooth (of the runs; hatched bar: no run, the prediction's)"))
        s.items.append(Item(self.csv(pl.summary_table(table, force, wear), "which_plate_summary.csv"),
                            "the three plates: factors, both responses predicted [95 % prediction interval of one "
                            "run], the mean of the confirmation runs (smooth: its baseline run), change vs smooth "
                            "(of the runs; of the prediction in brackets), edge of the design region", full=True))
        s.items.append(Item(self.csv(table, "which_plate.csv"), "the same as numbers, one column each", inline=False))
        s.items.append(Item(self.csv(runs, "which_plate_runs.csv"), "every run shown (plate, response, value)",
                            inline=False))
        folder = opt_flow.response_dir(Path("."), wear).as_posix()
        if self.copy(f"{folder}/{opt_flow.CONFIRMATION_CSV}", "wear_confirmation.csv"):
            s.items.append(Item("wear_confirmation.csv", "confirmation runs at the wear optimum", inline=False))
        if self.copy(f"{folder}/{opt_flow.REPORT_TXT}", "wear_fit_report.txt"):
            s.items.append(Item("wear_fit_report.txt", f"the whole analysis of {wear} (bionic optimize)", inline=False))
        mech = pl.mechanism_of(wear, self.study.wear.pressure_exponent, self.study.wear.engagement_length_mm)
        self.mechanism = mech
        s.notes.append(f"force response: {labels.label(force)}; wear response: {labels.label(wear)} = {mech.describe()} "
                       f"at the study's K (a scale: only its ratio to the smooth plate is a prediction)")
        s.notes.append(f"{mech.key}: {mech.discretisation()} (docs/wear-mechanisms.md)")
        ratio = pl.archard_ratio(pl.Optimum(self.wear_optimum, self.wear_confirmation), self.results)
        self.archard_ratio = ratio
        s.notes.append("caveat: plain Archard (mass_loss_mg: dV = K/H Fn ds, the same load and sliding distance on every "
                       "plate) gives no such drop: its bumped/smooth ratio is"
                       + (f" {ratio:.3g} at the wear-optimal plate's confirmation runs" if math.isfinite(ratio) else " ~1")
                       + f", so the wear-optimal plate is a prediction of the {mech.name}, not of Archard")
        separation = pl.wear_separation(table, force, wear)
        self.separation = separation
        if separation is not None:
            s.notes.append(pl.separation_text(separation, labels.unit(wear)))
        for plate, role, mean, low, high in pl.outside_interval(table, force, wear):
            response = force if role == "force" else wear
            s.notes.append(f"{plate}: the confirmation runs' mean of {labels.describe(response)} ({_g(mean)} "
                           f"{labels.unit(response)}) lies outside the 95 % prediction interval of one run "
                           f"[{_g(low)}, {_g(high)}]: the surface mispredicts this plate")
        self.idle = {}
        for plate, opt, folder_rel in (("force-optimal", self.optimum, "."), ("wear-optimal", self.wear_optimum, folder)):
            analysis = next((a for a in opt.get("analyses", []) or [] if a.get("response") == opt.get("response")), {})
            anova = src.read_csv_file(self.study_dir / folder_rel / f"{_prefix(opt)}anova.csv")
            idle = pl.idle_factors(anova, analysis.get("letters") or {})
            self.idle[plate] = idle
            for factor, p in idle.items():
                s.notes.append(f"{plate}: no term with {factor} is significant in the model of "
                               f"{labels.describe(str(opt.get('response')))} (smallest p = {p:.2g}): {factor} = "
                               f"{_g((opt.get('x') or {}).get(factor))} at the optimum is not an effect of {factor}; "
                               "any value in the design range predicts the same within the noise")
            if opt.get("on_edge"):
                s.notes.append(f"{plate}: on the edge of the design region ("
                               + ", ".join(f"{k} at its {v} limit" for k, v in (opt.get("edge") or {}).items())
                               + "): the best plate may lie outside the studied range")
            conf = opt.get("confirmation") or {}
            if conf:
                s.notes.append(f"{plate}: {conf.get('runs')} confirmation run(s) of {labels.describe(str(opt.get('response')))}, "
                               f"mean {_g(conf.get('mean'))} "
                               f"{'inside' if conf.get('mean_inside_interval') else 'OUTSIDE'} the 95 % prediction "
                               f"interval of their mean [{_g((conf.get('interval_mean_of_runs') or ['?', '?'])[0])}, "
                               f"{_g((conf.get('interval_mean_of_runs') or ['?', '?'])[1])}]")
            else:
                s.notes.append(f"{plate}: no confirmation runs (bionic optimize --confirm N, or bionic study)")
            s.notes += [f"{plate}: warning: {w}" for w in opt.get("warnings", []) or []]
        rows = table.set_index("plate")
        self.headline.update({"wear_response": wear, "wear_mechanism": mech.describe(),
                              "wear_discretisation_flagged": mech.flagged,
                              "wear_optimum": self.wear_optimum.get("x"),
                              "wear_optimum_predicted": self.wear_optimum.get("predicted"),
                              "wear_optimum_interval": self.wear_optimum.get("interval"),
                              "wear_optimum_on_edge": self.wear_optimum.get("on_edge"),
                              "archard_ratio_at_wear_optimum": ratio,
                              "wear_optima_separated": separation.separated if separation else None})
        for plate in ("force-optimal", "wear-optimal"):
            if plate in rows.index:
                key = plate.replace("-", "_")
                for role in ("force", "wear"):
                    self.headline[f"{key}_{role}_change_confirmed_percent"] = rows.loc[plate, columns[f"{role}_change_confirmed"]]
                    self.headline[f"{key}_{role}_change_predicted_percent"] = rows.loc[plate, columns[f"{role}_change_predicted"]]
        s.status = "done" if self.wear_confirmation is not None and self.confirmation is not None else "partial"
        if s.status == "partial":
            s.todo.append("Partly missing: confirmation runs at an optimum. Produce with "
                          f"{self.cmd('bionic study')} (or bionic optimize ... --confirm 2).")
        return s

    def wear_section(self) -> Section:
        s = Section("wear", "Wear: Archard volume and mass loss smooth vs bumped (Fig. 12), wear maps, VTK",
                    self.cmd("bionic doe"))
        choice = self.choice
        runs = [(case, run) for case, run in (("smooth", choice.smooth), ("bumped", choice.bumped)) if run]
        if not runs:
            s.todo.append(f"Not run yet: sliding runs. Produce with {self.cmd('bionic doe')} "
                          f"(or {self.cmd('bionic simulate')} --plate smooth / --plate bumped).")
            return s
        table = tb.wear_table(runs)
        s.items.append(Item(self.csv(table, "wear.csv"), "simulated wear of the runs shown"))
        duration = float(table["test_duration_h"].iloc[0])
        self.figure(fg.wear_bars_figure, "wear_bars.png", table, measured=tb.measured(),
                    volume_label=f"Archard volume over {duration:g} h (mm³)")
        s.items.insert(0, Item("wear_bars.png", f"Fig. 12: Archard volume and mass loss over the test duration "
                                                f"({duration:g} h), simulated next to the paper's measurement "
                                                f"(3.3; bumped = the optimised plate there)"))
        panels: list[dict[str, Any]] = []
        for case, run in runs:
            s.items += self._wear_maps(case, run, s, panels)
        if panels:
            extent = tb.union_extent([p.pop("extent") for p in panels])
            self.figure(fg.wear_maps_figure, "wear_map.png", panels, extent_mm=extent,
                        label=f"Archard depth over {duration:g} h (µm), square-root scale")
            s.items.insert(1, Item("wear_map.png", "Plate wear seen from above, smooth and bumped on one colour scale: "
                                   "the per-triangle Archard depth over the test duration averaged over "
                                   f"{fg.WEAR_BIN_MM:g} mm bins (each triangle's volume spread over its area) and smoothed "
                                   f"by a Gaussian of {fg.WEAR_SMOOTH_MM:g} mm (the engine assigns each contact to one "
                                   "facet, which otherwise shows as the mesh's pattern); white: no wear; bump outlines "
                                   "grey; zoomed to the worn region + 3 mm"))
        s.notes.append("VTK: the plate's top surface (plate.stl of the run) as triangles (legacy VTK 4.2, meshio) in metres with per-triangle "
                       "CELL_DATA: archard_depth_m / archard_volume_m3 (simulated time), archard_depth_test_m "
                       "(over the test duration), contact_time_s, finnie_integral_N_m, body (0 flat, k bump k-1) "
                       "and body_archard_volume_m3 (the whole bump's volume on each of its triangles). Open in "
                       "ParaView, colour by a cell array.")
        if not choice.smooth:
            s.todo.append(f"Not run yet: the smooth plate. Produce with {self.cmd('bionic simulate')} --plate smooth.")
        if not choice.bumped:
            s.todo.append(f"Not run yet: a bumped plate. Produce with {self.cmd('bionic simulate')} --plate bumped.")
        for case, run in runs:
            self.headline[f"{case}_archard_volume_m3"] = run.metrics.get("archard_volume_m3")
        s.status = "done" if len(runs) == 2 else "partial"
        return s

    def _wear_maps(self, case: str, run: src.SlidingRun, s: Section, panels: list[dict[str, Any]]) -> list[Item]:
        items: list[Item] = []
        plate = tb.plate_wear(run)
        if plate is None:
            s.notes.append(f"{case}: no {SLIDING_FILES['plate_stl']} / {SLIDING_FILES['wear_triangles_csv']} in {run.folder.name}; no wear map")
            return items
        vectors_m, wear = plate
        scale = tb.duration_scale(run.metrics)
        depth_um = wear["archard_depth_m"].to_numpy() * scale * 1e6
        extent = tb.worn_extent(wear, depth_um, vectors_m)
        panel: dict[str, Any] = {"title": f"{case}: {run.describe()}", "vectors_mm": vectors_m * 1e3,
                                 "volume": depth_um * wear["area_m2"].to_numpy() * 1e6 if "area_m2" in wear.columns
                                 else depth_um * tb.triangle_areas_mm2(vectors_m * 1e3),
                                 "extent": extent or tb.plate_extent(vectors_m), "bumps": []}
        panels.append(panel)
        bodies = src.read_csv_file(run.folder / SLIDING_FILES["wear_bodies_csv"])
        cell = tb.plate_cell_data(wear, bodies, depth_um)
        frame = tb.bump_wear(bodies, scale) if run.metrics.get("bump_diameter_m", 0.0) > 0 else None
        if frame is not None:
            d_mm = float(run.metrics["bump_diameter_m"]) * 1e3
            panel["bumps"] = [(x, y, d_mm) for x, y in zip(frame["x_mm"], frame["y_mm"])]
            worn = frame[frame["archard_volume_m3"] > 0]
            box = worn if len(worn) else frame
            extent_b = (box["x_mm"].min() - d_mm, box["x_mm"].max() + d_mm,
                        box["y_mm"].min() - d_mm, box["y_mm"].max() + d_mm)
            bname = f"bump_wear_{case}.png"
            self.figure(fg.bump_map_figure, bname, frame, "archard_volume_test_mm3",
                        label=f"Archard volume, {run.metrics.get('test_duration_h', 0):g} h (mm³)",
                        diameter_mm=d_mm, title=f"{case}: wear per bump", extent_mm=extent_b)
            items.append(Item(bname, f"{case}: Archard volume of each bump over the test duration (true-size "
                                     "discs, outlined; white: not touched)"))
            items.append(Item(self.csv(frame, f"wear_bumps_{case}.csv"), f"{case}: wear per bump", inline=False))
        vtk_name = f"plate_wear_{case}.vtk"
        write_plate_vtk(self.staging / vtk_name, vectors_m, cell, title=f"bionic plate wear {case} {run.folder.name}")
        self.files.append(vtk_name)
        items.append(Item(vtk_name, f"{case}: the plate with per-triangle wear for ParaView"))
        items.append(Item(self.csv(wear, f"wear_triangles_{case}.csv"), f"{case}: wear per triangle", inline=False))
        return items

    def hertz_section(self) -> Section:
        s = Section("hertz", "Hertz contact analysis (Fig. 7)", self.cmd("bionic hertz"))
        table = src.read_csv_file(self.study_dir / HERTZ_DIR / hertz_flow.CSV_NAME)
        if table is not None:  # redrawn from the table: every format and dpi of the report
            self.figure(fg.hertz_figure, "hertz.png", table, hertz_flow.PAPER_FIG7)
        shown = [table is not None or self.copy(f"{HERTZ_DIR}/{hertz_flow.PNG_NAME}", "hertz.png"),
                 self.copy(f"{HERTZ_DIR}/{hertz_flow.CSV_NAME}", "hertz.csv"),
                 self.copy(f"{HERTZ_DIR}/{hertz_flow.JSON_NAME}", "hertz.json")]
        if shown[0]:
            s.items.append(Item("hertz.png", "Fig. 7: contact area and peak pressure vs bump radius, grain and stalk"))
        if self.hertz:
            s.items.append(Item(self.csv(tb.hertz_summary(self.hertz), "hertz_summary.csv"), "headline numbers"))
            for r in self.hertz.get("readings", []) or []:
                if isinstance(r, dict):
                    s.notes.append(f"reading '{r.get('reading')}': {r.get('statement')} -> "
                                   f"{'a decrease' if r.get('gives_decrease') else 'no decrease'}: {r.get('physics')}")
            if self.hertz.get("limit_radius_to_zero"):
                s.notes.append(str(self.hertz["limit_radius_to_zero"]))
        if shown[1]:
            s.items.append(Item("hertz.csv", "the curves", inline=False))
        if shown[2]:
            s.items.append(Item("hertz.json", "all numbers", inline=False))
        s.notes.append("definitions and the paper's numbers: docs/hertz.md")
        _status(s, shown, "")
        if s.status != "done":
            s.todo.append(f"Not run yet: {', '.join(n for n, ok in zip(('hertz.png', 'hertz.csv', 'hertz.json'), shown) if not ok)}. "
                          f"Produce with {self.cmd('bionic hertz')}.")
        return s

    def reconcile_section(self) -> Section:
        s = Section("reconcile", "Reconcile: simulation vs measurement", self.cmd("bionic reconcile") + " --measured FILE")
        data = src.read_json_file(self.study_dir / RECONCILE_DIR / rec_flow.RECONCILE_JSON)
        folder = RECONCILE_DIR
        shown = [self.copy(f"{folder}/{rec_flow.PLOT_PNG}", "reconcile_measured_vs_predicted.png"),
                 self.copy(f"{folder}/{rec_flow.REPORT_MD}", "reconcile.md"),
                 self.copy(f"{folder}/{rec_flow.ROWS_CSV}", "reconcile_rows.csv"),
                 self.copy(f"{folder}/{rec_flow.CANDIDATES_CSV}", "reconcile_candidates.csv"),
                 self.copy(f"{folder}/{rec_flow.RECONCILE_JSON}", "reconcile.json")]
        if data:
            s.notes.append(f"verdict: {data.get('verdict')}: {data.get('words')}")
            self.headline["reconcile_verdict"] = data.get("verdict")
        for name, caption, inline, ok in zip(
                ("reconcile_measured_vs_predicted.png", "reconcile.md", "reconcile_rows.csv",
                 "reconcile_candidates.csv", "reconcile.json"),
                ("measured vs predicted, before and after the named effect", "the reconcile report",
                 "measured and predicted values per experiment", "candidate effects", "all numbers"),
                (True, True, True, True, False), shown):
            if ok:
                s.items.append(Item(name, caption, inline))
        if not any(shown):
            s.todo.append(f"Not run yet (optional): compare with measurements. Produce with "
                          f"{self.cmd('bionic reconcile')} --measured FILE.")
            return s
        s.status = "done" if data and shown[0] else "partial"
        return s

    def definitions_section(self) -> Section:
        s = Section("definitions", "Definitions", "")
        goal = (self.optimum or {}).get("goal") or self.study.design.goal
        table = paper_table.definitions_table(
            self.response, str(goal), self.choice,
            series_note="z of the tracked sphere (bottom strand, mid-length) minus its linear trend over the steady "
                        "window, the signal vibration_amplitude_m and the spectrum are computed from; time from the "
                        "start of the steady window",
            wear_note="the simulated Archard rate (archard_volume_m3 / steady_time_s) times wear.test_duration_h, the "
                      "same linear scaling as mass_loss_mg")
        s.items.append(Item(self.csv(table, "definitions.csv"), "what the numbers mean", full=True))
        s.status = "done"
        return s

    def paper_section(self) -> Section:
        s = Section("paper", "Paper vs simulation", "")
        table = paper_table.comparison_table(
            calibration=self.calibration, optimum=self.optimum, choice=self.choice, hertz=self.hertz,
            response=self.response, study_name=self.args or "", load_mode=self.study.sliding.load_mode)
        s.items.append(Item(self.csv(table, "paper_vs_simulation.csv"), "Lubricants 2025, 13(11), 490 next to this study",
                            full=True))
        filled = int((table["simulation"].astype(str) != "").sum())
        s.notes.append(f"{filled} of {len(table)} paper numbers have a simulated counterpart in this study folder; "
                       "empty cells are parts not run yet (the comment names the command).")
        s.status = "done" if filled == len(table) else "partial" if filled else "missing"
        return s


# ------------------------------------------------------------------------ data helpers
def _g(value: Any) -> str:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return "?"
    return f"{number:.4g}" if math.isfinite(number) else "?"


def _pct_text(value: Any) -> str:
    try:
        return f"{100 * float(value):+.2f} %"
    except (TypeError, ValueError):
        return "error unknown"


def _status(section: Section, present: list[bool], what: str) -> None:
    section.status = "done" if all(present) else "partial" if any(present) else "missing"
    if section.status == "missing" and what:
        section.todo.append(f"Not run yet: {what}. Produce with {section.command}.")
    elif section.status == "partial" and what:
        section.todo.append(f"Partly missing: {what}. Produce with {section.command}.")


def _prefix(optimum: dict[str, Any] | None) -> str:
    """File prefix `bionic optimize` uses for several responses (none for one)."""
    if not optimum or len(optimum.get("analyses", []) or []) <= 1:
        return ""
    return f"{opt_flow._safe_name(str(optimum.get('response')))}_"


def _close(refit: float, recorded: Any, what: str) -> None:
    """Refuse a refit that does not reproduce a number the producer recorded (1e-6 relative)."""
    if not math.isclose(float(refit), float(recorded), rel_tol=1e-6, abs_tol=1e-12):
        raise DataError(f"refitting gives {what} {float(refit):.6g}, the file says {float(recorded):.6g} "
                        "(the data or model changed since)")


def _refit_calibration(summary: dict[str, Any] | None, design: pd.DataFrame | None) -> rsm.ResponseSurface:
    """The E_eq surface `bionic calibrate` fitted, refitted from calibration_design.csv with the
    model, coding ranges and region calibration.json records; checked against its R^2 and
    prediction at the solution. DataError (the reason) if the study folder lacks any of it."""
    if not summary or design is None or "design" not in summary:
        raise DataError(f"{cal_flow.CALIBRATION_JSON} or {cal_flow.DESIGN_CSV} lacks the design (an older study)")
    spec = summary["design"]
    factors = [cal_flow.KN, cal_flow.KT]
    surface = rsm.fit_response_surface(design, factors, cal_flow.RESPONSE, model=str(spec["model"]),
                                       ranges={f: tuple(spec["factorial_levels"][f]) for f in factors},
                                       region={f: tuple(spec["region"][f]) for f in factors})
    _close(surface.r2, summary["fit"]["r2"], "R^2")
    solution = {cal_flow.KN: [float(summary["normal_stiffness_N_per_m3"])],
                cal_flow.KT: [float(summary["tangential_stiffness_N_per_m3"])]}
    _close(surface.predict(pd.DataFrame(solution))[0], summary["predicted_modulus_Pa"], "E_eq at the solution")
    return surface


def _refit_design(optimum: dict[str, Any] | None, results: pd.DataFrame | None, study: Study,
                  response: str) -> tuple[rsm.ResponseSurface, rsm.Optimum]:
    """The surface `bionic optimize` chose for `response`, refitted from results.csv (baseline rows
    left out, as optimize does) with optimum.json's terms and the study's coding ranges, checked
    against the recorded coded coefficients; and the recorded optimum. DataError if not possible."""
    if not optimum or results is None:
        raise DataError(f"no {opt_flow.OPTIMUM_JSON} or {doe_flow.RESULTS_CSV}")
    analysis = next((a for a in optimum.get("analyses", []) or [] if a.get("response") == response), None)
    if analysis is None or not analysis.get("letters") or not analysis.get("terms"):
        raise DataError(f"{opt_flow.OPTIMUM_JSON} does not record the model's terms (an older study)")
    letters = analysis["letters"]
    factors = [str(letters[k]) for k in sorted(letters)]
    ranges = {f.name: (f.low, f.high) for f in doe_flow.design_factors(study)}
    data, _ = doe_flow.split_baseline(results)
    surface = rsm.fit_response_surface(data, factors, response, ranges=ranges if set(factors) <= set(ranges) else None,
                                       terms=[t for t in analysis["terms"] if t != "Intercept"],
                                       _label=str(analysis.get("model") or "custom"))
    recorded = analysis.get("coefficients_coded") or {}
    refit = surface.coefficients_coded
    if set(recorded) != set(refit.index):
        raise DataError(f"refitting gives the terms {', '.join(refit.index)}, {opt_flow.OPTIMUM_JSON} has "
                        f"{', '.join(recorded)}")
    for term, value in recorded.items():
        _close(refit[term], value, f"the coded coefficient {term}")
    o = analysis["optimum"]
    chosen = rsm.Optimum(goal=str(o["goal"]), x={k: float(v) for k, v in o["x"].items()},
                         x_coded={k: float(v) for k, v in (o.get("x_coded") or {}).items()},
                         predicted=float(o["predicted"]), interval=tuple(o["interval"]),
                         confidence=tuple(o.get("confidence_interval") or o["interval"]),
                         on_edge=bool(o.get("on_edge")), edge=dict(o.get("edge") or {}))
    return surface, chosen


def _surface_or_line(surface: rsm.ResponseSurface, optimum: rsm.Optimum | None) -> Any:
    """Fig. 10 as bionic optimize draws it (labels with units from bionic.report.labels)."""
    if len(surface.factors) == 1:
        return rsm_plots.line_figure(surface, optimum)
    return rsm_plots.surface_figure(surface, optimum)


# ------------------------------------------------------------------------ the workflow
_SECTION_ORDER = ("paper", "calibration", "sliding", "response_surface", "optimum", "plates", "wear", "hertz",
                  "reconcile", "definitions")
_TITLES = {"paper": "Paper vs simulation", "calibration": "Stalk calibration", "sliding": "Sliding (Fig. 9)",
           "response_surface": "Response surface (Fig. 10)", "optimum": "Optimisation result (Fig. 11)",
           "plates": "Which plate",
           "wear": "Wear (Fig. 12)", "hertz": "Hertz contact analysis (Fig. 7)",
           "reconcile": "Reconcile", "definitions": "Definitions"}


def _stale_staging(study_dir: Path) -> None:
    """Remove staging folders of report builds that are no longer running."""
    for folder in study_dir.glob(".report-*"):
        try:
            pid = int(folder.name.split("-")[2])
        except (IndexError, ValueError):
            continue
        alive = True
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            alive = False
        except PermissionError:
            alive = True
        if not alive or pid == os.getpid():
            shutil.rmtree(folder, ignore_errors=True)


def build_report(study: Study, study_dir: Path, *, out: Path | None = None, command_args: str = "",
                 options: FigureOptions | None = None, study_file: str | None = None) -> ReportResult:
    """Write `<study_dir>/report/` (HTML + PNG + CSV + VTK) from the files in the study folder;
    `out` also gets a copy of the HTML. `command_args` is appended to the commands a missing part
    names (e.g. the study file and --workspace)."""
    study_dir = Path(study_dir)
    if not study_dir.is_dir():
        raise DataError(f"study folder {study_dir}: does not exist (run a bionic command for study "
                        f"{study.name!r} first, or pass the --workspace it used)")
    _stale_staging(study_dir)
    tag = f"{os.getpid()}-{uuid.uuid4().hex[:8]}"
    staging = study_dir / f".report-new-{tag}"
    staging.mkdir()
    try:
        builder = _Builder(study, study_dir, staging, command_args, options or FigureOptions())
        sections: dict[str, Section] = {}
        builder.load()
        for key, make in (("calibration", builder.calibration_section), ("sliding", builder.sliding_section),
                          ("response_surface", builder.response_surface_section),
                          ("optimum", builder.optimum_section), ("plates", builder.plates_section),
                          ("wear", builder.wear_section),
                          ("hertz", builder.hertz_section), ("reconcile", builder.reconcile_section),
                          ("definitions", builder.definitions_section), ("paper", builder.paper_section)):
            written = len(builder.files)
            try:
                section = make()
            except (BionicError, OSError, KeyError, ValueError, TypeError) as exc:
                for name in builder.files[written:]:  # a failed section leaves none of its files
                    (staging / name).unlink(missing_ok=True)
                del builder.files[written:]
                section = Section(key, _TITLES[key], "", status="problem",
                                  problems=[f"{exc.__class__.__name__}: {exc}"])
            if builder.problems.get(key):
                section.problems += builder.problems[key]
                section.status = "problem"
            sections[key] = section
        ordered = [sections[k] for k in _SECTION_ORDER]
        html_path = staging / REPORT_HTML
        choice = builder.choice
        front = build_front(study, study_file=study_file, choice=choice, calibration=builder.calibration,
                            optimum=builder.optimum, results=builder.results, hertz=builder.hertz,
                            plates=builder.plates, mechanism=builder.mechanism, archard_ratio=builder.archard_ratio,
                            separation=builder.separation, idle=builder.idle,
                            engine=tb.engine_version([r.folder for r in (choice.smooth, choice.bumped) if r]
                                                     if choice else []))
        write_html(staging, ordered, html_path, title=f"bionic report — {study.name}", source=str(study_dir),
                   front=front)
        final = study_dir / REPORT_DIR
        old = study_dir / f".report-old-{tag}"
        if final.exists():
            os.replace(final, old)
        os.replace(staging, final)
        shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    files = {name: final / name for name in dict.fromkeys(builder.files)}
    result = ReportResult(final / REPORT_HTML, final, ordered, files, builder.headline)
    if out is not None:
        result.out = atomic_write_bytes(Path(out), (final / REPORT_HTML).read_bytes())
    return result


def run_report(session: "Session", out: Path | None = None, command_args: str = "",
               options: FigureOptions | None = None) -> ReportResult:
    """`bionic report` for a session (also the last step of `bionic study`)."""
    return build_report(session.study, session.study_dir, out=out, command_args=command_args, options=options)
