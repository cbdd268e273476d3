"""Sliding (Fig. 9): the chosen smooth and bumped runs' normal force and the stalk's normal
displacement over the steady window, its amplitude spectrum, the runs' metrics side by side,
and trajectory snapshots if the study dumped them."""

from __future__ import annotations

import math

import pandas as pd

from bionic import study_files as sf
from bionic.kinds.sliding import FILES as SLIDING_FILES
from bionic.kinds.sliding import KIND as SLIDING
from bionic.metrics.sliding import amplitude_spectrum
from bionic.report import figures as fg
from bionic.report import front
from bionic.report import sources as src
from bionic.report import tables as tb
from bionic.report import trajectory as traj
from bionic.report.context import Context, Facts, Inputs, SectionSpec
from bionic.report.html import Item, Section

KEY = "sliding"


def build(ctx: Context) -> tuple[Section, Facts]:
    inp = ctx.inputs
    headline: dict[str, object] = {}
    s = Section(
        KEY,
        "Sliding: normal force smooth vs bumped, the stalk's normal displacement (Fig. 9) and its spectrum",
        ctx.cmd("bionic doe"),
    )
    choice = inp.choice
    s.notes += inp.run_notes
    runs = [(case, run) for case, run in (("smooth", choice.smooth), ("bumped", choice.bumped)) if run]
    if choice.smooth:
        s.notes.append(f"smooth: {choice.smooth.describe()}: {choice.reason_smooth}")
    if choice.bumped:
        s.notes.append(f"bumped: {choice.reason_bumped}")
    if choice.differences:
        s.notes.append("the two runs differ in settings: " + "; ".join(choice.differences))
    series = {case: tb.fig9_frame(run) for case, run in runs}
    if series:
        ctx.figure(fg.sliding_time_series_figure, "sliding_time_series.png", series)
        s.items.append(
            Item(
                "sliding_time_series.png",
                "Fig. 9: (a) normal force of the bottom on the stalk, "
                "(b) the tracked sphere's height about its linear trend, steady window",
            )
        )
        limit = tb.spectrum_limit([run for _, run in runs], series)
        ctx.figure(
            fg.spectrum_figure,
            "sliding_spectrum.png",
            series,
            max_frequency_Hz=limit,
            title="Amplitude spectrum of the stalk's normal displacement (Hann window)",
        )
        s.items.append(
            Item(
                "sliding_spectrum.png",
                "single-sided amplitude spectrum of the displacement in "
                f"Fig. 9b, zero-padded {fg.SPECTRUM_PAD} x (interpolated between bins, as for the "
                "dominant vibration frequency). A maximum is called a peak (triangle) only if it is "
                f"at least {fg.PEAK_OVER_NOISE:g} x the median amplitude of the whole spectrum (up to "
                "Nyquist: the noise floor) and at "
                f"least {fg.PEAK_FLOOR_MM * 1e6:g} nm; otherwise the legend says 'no peak above the "
                "noise'",
            )
        )
        s.notes += _peak_notes(inp, runs, series)
        table = pd.concat([f.assign(case=c) for c, f in series.items()], ignore_index=True)
        s.items.append(
            Item(
                ctx.csv(table[["case", "time_s", "normal_force_N", "displacement_mm"]], "sliding_time_series.csv"),
                "the plotted time series",
                inline=False,
            )
        )
        spectra = []
        for c, f in series.items():
            freq, amp = amplitude_spectrum(f["time_s"].to_numpy(), f["displacement_mm"].to_numpy(), pad=fg.SPECTRUM_PAD)
            spectra.append(pd.DataFrame({"case": c, "frequency_Hz": freq, "amplitude_mm": amp}))
        s.items.append(
            Item(
                ctx.csv(pd.concat(spectra, ignore_index=True), "sliding_spectrum.csv"),
                "the plotted spectra",
                inline=False,
            )
        )
        s.items.append(
            Item(
                ctx.csv(tb.compare_runs(choice), "sliding_runs.csv"),
                "metrics of the runs shown (steady-window averages, metrics.json)",
                full=True,
            )
        )
    dumped = 0
    for case, run in runs:
        shown = _snapshot_run(inp, case, run)
        if shown is not None:
            items = _snapshots(ctx, case, shown, s, run)
            s.items += items
            dumped += bool(items)
    if runs and not dumped:
        s.notes.append(
            "no snapshots (Fig. 9a): no sliding run of this study has a trajectory dump "
            f"(sliding.trajectory_rate_Hz = {inp.study.sliding.trajectory_rate_Hz:g}); "
            f"{ctx.cmd('bionic simulate')} --plate bumped --set sliding.trajectory_rate_Hz=500 makes one, "
            "and the next report draws it"
        )
    for case, run in runs:
        headline[f"{case}_run"] = str(run.folder)
        for key in (
            "normal_force_total_mean_N",
            "normal_force_per_contact_mean_N",
            "contact_time_fraction",
            "vibration_amplitude_m",
            "mass_loss_mg",
        ):
            headline[f"{case}_{key}"] = run.metrics.get(key)
    if inp.results is not None:
        s.notes.append(f"{len(inp.results)} runs in {sf.RESULTS_CSV} (bionic doe)")
    if not choice.smooth:
        s.todo.append(
            f"Not run yet: the smooth plate. Produce with {ctx.cmd('bionic doe')} "
            f"(or {ctx.cmd('bionic simulate')} --plate smooth)."
        )
    if not choice.bumped:
        s.todo.append(
            f"Not run yet: a bumped plate. Produce with {ctx.cmd('bionic doe')} "
            f"(or {ctx.cmd('bionic simulate')} --plate bumped)."
        )
    s.status = "done" if len(runs) == 2 else "partial" if runs else "missing"
    return s, Facts(headline)


def _peak_notes(inp: Inputs, runs: list[tuple[str, src.SlidingRun]], series: dict[str, pd.DataFrame]) -> list[str]:
    """Each run's dominant vibration frequency with the spectrum's resolution (1 / window) and the
    spread of the same plate's replicates (design or confirmation runs at its factor values)."""
    notes = []
    for case, run in runs:
        peak = float(run.metrics.get("vibration_frequency_Hz", math.nan))
        if not (math.isfinite(peak) and peak > 0):
            continue
        resolution = fg.frequency_resolution_Hz(series[case]["time_s"].to_numpy())
        window = 1.0 / resolution if math.isfinite(resolution) and resolution > 0 else math.nan
        replicates = _replicate_values(inp, run, "vibration_frequency_Hz")
        spread = (
            f"; runs of the same plate: {', '.join(f'{v:.0f}' for v in replicates)} Hz"
            f" (range {max(replicates) - min(replicates):.0f} Hz)"
            if len(replicates) >= 2
            else ""
        )
        notes.append(
            f"{case}: dominant vibration frequency {peak:.0f} Hz, resolved to no better than 1/window = "
            f"{resolution:.2g} Hz (steady window {window:.3g} s; zero padding interpolates, it does not "
            f"resolve){spread}: read it as a band, not a precise frequency"
        )
    return notes


def _replicate_values(inp: Inputs, run: src.SlidingRun, column: str) -> list[float]:
    """`column` of every design or confirmation run at `run`'s factor values (its replicates)."""
    values: list[float] = []
    factors = {k: v for k, v in run.factors.items() if math.isfinite(v)}
    for frame in (inp.results, inp.confirmation):
        if frame is None or column not in frame.columns or not factors or not set(factors) <= set(frame.columns):
            continue
        same = pd.Series(True, index=frame.index)
        for name, value in factors.items():
            same &= (pd.to_numeric(frame[name], errors="coerce") - value).abs() <= 1e-9 * max(1.0, abs(value))
        values += [float(v) for v in pd.to_numeric(frame.loc[same, column], errors="coerce").dropna()]
    return values


def _snapshot_run(inp: Inputs, case: str, chosen: src.SlidingRun) -> src.SlidingRun | None:
    """The run whose trajectory dump Fig. 9a draws for this case: the run of Fig. 9 if it has a
    dump (the study asked for one), else the newest done run of the same plate kind that has one
    (e.g. `bionic simulate --set sliding.trajectory_rate_Hz=500`); None if no run has a dump."""
    if (chosen.folder / traj.TRAJECTORY_DUMP).is_file():
        return chosen
    dumped = [r for r in inp.runs if r.case == case and (r.folder / traj.TRAJECTORY_DUMP).is_file()]
    return max(dumped, key=lambda r: r.finished) if dumped else None


def _snapshots(
    ctx: Context, case: str, run: src.SlidingRun, s: Section, shown_in_fig9: src.SlidingRun | None = None
) -> list[Item]:
    """Fig. 9a: snapshot frames of the run's trajectory dump (`run`: the run of Fig. 9 or, if that
    one has no dump, another run of the same plate kind, named as such)."""
    path = run.folder / traj.TRAJECTORY_DUMP
    if not path.is_file():
        return []
    frames = traj.read_trajectory(path)
    chosen = traj.pick_frames(frames)
    if not chosen:
        return []
    dt = float(run.metrics.get("timestep_s", math.nan))
    name = f"sliding_snapshots_{case}.png"
    ctx.figure(
        traj.snapshots_figure,
        name,
        chosen,
        dt,
        title=f"{run.plate_words()}: the stalk seen along its axis, contact and disengagement",
    )
    for written in traj.write_vtk_frames(chosen, ctx.staging, f"trajectory_{case}"):
        ctx.written(written.name)
    if shown_in_fig9 is not None and run.folder != shown_in_fig9.folder:
        s.notes.append(
            f"{case}: the snapshots (Fig. 9a) are of {run.describe()}: the run of Fig. 9 has no trajectory dump"
        )
    s.notes.append(
        f"{case}: {len(frames)} trajectory frames in {run.folder.name}/{traj.TRAJECTORY_DUMP} "
        "(LAMMPS dump custom: OVITO opens it as is); the snapshots are also trajectory_"
        f"{case}_<step>.vtk point clouds for ParaView (Glyph filter, scale by radius)"
    )
    return [
        Item(
            name,
            f"Fig. 9a ({case}): the frames with the most and the fewest stalk spheres touching "
            "the plate and two more evenly in time; stalk spheres blue, touching vermilion, "
            "bump spheres grey",
        )
    ]


def _front(inputs: Inputs) -> tuple[front.Finding, ...]:
    return front.sliding_finding(inputs.choice)


SECTION = SectionSpec(
    KEY,
    "Sliding (Fig. 9)",
    reads=(
        sf.RESULTS_CSV,
        sf.CONFIRMATION_CSV,
        f"{SLIDING.name}/*/{SLIDING_FILES['timeseries_csv']}",
        f"{SLIDING.name}/*/{SLIDING_FILES['metrics']}",
    ),
    uses=("results", "confirmation", "runs"),
    build=build,
    front=_front,
)
