"""What `bionic plan --measured FILE` does: plan the separating wear tests and write them.

Writes to `<study folder>/plan/<file stem>/` (one folder per measured file): plan.json (fits,
criterion, the chosen tests with every mechanism's predictions, the pairs' power), plan.md (the
lab's table) and template.csv (the measured-data CSV with the conditions filled in, the responses
blank; filled in it goes to `bionic reconcile --measured`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from bionic.files import atomic_write_text, write_json
from bionic.reconcile.measured import read_measured, read_measured_table
from bionic.reconcile.plan import NOT_IN_MENU, PlanResult, plan, template_frame
from bionic.reconcile.uncertainty import Fitted, carried, find_sensitivity

if TYPE_CHECKING:  # pragma: no cover
    from bionic.reconcile.uncertainty import SensitivityResult
    from bionic.session import Session
    from bionic.study import Study

PLAN_DIR = "plan"
PLAN_JSON = "plan.json"
PLAN_MD = "plan.md"
TEMPLATE_CSV = "template.csv"


@dataclass
class PlanRun:
    """The plan and the files it was written to."""

    result: PlanResult
    files: dict[str, Path] = field(default_factory=dict)
    #: the fits' se fit-only and total (reconcile.uncertainty.carried), None without `bionic sensitivity`
    uncertainty: dict[str, object] | None = None


def markdown(result: PlanResult) -> str:
    """plan.md: the fits, the criterion, the lab's table and what the menu leaves out."""
    c = result.criterion
    lines = [
        f"# Which test decides: plan for {result.source}",
        "",
        "## Mechanisms fitted to the measured rows",
        "",
        *[f"- {f.words}" for f in result.fits],
        "",
        f"## Criterion: alpha = {c.alpha:g} (one-sided), power {c.power:g}: delta >= {c.delta:.2f}",
        "",
        "A pair A/B is separated when sqrt(d' (S_y + S_A + S_B)^-1 d) reaches that delta (docs/plan.md).",
        "",
        f"## The plan: {result.specimens} specimens, power {result.power:.3f} (weakest pair)",
        "",
        *result.table_lines(),
        "",
        "Pairs over the whole plan:",
        "",
        *[
            f"- {a} / {b}: delta {result.pair_delta[(a, b)]:.2f}, power {p:.3f}"
            for (a, b), p in result.pair_power.items()
        ],
        "",
        "## Not in the menu",
        "",
        *[f"- {w}" for w in NOT_IN_MENU],
        *([""] + [f"Note: {n}" for n in result.notes] if result.notes else []),
        "",
    ]
    return "\n".join(lines)


def _uncertainty_md(found: dict[str, object] | None) -> str:
    """plan.md's section on the fits' se with the unknown inputs (empty without a result)."""
    if not found:
        return ""
    parameters = found["parameters"]
    lines = ["", "## Uncertainty from the unknown inputs", "", f"From {found['source']} (docs/sensitivity.md):", ""]
    if isinstance(parameters, list):
        lines += [f"- {p['effect']}: {p['words']}" for p in parameters if isinstance(p, dict)]
    return "\n".join(lines) + "\n"


def template_text(result: PlanResult, measured: Path) -> str:
    """template.csv with its comment header."""
    frame = template_frame(result, read_measured_table(measured))
    head = [
        f"# bionic plan template for {measured.name}: the measured rows as given, then one row per specimen",
        "# and weighing (interrupted weighing: the same specimen at each test_duration_h).  Fill mass_loss_mg",
        "# (cumulative since the start) and u_mass_loss_mg on every new row, then:",
        f"#   bionic reconcile --measured <this file>   ({result.specimens} specimens)",
    ]
    return "\n".join(head) + "\n" + frame.to_csv(index=False)


def input_uncertainty(
    found: tuple[Path, SensitivityResult] | None, result: PlanResult, study: Study
) -> dict[str, object] | None:
    """The fits' se fit-only and with the unknown inputs (`bionic sensitivity`; None without a result)."""
    from bionic.reconcile.effects import LIBRARY
    from bionic.reconcile.plan_models import EFFECT_MECHANISMS

    if found is None:
        return None
    effect_of = {name: effect for effect, name in EFFECT_MECHANISMS.items()}
    fitted = []
    for f in result.fits:
        effect = effect_of.get(f.name)
        if effect is None or effect not in LIBRARY:
            continue
        e = LIBRARY[effect]
        lo, hi = e.prior(study)
        fitted.append(Fitted(effect, f.symbol, f.unit, f.theta, f.theta_se, (lo * e.scale, hi * e.scale)))
    return carried(found, fitted)


def input_variances(found: tuple[Path, SensitivityResult] | None) -> dict[str, float]:
    """Each plan mechanism's parameter variance from the unknown inputs, seeds and discretisation
    (sd_inputs^2 + sd_seed^2 + sd_disc^2 of `bionic sensitivity`); empty without a result."""
    from bionic.reconcile.plan_models import EFFECT_MECHANISMS

    if found is None:
        return {}
    out: dict[str, float] = {}
    for effect, name in EFFECT_MECHANISMS.items():
        spread = found[1].parameter(effect)
        if spread is not None:
            out[name] = spread.sd_total**2
    return out


def plan_measured(
    session: Session,
    measured: Path,
    *,
    out_dir: Path | None = None,
    seed: int = 0,
    input_uncertainty_file: Path | None = None,
) -> PlanRun:
    """Read the measured file, plan, write plan.json / plan.md / template.csv."""
    found = find_sensitivity(session.study_dir, input_uncertainty_file)
    data = read_measured(measured)
    result = plan(session, data, seed=seed, theta_variance_extra=input_variances(found))
    folder = out_dir or session.study_dir / PLAN_DIR / measured.stem
    folder.mkdir(parents=True, exist_ok=True)
    run = PlanRun(result, uncertainty=input_uncertainty(found, result, session.study))
    run.files["plan_json"] = folder / PLAN_JSON
    write_json({**result.payload(), "input_uncertainty": run.uncertainty}, run.files["plan_json"])
    run.files["plan_md"] = folder / PLAN_MD
    atomic_write_text(run.files["plan_md"], markdown(result) + _uncertainty_md(run.uncertainty))
    run.files["template_csv"] = folder / TEMPLATE_CSV
    atomic_write_text(run.files["template_csv"], template_text(result, measured))
    return run
