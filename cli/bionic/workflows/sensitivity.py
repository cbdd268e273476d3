"""What `bionic sensitivity` does: the Morris analysis of the wear headline over the unreported inputs.

Per sample of the study's `sensitivity` section (SALib's Morris design over the inputs' ranges) one
smooth and one paper-optimum bumped plate (D 2.975 / S 1.0) sliding run on short runs (the section's
stalk length and strokes), plus the base point at seed 0, its seed replicates and one discretisation
variant; all through the session's Runner in one batch (cached by run hash, so a rerun is free).
Per pair: the bumped plate's normal force per patch, the Archard bumped / smooth ratio and each
mechanism's parameter for the paper's -64 % (`metrics.mechanisms.paper_parameter`).  Writes
`sensitivity.json` (reconcile and plan read it: reconcile/uncertainty.py) and `sensitivity.csv`
(Morris indices) to the study folder.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from bionic import study_files as sf
from bionic.files import write_csv, write_json
from bionic.reconcile.uncertainty import (
    InputRange,
    Responses,
    SensitivityResult,
    morris_indices,
    morris_sample,
    parameter_spreads,
)
from bionic.units import MM

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session
    from bionic.study import Study

#: the paper's optimum plate (section 3.2): the bumped run of every sample
OPTIMUM = {"plate.kind": "bumped", "plate.bump_diameter_mm": 2.975, "plate.bump_spacing_mm": 1.0}
SMOOTH = {"plate.kind": "smooth"}


@dataclass
class SensitivityRun:
    """The result and the files it was written to."""

    result: SensitivityResult
    files: dict[str, Path] = field(default_factory=dict)


def input_ranges(study: Study) -> list[InputRange]:
    """The study's sensitivity inputs as typed ranges."""
    return [
        InputRange(i.name, i.study_field, float(i.low), float(i.high), bool(i.log), i.why)
        for i in study.sensitivity.inputs
    ]


def short_base(study: Study) -> Study:
    """The study on the section's short runs (stalk length, strokes)."""
    sec = study.sensitivity
    return study.with_values({"sliding.stalk_length_mm": sec.stalk_length_mm, "sliding.strokes": sec.strokes})


def pair_responses(smooth: Path, bumped: Path, bumped_metrics: dict[str, float]) -> Responses:
    """The responses of one smooth + bumped pair of done sliding runs."""
    from bionic.kinds.wear_stage import run_contacts
    from bionic.metrics.mechanisms import calibrated_ratio
    from bionic.metrics.mechanisms.paper import paper_parameter

    rs, rb = run_contacts(smooth), run_contacts(bumped)
    lam_m = paper_parameter(rs, rb, "track_engagement")
    return Responses(
        normal_force_per_patch_N=float(bumped_metrics["normal_force_per_patch_mean_N"]),
        archard_ratio=float(calibrated_ratio(rs, rb, "archard", 1.0)["ratio"]),
        pressure_exponent=paper_parameter(rs, rb, "pressure_power"),
        engagement_length_mm=lam_m / MM if math.isfinite(lam_m) else math.nan,
    )


def pair_jobs(study: Study, values: dict[str, object], seed: int) -> list[tuple[Study, int]]:
    """The smooth and the paper-optimum bumped job of one sample (study fields `values`, placement `seed`)."""
    return [(study.with_values({**values, **SMOOTH}), seed), (study.with_values({**values, **OPTIMUM}), seed)]


def run_sensitivity(
    session: Session, *, out_dir: Path | None = None, say: Callable[[str], None] | None = None
) -> SensitivityRun:
    """Sample, run (one batch, cached), analyse and write sensitivity.json / sensitivity.csv."""
    from bionic.kinds.sliding import KIND

    started = time.time()
    say = say or (lambda _line: None)
    sec = session.study.sensitivity
    base = short_base(session.study)
    inputs = input_ranges(session.study)
    unit, values = morris_sample(inputs, sec.trajectories, sec.levels, sec.sample_seed)
    variant_label = f"sliding.slice_spacing_mm = {sec.slice_spacing_mm:g}"
    groups: list[Sequence[tuple[Study, int]]] = [pair_jobs(base, dict(v), 0) for v in values]
    groups.append(pair_jobs(base, {}, 0))
    groups += [pair_jobs(base, {}, s) for s in sec.seed_replicates]
    groups.append(pair_jobs(base, {"sliding.slice_spacing_mm": sec.slice_spacing_mm}, 0))
    jobs = [job for g in groups for job in g]
    say(
        f"sensitivity: {len(values)} Morris samples ({sec.trajectories} trajectories x {len(inputs) + 1}), "
        f"base, {len(sec.seed_replicates)} seed replicate(s), 1 discretisation variant: {len(jobs)} sliding runs"
    )
    runner = session.runner
    results = runner.run(KIND, jobs, label="sensitivity")
    pairs = [
        pair_responses(results[k].folder, results[k + 1].folder, results[k + 1].metrics)
        for k in range(0, len(results), 2)
    ]
    n = len(values)
    outputs, at_base = pairs[:n], pairs[n]
    seeds = dict(zip(sec.seed_replicates, pairs[n + 1 : n + 1 + len(sec.seed_replicates)]))
    variant = pairs[-1]
    notes = [
        f"{sum(1 for o in outputs if not math.isfinite(getattr(o, r)))} of {n} samples do not reach -64 % with {r}"
        for r in ("pressure_exponent", "engagement_length_mm")
        if any(not math.isfinite(getattr(o, r)) for o in outputs)
    ]
    notes.append(
        "K_3/K (grit) is not in the analysis: it needs a smooth and a bumped sliding_grit run per sample "
        "(each ~1.6 x a sliding run, docs/reconcile.md), more than the short-run budget"
    )
    batch = runner.last
    result = SensitivityResult(
        inputs=inputs,
        trajectories=sec.trajectories,
        levels=sec.levels,
        sample_seed=sec.sample_seed,
        unit_sample=[[float(u) for u in row] for row in unit],
        outputs=outputs,
        base=at_base,
        seeds=seeds,
        variant_label=variant_label,
        variant=variant,
        indices=morris_indices(inputs, unit, outputs, sec.levels, sec.sample_seed),
        parameters=parameter_spreads(outputs, at_base, list(seeds.values()), variant),
        runs={"jobs": len(jobs), "distinct_runs": batch.folders, "executed": batch.executed, "cached": batch.reused},
        notes=notes,
    )
    folder = out_dir or session.study_dir
    folder.mkdir(parents=True, exist_ok=True)
    run = SensitivityRun(result)
    payload = result.payload()
    payload["wall_time_s"] = time.time() - started
    run.files["json"] = write_json(payload, folder / sf.SENSITIVITY_JSON)
    run.files["csv"] = write_csv(result.frame(), folder / sf.SENSITIVITY_CSV)
    return run
