"""Virtual lab for `bionic plan`: does the plan's set of tests let `bionic reconcile` name the truth?

For each reconcile wear effect: the truth is that mechanism at a parameter off the stored curve grid,
simulated at another discretisation (`--truth-set`, default `sliding.slice_spacing_mm=0.35`: the
truth's study gets the overrides, the model's not) and another placement seed (truth seed 7, model
seed 0), K = 3.34e-4 (the paper's smooth level), plus Gaussian noise of the paper's 5.75 %;
"measured" at the paper's two conditions and at the plan's tests (their 240 h weighing, each specimen
a row); then `bionic reconcile` (the three wear effects, K calibrated on the smooth rows, told nothing
else; `--input-uncertainty FILE` adds the spreads of `bionic sensitivity` to the se, as `bionic
reconcile --input-uncertainty` does).  The interrupted weighings (24 / 72 h) are left out here:
reconcile runs each weighing time as its own run and the run-in law they separate is not a reconcile
effect (docs/plan.md).

    python bench/plan_virtual_lab.py --workspace DIR [--truth-seed 7] [--truth-set KEY=VALUE ...]
        [--input-uncertainty sensitivity.json] [--table FILE]

Cost: the model's runs at the plan's conditions (sliding + sliding_grit, cached by `bionic plan`)
and the same at the truth's discretisation and seed (one sliding and one grit run per condition).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.reconcile.measured import read_measured
from bionic.reconcile.plan import conditions_of, plan
from bionic.reconcile.synthetic import Synthetic, synthetic_measurements
from bionic.reconcile.workflow import ReconcileOptions, reconcile
from bionic.session import Session
from bionic.study import Study, load_study

EFFECTS = ["wear_pressure_power", "wear_track_engagement", "wear_third_body_grit"]
#: truths off the stored grids (m: 0.1 steps; lambda: 0, 0.03, 0.1, 0.3, 0.5, 1, 2, 3, 5 mm)
CASES = (("wear_pressure_power", 0.63), ("wear_track_engagement", 1.3), ("wear_third_body_grit", 5.5))
#: tolerance floor of the check |theta - truth| <= max(3 se, tol x truth): 15 % (grit 25 %: its
#: documented discretisation bias, docs/sensitivity.md)
TOLERANCE = {"wear_pressure_power": 0.15, "wear_track_engagement": 0.15, "wear_third_body_grit": 0.25}
K_TRUE_FACTOR = 33.4  # K = 3.34e-4: the smooth plate near the paper's 142.5 mg
ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "examples" / "measured" / "paper_wear_test.csv"
DEFAULT_TRUTH_SET = ("sliding.slice_spacing_mm=0.35",)


@dataclass(frozen=True)
class Outcome:
    """One truth through the reconcile: what it named and what it recovered."""

    effect: str
    truth: float
    verdict: str
    named: str
    value: float
    se_fit: float
    se_total: float | None  # None: no input uncertainty given
    se_lab: float | None  # the fit's se with the seed and discretisation spreads only (see main)
    chi2_before: float
    chi2_after: float | None

    def within(self, se: float) -> bool:
        """|theta - truth| <= max(3 se, tolerance x truth)."""
        return abs(self.value - self.truth) <= max(3 * se, TOLERANCE[self.effect] * self.truth)

    def row(self) -> str:
        total = f" ± {self.se_total:.2g} total" if self.se_total is not None else ""
        dev = (self.value - self.truth) / self.truth
        fit_ok = "yes" if self.within(self.se_fit) else "no"
        tot_ok = ("yes" if self.within(self.se_total) else "**no**") if self.se_total is not None else "-"
        lab_ok = "-"
        if self.se_lab is not None:
            lab_ok = f"{'yes' if self.within(self.se_lab) else '**no**'} (se {self.se_lab:.2g})"
        after = f"{self.chi2_after:.3g}" if self.chi2_after is not None else "-"
        return (
            f"| {self.effect} = {self.truth:g} | {self.verdict} | {self.named} | {self.value:.3g} ± {self.se_fit:.2g} "
            f"fit{total} ({dev:+.0%}) | {fit_ok} | {tot_ok} | {lab_ok} | {TOLERANCE[self.effect]:.0%} | "
            f"{self.chi2_before:.3g} -> {after} |"
        )


def outcome_of(p: dict[str, Any], effect: str, theta: float) -> Outcome:
    """What a reconcile.json says about the truth `effect` = `theta`.  se_lab leaves the unknown
    inputs' spread out: truth and model share every input here (they differ in seed and
    discretisation only), so the inputs' spread is no error source of this lab."""
    fits = {prm["effect"]: (prm["value"], prm["se"]) for prm in p["parameters"]}
    cand = p["candidates"][effect]
    value, se = fits.get(effect, (cand["theta"], cand["theta_se"]))
    carried = p.get("input_uncertainty") or {}
    spread = {q["effect"]: q for q in carried.get("parameters", [])}.get(effect)
    se_lab = None
    if spread is not None:
        se_lab = math.sqrt(float(se) ** 2 + float(spread["sd_seed"]) ** 2 + float(spread["sd_disc"]) ** 2)
    g0, g1 = p["gap_before"], p["gap_after"]
    return Outcome(
        effect,
        theta,
        str(p["verdict"]),
        ", ".join(fits) or "-",
        float(value),
        float(se),
        float(spread["se_total"]) if spread is not None else None,
        se_lab,
        float(g0["chi2"]),
        float(g1["chi2"]) if g1 else None,
    )


def overrides(pairs: list[str]) -> dict[str, object]:
    """`KEY=VALUE` pairs as study values (VALUE read as YAML: 0.35 a number, true a bool)."""
    found: dict[str, object] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise SystemExit(f"--truth-set {pair!r}: expected KEY=VALUE")
        found[key.strip()] = yaml.safe_load(value)
    return found


def session_of(study: Study, workspace: Path, engine: EngineProfile, workers: int) -> Session:
    return Session(study, workspace, engine, LocalExecutor(engine, workers=workers, progress=False), progress=False)


def commit() -> str:
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
        return out.stdout.strip() or "unknown"
    except OSError:
        return "unknown"


def reread(workspace: Path) -> None:
    """The table again from the reconcile.json files a run wrote (no engine, no reconcile)."""
    for effect, theta in CASES:
        path = workspace / f"lab_{effect}" / "reconcile.json"
        if path.is_file():
            print(outcome_of(json.loads(path.read_text(encoding="utf-8")), effect, theta).row())
        else:
            print(f"| {effect} = {theta:g} | not run ({path} missing) |")


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--workspace", type=Path, required=True)
    parser.add_argument("--truth-seed", type=int, default=7)
    parser.add_argument(
        "--truth-set",
        action="append",
        default=None,
        metavar="KEY=VALUE",
        help=f"study values of the truth only (repeatable; default {' '.join(DEFAULT_TRUTH_SET)})",
    )
    parser.add_argument("--input-uncertainty", type=Path, default=None, help="a sensitivity.json (bionic sensitivity)")
    parser.add_argument("--noise", type=float, default=0.0575)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--table", type=Path, default=None, help="also write the table (markdown) here")
    parser.add_argument("--reread", action="store_true", help="only print the table from a run's reconcile.json files")
    args = parser.parse_args()
    if args.reread:
        reread(args.workspace)
        return
    truth_values = overrides(list(args.truth_set or DEFAULT_TRUTH_SET))
    engine = EngineProfile.from_environment()
    model_study = load_study(None, profile="quick")
    session = session_of(model_study, args.workspace, engine, args.workers)
    truth_session = session_of(model_study.with_values(truth_values), args.workspace, engine, args.workers)
    started, at_commit = time.time(), commit()  # the commit the run started from
    result = plan(session, read_measured(PAPER))
    paper = [{"plate_kind": "smooth"}, {"plate_kind": "bumped", "bump_diameter_mm": 2.975, "bump_spacing_mm": 1.0}]
    conditions = list(paper)
    for t in result.tests:
        cond = {k: v for k, v in conditions_of(t.test).items() if v is not None}
        conditions += [cond] * t.specimens
    lines = [
        f"plan: {[(t.id, t.specimens) for t in result.tests]} ({time.time() - started:.0f} s)",
        f"truth: seed {args.truth_seed}, {', '.join(f'{k} = {v}' for k, v in truth_values.items())}; "
        f"model: seed 0, the quick profile; input uncertainty: {args.input_uncertainty or 'none (fit-only se)'}",
        "| truth | verdict | named | recovered (± se) | within max(3 se_fit, tol) | within max(3 se_total, tol) "
        "| within max(3 se_lab, tol) (fit + seed + disc) | tol | chi^2 before -> after |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for line in lines:
        print(line, flush=True)
    for k, (effect, theta) in enumerate(CASES):
        frame, _ = synthetic_measurements(
            truth_session,
            Synthetic(
                "sliding",
                "mass_loss_mg",
                conditions,
                effect,
                theta,
                noise_rel=args.noise,
                rng_seed=40 + k,
                sim_seed=args.truth_seed,
            ),
        )
        frame["mass_loss_mg"] *= K_TRUE_FACTOR
        frame["u_mass_loss_mg"] *= K_TRUE_FACTOR
        path = args.workspace / f"virtual_lab_{effect}.csv"
        pd.DataFrame(frame).to_csv(path, index=False)
        options = ReconcileOptions(
            out_dir=args.workspace / f"lab_{effect}", effects=EFFECTS, input_uncertainty=args.input_uncertainty
        )
        p = reconcile(session, path, options).payload()
        lines.append(outcome_of(p, effect, theta).row())
        print(lines[-1], flush=True)
    stamp = time.strftime("%d %b %Y %H:%M UTC", time.gmtime())
    lines.append(f"wall {time.time() - started:.0f} s; commit {at_commit}; {stamp}")
    print(lines[-1])
    if args.table:
        args.table.write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
