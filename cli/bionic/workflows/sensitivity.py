"""What `bionic sensitivity` does: the Morris analysis of the wear headline over the unreported inputs.

Per sample of the study's `sensitivity` section (SALib's Morris design over the inputs' ranges) one
smooth and one paper-optimum bumped plate (D 2.975 / S 1.0) sliding run on short runs (the section's
stalk length and strokes), plus the base point at seed 0, its seed replicates and the section's
discretisation variants; all through the session's Runner in one batch (cached by run hash, so a rerun is free).
Per pair: the bumped plate's normal force per patch, the Archard bumped / smooth ratio and each
mechanism's parameter for the paper's -64 % (`metrics.mechanisms.paper_parameter`).  Writes
`sensitivity.json` (reconcile and plan read it: reconcile/uncertainty.py) and `sensitivity.csv`
(Morris indices) to the study folder.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

from bionic import study_files as sf
from bionic.errors import DataError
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


def grit_ratio_for_paper(smooth: Mapping[str, float], bumped: Mapping[str, float], study: Study) -> float:
    """K_3/K at which a smooth + bumped pair of sliding_grit runs gives the paper's bumped / smooth
    mass loss (51.3 / 142.5), with K calibrated on the smooth plate (it cancels in the ratio), as
    the reconcile's grit effect fits the paper's two rows.  Each plate's loss is its stalk's own
    two-body loss A plus K_3/K x its grains' three-body loss G at K_3/K = 1 (linear in K_3), so
    (A_b + r G_b) / (A_s + r G_s) = t has the closed form r = (A_b - t A_s) / (t G_s - G_b).
    NaN when no positive r gives t (the grains cannot make the bumped plate wear that much less)."""
    from bionic.metrics.mechanisms.registry import PAPER_BUMPED_MG, PAPER_SMOOTH_MG
    from bionic.reconcile.effects import third_body_mass_loss_mg

    unit = study.with_values({"wear.third_body_K_ratio": 1.0})
    t = PAPER_BUMPED_MG / PAPER_SMOOTH_MG
    a_s, a_b = float(smooth["mass_loss_mg"]), float(bumped["mass_loss_mg"])
    g_s, g_b = third_body_mass_loss_mg(smooth, unit), third_body_mass_loss_mg(bumped, unit)
    denominator = t * g_s - g_b
    if not denominator or not all(math.isfinite(v) for v in (a_s, a_b, g_s, g_b)):
        return math.nan
    r = (a_b - t * a_s) / denominator
    return float(r) if r > 0 else math.nan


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
    variants = sec.discretisation
    for v in variants:
        if base.with_values({v.study_field: v.value}) == base:
            raise DataError(f"sensitivity.discretisation: {v.label} is the base point's own value (no variant)")
    groups: list[Sequence[tuple[Study, int]]] = [pair_jobs(base, dict(v), 0) for v in values]
    groups.append(pair_jobs(base, {}, 0))
    groups += [pair_jobs(base, {}, s) for s in sec.seed_replicates]
    groups += [pair_jobs(base, {v.study_field: v.value}, 0) for v in variants]
    jobs = [job for g in groups for job in g]
    say(
        f"sensitivity: {len(values)} Morris samples ({sec.trajectories} trajectories x {len(inputs) + 1}), "
        f"base, {len(sec.seed_replicates)} seed replicate(s), {len(variants)} discretisation variant(s): "
        f"{len(jobs)} sliding runs"
    )
    runner = session.runner
    results = runner.run(KIND, jobs, label="sensitivity")
    pairs = [
        pair_responses(results[k].folder, results[k + 1].folder, results[k + 1].metrics)
        for k in range(0, len(results), 2)
    ]
    executed, reused, folders = runner.last.executed, runner.last.reused, runner.last.folders
    if sec.grit:
        from bionic.kinds.sliding_grit import KIND as GRIT_KIND

        say(f"sensitivity: the same {len(jobs)} runs with grit (sliding_grit) for K_3/K")
        grit = runner.run(GRIT_KIND, jobs, label="sensitivity grit")
        executed, reused, folders = (
            executed + runner.last.executed,
            reused + runner.last.reused,
            folders + runner.last.folders,
        )
        pairs = [
            replace(p, grit_K_ratio=grit_ratio_for_paper(grit[2 * i].metrics, grit[2 * i + 1].metrics, jobs[2 * i][0]))
            for i, p in enumerate(pairs)
        ]
    n = len(values)
    outputs, at_base = pairs[:n], pairs[n]
    seeds = dict(zip(sec.seed_replicates, pairs[n + 1 : n + 1 + len(sec.seed_replicates)]))
    at_variants = pairs[n + 1 + len(sec.seed_replicates) :]
    measured = ("pressure_exponent", "engagement_length_mm", *(("grit_K_ratio",) if sec.grit else ()))
    notes = [
        f"{sum(1 for o in outputs if not math.isfinite(getattr(o, r)))} of {n} samples do not reach -64 % with {r}"
        for r in measured
        if any(not math.isfinite(getattr(o, r)) for o in outputs)
    ]
    if not sec.grit:
        notes.append(
            "K_3/K (grit) is not in the analysis (sensitivity.grit = false): it needs a smooth and a bumped "
            "sliding_grit run per sample (each ~1.6 x a sliding run)"
        )
    result = SensitivityResult(
        inputs=inputs,
        trajectories=sec.trajectories,
        levels=sec.levels,
        sample_seed=sec.sample_seed,
        unit_sample=[[float(u) for u in row] for row in unit],
        outputs=outputs,
        base=at_base,
        seeds=seeds,
        variant_labels=[v.label for v in variants],
        variants=at_variants,
        indices=morris_indices(inputs, unit, outputs, sec.levels, sec.sample_seed),
        parameters=parameter_spreads(outputs, at_base, list(seeds.values()), at_variants),
        runs={
            "jobs": len(jobs) * (2 if sec.grit else 1),
            "distinct_runs": folders,
            "executed": executed,
            "cached": reused,
        },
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
