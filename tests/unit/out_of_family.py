"""The reconcile tested out of family, without the engine: stored real runs, hidden truths, three
reconcilers, one score, the confusion matrix (test support; `bench/reconcile_out_of_family.py`
prints the tables of docs/reconcile.md from it).

* The model is the simulator itself, read from stored runs: tests/unit/data/stored_wear_runs.json
  holds the metrics (response curves included) of real `sliding` and `sliding_grit` runs of the
  quick profile at the rows below (bench/stored_wear_runs.py writes it); a FakeSimulator serves
  them, and refuses a study it has no run for.
* The rows: the smooth plate and bumped plates on the edges of the design region and beyond
  (D 2 / 2.975 / 4 / 5 mm x S 1 / 3 mm), the smooth and the paper's plate also at 1 N.
* The truths (bionic.reconcile.truths): analytic models that are not the simulator (out of
  family), and the library's own effects at parameters off the stored grids, evaluated by the
  simulator's stored curves at a wear coefficient 30 x the model's (in family).  Each case's
  expected verdict (`Expected`) is written here, before it is run, with its argument.
* The reconcilers: the real one (`real`: the workflow's own set-up, candidates, forward selection
  with re-simulation and verdict), and two degenerate ones that must fail the same `score`:
  `always_ambiguous` (every candidate tied) and `most_parameters` (always the largest model:
  every applicable effect at once, verdict "effect").
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from reconcile_fake import FakeSimulator

from bionic.reconcile import selection, truths, workflow
from bionic.reconcile.candidates import Candidates, simulate_candidates
from bionic.reconcile.effects import LIBRARY
from bionic.reconcile.measured import MeasuredData, parse_measured
from bionic.reconcile.problem import Problem, Verdict
from bionic.reconcile.setup import Setup, set_up
from bionic.reconcile.simulate import row_study
from bionic.reconcile.truths import Expected, Outcome, Truth
from bionic.study import Study, load_study

FIXTURE = Path(__file__).resolve().parent / "data" / "stored_wear_runs.json"
EFFECTS = ["wear_pressure_power", "wear_track_engagement", "wear_third_body_grit"]
#: relative Gaussian noise of every "measured" value; the stated u is the same
NOISE = 0.03
#: the smooth plate's level at 0.5 N (the paper's 142.5 mg; the model's K calibrates to it)
LEVEL_MG = 142.5
#: an in-family truth's wear coefficient relative to the model's (the measurement calibrates K)
K_FACTOR = 30.0


@dataclass
class FakeSession:
    """What reconcile reads of a session: the study and its folder."""

    study: Study
    study_dir: Path


@dataclass(frozen=True)
class StoredRuns:
    """The stored runs: each row's conditions and, per (kind, study), the run's metrics."""

    base: Study
    conditions: tuple[dict[str, Any], ...]
    folders: dict[tuple[str, str], str]
    metrics_by_study: dict[tuple[str, str], dict[str, float]]

    def metrics(self, kind: str, study: Study) -> dict[str, float]:
        """The stored run of (kind, study): a study no run was stored for is an error (an engine effect
        asking for a new run, a condition not stored), never a silent stand-in."""
        key = (kind, study.model_dump_json())
        if key not in self.metrics_by_study:
            raise KeyError(f"no stored {kind} run for this study (bench/stored_wear_runs.py stores the rows)")
        return dict(self.metrics_by_study[key])


@lru_cache(maxsize=1)
def stored() -> StoredRuns:
    payload = json.loads(FIXTURE.read_text(encoding="utf-8"))
    base = load_study(None, profile=payload["profile"])
    conditions: list[dict[str, Any]] = []
    folders, metrics = {}, {}
    for run in payload["runs"]:
        key = (run["kind"], row_study(base, run["conditions"]).model_dump_json())
        folders[key], metrics[key] = run["folder"], run["metrics"]
        if run["conditions"] not in conditions:
            conditions.append(run["conditions"])
    return StoredRuns(base, tuple(conditions), folders, metrics)


def label(conditions: dict[str, Any]) -> str:
    """Row label: smooth_0.5N, D2.975_S1_0.5N, ..."""
    load = f"{conditions.get('load_N', 0.5):g}N"
    if conditions["plate_kind"] == "smooth":
        return f"smooth_{load}"
    return f"D{conditions['bump_diameter_mm']:g}_S{conditions['bump_spacing_mm']:g}_{load}"


# ------------------------------------------------------------------------------ cases
#: the rows of every case but the paper's two
ALL_ROWS = tuple(label(c) for c in stored().conditions)
PAPER_ROWS = ("smooth_0.5N", "D2.975_S1_0.5N")
NAMES_NOTHING = frozenset(EFFECTS)


@dataclass(frozen=True)
class Case:
    """A truth, its expected verdict (written before the run) and the rows it is measured at."""

    truth: Truth
    expected: Expected
    rows: tuple[str, ...] = ALL_ROWS


def _paper_plate() -> Study:
    return row_study(stored().base, {"plate_kind": "bumped", "bump_diameter_mm": 2.975, "bump_spacing_mm": 1.0})


def out_of_family() -> list[Case]:
    """Truths made by models that are not the simulator, each with its honest expected verdict."""
    return [
        Case(
            Truth(
                "contact fatigue per load cycle",
                "Archard + fatigue ~ p^3 per cap passage (bumped / smooth 1.8 on the paper plate at 0.5 N)",
                "out",
                truths.contact_fatigue(_paper_plate()),
            ),
            Expected(
                frozenset({Verdict.UNEXPLAINED, Verdict.PARTLY_EXPLAINED}),
                forbidden=frozenset({"wear_third_body_grit"}),
                words="every bumped plate wears more than the smooth one (1.2-3x); the pressure law (m < 1) and "
                "track engagement only lower bumped plates, grit only raises the smooth plate and is floored "
                "where it would abrade less than the contact it replaces: nothing in the library makes bumps "
                "wear more, so never grit (the floor must hold) and never 'effect'",
            ),
        ),
        Case(
            Truth(
                "load exponent 1.4",
                "V ~ F^1.4 on every plate (K rising with the load: a mild-to-severe transition)",
                "out",
                truths.load_power(1.4),
            ),
            Expected(
                frozenset({Verdict.UNEXPLAINED, Verdict.PARTLY_EXPLAINED}),
                words="no library effect makes wear grow faster than the load: the pressure law gives "
                "F^((1+m)/2) <= F on the smooth plate, grit's transit work grows ~F, track engagement does not "
                "depend on the load, so the 1 N rows stay 2^0.4 = 1.32 x above any library model; 'partly "
                "explained' is possible because this truth's plate-independent Archard differs from the "
                "simulator's own bumped / smooth ratios (1.02-1.15 on the stored runs), which an effect may "
                "partly absorb; never 'effect', never 'ambiguous'",
            ),
        ),
        Case(
            Truth(
                "rigid-cylinder Hertz model, m = 0.55",
                "quasi-static rigid stalk, Hertz line contact / cylinder-on-cap ellipses, dh/ds = K (p/H)^0.55",
                "out",
                truths.rigid_cylinder(0.55),
            ),
            Expected(
                frozenset({Verdict.EFFECT, Verdict.PARTLY_EXPLAINED}),
                names="wear_pressure_power",
                theta=0.55,
                tolerance=0.1,
                words="the library's law on another load sharing: here every carrying cap takes F / (n cos phi), "
                "n = L / (sqrt(3) p) (7.3 caps, 0.069 N on the paper plate; the quick runs carry 6.95 caps at "
                "0.074 N each), so at one m the bumped / smooth ratio differs by the patch force's (1-m)/3 power "
                "and the flank factor: a few %, m within 0.1 of 0.55; 'partly explained' allowed when those few % "
                "differ between plates beyond the 3 % noise",
            ),
        ),
    ]


def in_family() -> list[Case]:
    """The simulator's own effects at parameters off the stored grids (and the null), each expected named."""
    named = frozenset({Verdict.EFFECT, Verdict.PARTLY_EXPLAINED})
    return [
        Case(
            Truth("null (the model itself)", "the simulator's Archard at 30 x K", "in"),
            Expected(
                frozenset({Verdict.NO_MISSING_EFFECT, Verdict.UNEXPLAINED}),
                forbidden=NAMES_NOTHING,
                words="the model is the truth: nothing may be named (unexplained at the alpha = 1 % false-alarm rate)",
            ),
        ),
        Case(
            Truth(
                "pressure law, m = 0.63", "the library's pressure law", "in", effect="wear_pressure_power", theta=0.63
            ),
            Expected(named, "wear_pressure_power", 0.63, 0.05, words="its own curves, off the 0.1 grid"),
        ),
        Case(
            Truth(
                "track engagement, lambda = 1.3 mm",
                "the library's track law",
                "in",
                effect="wear_track_engagement",
                theta=1.3,
            ),
            Expected(named, "wear_track_engagement", 1.3, 0.3, words="its own curves, between the grid's 1 and 2 mm"),
        ),
        Case(
            Truth("third-body grit, K_3/K = 5.5", "the library's grit", "in", effect="wear_third_body_grit", theta=5.5),
            Expected(named, "wear_third_body_grit", 5.5, 1.0, words="its own sliding_grit runs"),
        ),
        Case(
            Truth(
                "pressure law, m = 0.6, the paper's two rows",
                "two rows, K calibrated",
                "in",
                effect="wear_pressure_power",
                theta=0.6,
            ),
            Expected(
                frozenset({Verdict.AMBIGUOUS}),
                "wear_pressure_power",
                words="two rows and one scale leave no degree of freedom: every one-parameter mechanism fits "
                "exactly, the tie is by construction (docs/reconcile.md, the paper's wear test)",
            ),
            rows=PAPER_ROWS,
        ),
    ]


def cases() -> list[Case]:
    return out_of_family() + in_family()


# ------------------------------------------------------------------------------ data and set-up
def _rows(names: Sequence[str]) -> list[dict[str, Any]]:
    by_label = {label(c): c for c in stored().conditions}
    return [by_label[n] for n in names]


def _setup(conditions: Sequence[dict[str, Any]], values: Sequence[float] | None, study_dir: Path) -> Setup:
    frame = pd.DataFrame([{"kind": "sliding", "id": label(c), **c} for c in conditions])
    frame["mass_loss_mg"] = list(values) if values is not None else 1.0
    frame["u_mass_loss_mg"] = NOISE * frame["mass_loss_mg"]
    frame["data_origin"] = "synthetic"
    data = parse_measured(frame, "out-of-family")
    session = FakeSession(stored().base, study_dir)
    return set_up(session, data, simulator=FakeSimulator(session, metrics=stored().metrics))


def clean_values(case: Case, study_dir: Path = Path("/fake/study")) -> np.ndarray:
    """The truth's noise-free mass loss at the case's rows, the first row at LEVEL_MG (analytic
    truths) or the model's level x K_FACTOR (in family)."""
    conditions = _rows(case.rows)
    truth = case.truth
    if truth.relative is not None:
        base = stored().base
        return np.array(truths.mass_losses_mg(truth.relative, [row_study(base, c) for c in conditions], LEVEL_MG))
    setup = _setup(conditions, None, study_dir)
    if truth.effect is None:
        point = setup.point()
    else:
        if truth.theta is None:
            raise ValueError(f"{truth.name}: an in-family truth needs its parameter")
        point = setup.point([(LIBRARY[truth.effect], truth.theta)], f"truth {truth.name}")
    return K_FACTOR * setup.predict(point)


def measured(case: Case, replicate: int, rng_seed: int = 0) -> np.ndarray:
    """One noisy replicate: clean x (1 + NOISE N(0, 1)), seeded by (rng_seed, replicate)."""
    clean = clean_values(case)
    rng = np.random.default_rng([rng_seed, replicate])
    return clean * (1.0 + NOISE * rng.standard_normal(len(clean)))


@dataclass
class Prepared:
    """One data set set up for every reconciler: the set-up, the problem, the candidates."""

    setup: Setup
    problem: Problem
    candidates: Candidates
    data: MeasuredData


def prepare(case: Case, values: np.ndarray, study_dir: Path = Path("/fake/study")) -> Prepared:
    setup = _setup(_rows(case.rows), values, study_dir)
    problem = workflow._problem(setup, workflow.ReconcileOptions(effects=EFFECTS))
    return Prepared(setup, problem, simulate_candidates(setup, EFFECTS), setup.data)


# ------------------------------------------------------------------------------ reconcilers
Reconciler = Callable[[Prepared], Outcome]


def real(p: Prepared) -> Outcome:
    """The workflow's decision: forward selection with re-simulation (workflow.choose), judged on
    the re-simulated model (selection.judge), as `bionic reconcile` does."""
    options = workflow.ReconcileOptions(effects=EFFECTS)
    base = selection.base_model(p.problem, p.candidates.base_raw, options.criteria.alpha)
    sel, resimulated = workflow.choose(p.setup, p.problem, p.candidates, options)
    after = resimulated
    if sel.adopted and after is None:
        point = p.setup.point([(a.effect, a.theta) for a in sel.adopted], workflow.RESIMULATION)
        after = p.setup.predict(point)
    judged = selection.judge(p.problem, options.criteria, sel, base, after)
    decision = sel.first.decision
    tied = tuple([decision.best, *decision.tied]) if decision.verdict == Verdict.AMBIGUOUS and decision.best else ()
    parameters = {nm: f.theta for nm, f in sel.first.fits.items()}
    parameters.update({a.name: a.theta for a in sel.adopted})
    return Outcome(judged.verdict, tuple(a.name for a in sel.adopted), tied, parameters)


def always_ambiguous(p: Prepared) -> Outcome:
    """Degenerate: every candidate tied, whatever the data (the tie contains any truth)."""
    fits = _single_fits(p)
    return Outcome(Verdict.AMBIGUOUS, (), tuple(fits), fits)


def most_parameters(p: Prepared) -> Outcome:
    """Degenerate: always the largest model, every applicable effect at once, verdict "effect"
    (its parameters: each effect's own one-parameter fit)."""
    fits = _single_fits(p)
    return Outcome(Verdict.EFFECT, tuple(fits), (), fits)


def _single_fits(p: Prepared) -> dict[str, float]:
    stage = selection.CurveStage(p.candidates.base_raw, p.candidates.models)
    return {
        nm: selection.fit(p.problem, stage.on_top(nm), cm, loo=False, k_base=0).theta
        for nm, cm in p.candidates.models.items()
    }


RECONCILERS: dict[str, Reconciler] = {
    "real reconcile": real,
    "always ambiguous": always_ambiguous,
    "most parameters": most_parameters,
}


def outcome_of_payload(p: dict[str, Any]) -> Outcome:
    """A reconcile.json payload (the command's answer) as an Outcome."""
    parameters = {nm: float(c["theta"]) for nm, c in p["candidates"].items()}
    parameters.update({prm["effect"]: float(prm["value"]) for prm in p["parameters"]})
    tied = tuple([p["best_candidate"], *p["tied"]]) if p["verdict"] == str(Verdict.AMBIGUOUS) else ()
    return Outcome(Verdict(p["verdict"]), tuple(p["effects"]), tied, parameters)


# ------------------------------------------------------------------------------ the matrix
@dataclass
class Tally:
    """One reconciler on one case over replicates: verdict counts, named-effect counts, passes and
    replicate 0's answer (the table's "verdict got" and parameters)."""

    case: Case
    verdicts: dict[Verdict, int] = field(default_factory=lambda: dict.fromkeys(Verdict, 0))
    named: dict[str, int] = field(default_factory=dict)
    passed: int = 0
    replicates: int = 0
    first: Outcome | None = None

    def add(self, got: Outcome) -> None:
        self.first = self.first or got
        self.verdicts[got.verdict] += 1
        for nm in got.named:
            self.named[nm] = self.named.get(nm, 0) + 1
        self.passed += truths.score(self.case.expected, got).passed
        self.replicates += 1

    @property
    def pass_rate(self) -> float:
        return self.passed / self.replicates


def tallies(replicates: int, rng_seed: int = 0) -> dict[str, list[Tally]]:
    """Every reconciler on every case, `replicates` noisy data sets each (each set up once and given
    to all three reconcilers)."""
    every = cases()
    out = {name: [Tally(c) for c in every] for name in RECONCILERS}
    for i, case in enumerate(every):
        for r in range(replicates):
            prepared = prepare(case, measured(case, r, rng_seed))
            for name, reconciler in RECONCILERS.items():
                out[name][i].add(reconciler(prepared))
    return out


def _params(o: Outcome) -> str:
    """The named (or tied) effects' parameters; with none, every candidate's own fit in brackets."""
    shown = o.named or o.tied
    text = ", ".join(f"{LIBRARY[nm].symbol} {o.parameters[nm]:.3g}" for nm in (shown or o.parameters))
    return text if shown else f"(candidates' fits: {text})"


def markdown_tables(replicates: int, rng_seed: int = 0) -> str:
    """The out-of-family table, the confusion matrix and the reconcilers' scores (docs/reconcile.md)."""
    out = []
    table = tallies(replicates, rng_seed)
    out.append("| truth | family | expected verdict | verdict got (replicate 0) | parameters (replicate 0) | check |")
    out.append("|---|---|---|---|---|---|")
    for t in table["real reconcile"]:
        got = t.first
        if got is None:
            continue
        words = str(got.verdict) + (f": {', '.join(got.named)}" if got.named else "")
        out.append(
            f"| {t.case.truth.name} | {t.case.truth.family} | {t.case.expected.describe()} | {words} | "
            f"{_params(got)} | {truths.score(t.case.expected, got).why} |"
        )
    out.append("")
    verdicts = list(Verdict)
    out.append("| truth | family | " + " | ".join(str(v) for v in verdicts) + " | named | as expected |")
    out.append("|---|---|" + "---|" * len(verdicts) + "---|---|")
    for t in table["real reconcile"]:
        cells = [f"{100 * t.verdicts[v] / t.replicates:.0f} %" if t.verdicts[v] else "" for v in verdicts]
        named = ", ".join(f"{nm} {100 * k / t.replicates:.0f} %" for nm, k in sorted(t.named.items())) or "-"
        out.append(
            f"| {t.case.truth.name} | {t.case.truth.family} | "
            + " | ".join(cells)
            + f" | {named} | {100 * t.pass_rate:.0f} % |"
        )
    out.append("")
    out.append("| reconciler | " + " | ".join(t.case.truth.name for t in table["real reconcile"]) + " | all |")
    out.append("|---|" + "---|" * (len(cases()) + 1))
    for name, ts in table.items():
        total = sum(t.passed for t in ts) / sum(t.replicates for t in ts)
        out.append(f"| {name} | " + " | ".join(f"{100 * t.pass_rate:.0f} %" for t in ts) + f" | {100 * total:.0f} % |")
    return "\n".join(out)
