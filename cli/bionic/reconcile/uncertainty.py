"""Uncertainty from the inputs the paper never gives: the Morris sample, its analysis, and the one rule
that carries the result into a fitted parameter's standard error (docs/sensitivity.md).

Why: a reconcile's se comes from the measured scatter alone; the parameter that gives the paper's
-64 % also moves with the stalk's contact modulus, restitution, friction, stroke, speed and load (none
reported), with the placement seed and with the discretisation.  `bionic sensitivity` measures those
spreads (workflows/sensitivity.py runs the engine); this module is engine-free: sampling (SALib's
Morris design on the unit cube, mapped to each input's range), the elementary-effect indices per
response, the spread of each fitted parameter, the file it is written to, and `total_se`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np
import pandas as pd

from bionic.errors import DataError
from bionic.study_files import SENSITIVITY_JSON

#: version of sensitivity.json's layout (2: a list of discretisation variants); a reader refuses
#: another, except format 1 (one variant), read as a list of one
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)


@dataclass(frozen=True)
class InputRange:
    """One unknown input: a study field over [low, high] (log: sampled on a log scale) and why."""

    name: str
    study_field: str
    low: float
    high: float
    log: bool = False
    why: str = ""

    def value(self, unit: float) -> float:
        """The input's value at the unit coordinate ``unit`` in [0, 1]."""
        if self.log:
            return float(math.exp(math.log(self.low) + unit * (math.log(self.high) - math.log(self.low))))
        return float(self.low + unit * (self.high - self.low))


@dataclass(frozen=True)
class Responses:
    """What one sample (a smooth + a bumped run at the same inputs) gives: the headline responses and
    each mechanism's parameter for the paper's -64 % (NaN where the law does not reach it)."""

    normal_force_per_patch_N: float  # bumped plate, mean over contact patches
    archard_ratio: float  # bumped / smooth mass loss under linear Archard
    pressure_exponent: float  # m of the pressure law for -64 %
    engagement_length_mm: float  # lambda of track engagement for -64 %
    grit_K_ratio: float = math.nan  # K_3/K of third-body grit for -64 % (sliding_grit runs; NaN: not run)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def values(self) -> tuple[float, ...]:
        return tuple(float(getattr(self, n)) for n in self.names())


#: the fitted parameters among the responses: response field -> (reconcile effect, symbol, unit)
PARAMETERS: dict[str, tuple[str, str, str]] = {
    "pressure_exponent": ("wear_pressure_power", "m", "-"),
    "engagement_length_mm": ("wear_track_engagement", "lambda", "mm"),
    "grit_K_ratio": ("wear_third_body_grit", "K_3/K", "-"),
}


@dataclass(frozen=True)
class MorrisIndex:
    """Elementary-effect statistics of one input on one response (per unit of the input's range)."""

    response: str
    input: str
    mu: float
    mu_star: float
    mu_star_conf: float
    sigma: float


@dataclass(frozen=True)
class ParameterSpread:
    """How far a fitted parameter moves: its value at the base point and its sd over the Morris sample
    (the unknown inputs), the seed replicates and the discretisation variants (effect's unit;
    `disc_differences`: each variant minus the base, in the section's order)."""

    effect: str
    symbol: str
    unit: str
    base: float
    sd_inputs: float
    sd_seed: float
    sd_disc: float
    defined_samples: int
    samples: int
    disc_differences: tuple[float, ...] = ()

    @property
    def sd_total(self) -> float:
        """The three spreads combined (no fit error): `total_se(0, ...)`."""
        return total_se(0.0, self.sd_inputs, self.sd_seed, self.sd_disc)


def total_se(se_fit: float, sd_inputs: float, sd_seed: float, sd_disc: float) -> float:
    """sqrt(se_fit^2 + sd_inputs^2 + sd_seed^2 + sd_disc^2): the fit's se with the input, seed and
    discretisation spreads added as independent errors (an infinite part gives inf; a part that is not
    defined, nan, gives nan)."""
    parts = np.array([se_fit, sd_inputs, sd_seed, sd_disc], float)
    if np.any(np.isnan(parts)):
        return math.nan
    if np.any(np.isinf(parts)):
        return math.inf
    return float(math.sqrt(float(np.sum(parts**2))))


def _problem(inputs: Sequence[InputRange]) -> dict[str, object]:
    return {"num_vars": len(inputs), "names": [i.name for i in inputs], "bounds": [[0.0, 1.0]] * len(inputs)}


def morris_sample(
    inputs: Sequence[InputRange], trajectories: int, levels: int, seed: int
) -> tuple[np.ndarray, list[dict[str, float]]]:
    """(unit sample, values): SALib's Morris design, trajectories x (inputs + 1) points on the unit
    cube, and each point as {study field: value} (log inputs mapped on their log scale)."""
    from SALib.sample import morris as morris_sampler

    unit = np.asarray(morris_sampler.sample(_problem(inputs), trajectories, num_levels=levels, seed=seed), float)
    values = [{i.study_field: i.value(float(u)) for i, u in zip(inputs, row)} for row in unit]
    return unit, values


def morris_indices(
    inputs: Sequence[InputRange], unit: np.ndarray, outputs: Sequence[Responses], levels: int, seed: int
) -> list[MorrisIndex]:
    """SALib's Morris analysis of every response (inputs on the unit cube: an index is the response's
    change over the input's whole range).  A response with an undefined sample (NaN) gets NaN indices."""
    from SALib.analyze import morris as morris_analyser

    if len(outputs) != len(unit):
        raise DataError(f"sensitivity: {len(outputs)} outputs for {len(unit)} samples")
    table = np.array([o.values() for o in outputs], float)
    found: list[MorrisIndex] = []
    for j, response in enumerate(Responses.names()):
        y = table[:, j]
        if not np.all(np.isfinite(y)):
            found += [MorrisIndex(response, i.name, math.nan, math.nan, math.nan, math.nan) for i in inputs]
            continue
        res = morris_analyser.analyze(_problem(inputs), unit, y, num_levels=levels, seed=seed, print_to_console=False)
        for k, i in enumerate(inputs):
            found.append(
                MorrisIndex(
                    response,
                    i.name,
                    float(res["mu"][k]),
                    float(res["mu_star"][k]),
                    float(res["mu_star_conf"][k]),
                    float(res["sigma"][k]),
                )
            )
    return found


def _sd(values: Sequence[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return float(np.std(finite, ddof=1)) if len(finite) >= 2 else math.nan


def discretisation_sd(base: float, variants: Sequence[float]) -> float:
    """The discretisation spread of a parameter: the sd over {base, variants} taken about the base,
    sqrt(mean((v_i - base)^2)) (the rms of the differences; one variant: |v - base|).  About the base,
    not about the set's mean: the reconcile fits the base discretisation, so its error is its distance
    from the others, and two variants that move the same way (a convergence trend) must not shrink it
    by the mean they share.  A variant where the law does not reach -64 % (nan) is left out; none: nan."""
    differences = [v - base for v in variants if math.isfinite(v)]
    if not differences or not math.isfinite(base):
        return math.nan
    return float(math.sqrt(sum(d * d for d in differences) / len(differences)))


def parameter_spreads(
    outputs: Sequence[Responses], base: Responses, seeds: Sequence[Responses], variants: Sequence[Responses]
) -> list[ParameterSpread]:
    """Per fitted parameter: sd over the Morris sample, sd over the base point's seeds (base included),
    and the discretisation spread over the variants (`discretisation_sd`).  A sample where the law
    does not reach -64 % is left out and counted; a parameter no run measured (grit without its
    sliding_grit runs) is left out."""
    spreads = []
    for response, (effect, symbol, unit) in PARAMETERS.items():
        sample = [float(getattr(o, response)) for o in outputs]
        at_base = float(getattr(base, response))
        if not math.isfinite(at_base) and not any(math.isfinite(v) for v in sample):
            continue  # not measured (e.g. grit without its runs): reported as not measured, not as nan
        at_variants = [float(getattr(v, response)) for v in variants]
        spreads.append(
            ParameterSpread(
                effect,
                symbol,
                unit,
                at_base,
                _sd(sample),
                _sd([at_base, *(float(getattr(s, response)) for s in seeds)]),
                discretisation_sd(at_base, at_variants),
                sum(1 for v in sample if math.isfinite(v)),
                len(sample),
                tuple(v - at_base for v in at_variants),
            )
        )
    return spreads


@dataclass
class SensitivityResult:
    """Everything `bionic sensitivity` measured (sensitivity.json)."""

    inputs: list[InputRange]
    trajectories: int
    levels: int
    sample_seed: int
    unit_sample: list[list[float]]
    outputs: list[Responses]
    base: Responses
    seeds: dict[int, Responses]
    variant_labels: list[str]
    variants: list[Responses]
    indices: list[MorrisIndex]
    parameters: list[ParameterSpread]
    runs: dict[str, int] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def parameter(self, effect: str) -> ParameterSpread | None:
        return next((p for p in self.parameters if p.effect == effect), None)

    def payload(self) -> dict[str, object]:
        """The result as JSON-ready data (NaN as null)."""

        def clean(value: object) -> object:
            if isinstance(value, float) and not math.isfinite(value):
                return None
            if isinstance(value, dict):
                return {str(k): clean(v) for k, v in value.items()}
            if isinstance(value, (list, tuple)):
                return [clean(v) for v in value]
            return value

        data = {
            "format_version": FORMAT_VERSION,
            "inputs": [asdict(i) for i in self.inputs],
            "trajectories": self.trajectories,
            "levels": self.levels,
            "sample_seed": self.sample_seed,
            "unit_sample": self.unit_sample,
            "outputs": [asdict(o) for o in self.outputs],
            "base": asdict(self.base),
            "seeds": {str(k): asdict(v) for k, v in self.seeds.items()},
            "variant_labels": self.variant_labels,
            "variants": [asdict(v) for v in self.variants],
            "indices": [asdict(i) for i in self.indices],
            "parameters": [{**asdict(p), "sd_total": p.sd_total} for p in self.parameters],
            "runs": self.runs,
            "notes": self.notes,
        }
        return {k: clean(v) for k, v in data.items()}

    def frame(self) -> pd.DataFrame:
        """sensitivity.csv: one row per (response, input) with mu*, its 95 % interval, sigma and mu."""
        return pd.DataFrame([asdict(i) for i in self.indices])


def _number(value: object) -> float:
    """A JSON number (null: NaN)."""
    if value is None:
        return math.nan
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    raise ValueError(f"{value!r} is not a number")


def _responses(data: Mapping[str, object]) -> Responses:
    return Responses(**{n: _number(data.get(n)) for n in Responses.names()})


def read_sensitivity(path: Path) -> SensitivityResult:
    """A sensitivity.json back as its typed result (DataError with one line if it is not one; a
    format-1 file's one variant is read as a list of one)."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        if data.get("format_version") not in READABLE_VERSIONS:
            raise DataError(f"{path}: not a sensitivity.json of format {FORMAT_VERSION} (bionic sensitivity writes it)")
        if data["format_version"] == 1:
            labels, variants = [data["variant_label"]], [data["variant"]]
        else:
            labels, variants = data["variant_labels"], data["variants"]
        return SensitivityResult(
            inputs=[InputRange(**i) for i in data["inputs"]],
            trajectories=int(data["trajectories"]),
            levels=int(data["levels"]),
            sample_seed=int(data["sample_seed"]),
            unit_sample=[[float(v) for v in row] for row in data["unit_sample"]],
            outputs=[_responses(o) for o in data["outputs"]],
            base=_responses(data["base"]),
            seeds={int(k): _responses(v) for k, v in data["seeds"].items()},
            variant_labels=[str(label) for label in labels],
            variants=[_responses(v) for v in variants],
            indices=[
                MorrisIndex(
                    str(i["response"]),
                    str(i["input"]),
                    _number(i["mu"]),
                    _number(i["mu_star"]),
                    _number(i["mu_star_conf"]),
                    _number(i["sigma"]),
                )
                for i in data["indices"]
            ],
            parameters=[
                ParameterSpread(
                    str(p["effect"]),
                    str(p["symbol"]),
                    str(p["unit"]),
                    _number(p["base"]),
                    _number(p["sd_inputs"]),
                    _number(p["sd_seed"]),
                    _number(p["sd_disc"]),
                    int(p["defined_samples"]),
                    int(p["samples"]),
                    tuple(_number(d) for d in p.get("disc_differences", [])),
                )
                for p in data["parameters"]
            ],
            runs={str(k): int(v) for k, v in data.get("runs", {}).items()},
            notes=[str(n) for n in data.get("notes", [])],
        )
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DataError(f"{path}: cannot read a sensitivity result ({exc})") from None


@dataclass(frozen=True)
class CombinedSe:
    """A fitted parameter's se fit-only and with the input, seed and discretisation spreads."""

    effect: str
    symbol: str
    unit: str
    theta: float
    se_fit: float
    sd_inputs: float
    sd_seed: float
    sd_disc: float
    se_total: float
    prior_span: float  # width of the parameter's fit range

    @property
    def identifiable(self) -> bool:
        """False when the total se spans the whole prior range (or is not finite)."""
        return math.isfinite(self.se_total) and self.se_total < self.prior_span

    @property
    def words(self) -> str:
        unit = "" if self.unit in ("", "-") else f" {self.unit}"
        head = f"{self.symbol} = {self.theta:.3g}{unit}: se fit only {self.se_fit:.2g}, with the unknown inputs "
        tail = f"(inputs {self.sd_inputs:.2g}, seed {self.sd_seed:.2g}, discretisation {self.sd_disc:.2g})"
        if not self.identifiable:
            return (
                head
                + f"{self.se_total:.2g}: not identifiable (spans its prior range {self.prior_span:.3g}{unit}) "
                + tail
            )
        return head + f"{self.se_total:.2g} " + tail


def combine(
    effect: str,
    symbol: str,
    unit: str,
    theta: float,
    se_fit: float,
    prior: tuple[float, float],
    spread: ParameterSpread,
) -> CombinedSe:
    """A fitted parameter with the measured spreads of sensitivity.json added (`total_se`)."""
    return CombinedSe(
        effect,
        symbol,
        unit,
        float(theta),
        float(se_fit),
        spread.sd_inputs,
        spread.sd_seed,
        spread.sd_disc,
        total_se(se_fit, spread.sd_inputs, spread.sd_seed, spread.sd_disc),
        abs(prior[1] - prior[0]),
    )


@dataclass(frozen=True)
class Fitted:
    """A fitted parameter as the reconcile or the plan reports it (the effect's display unit)."""

    effect: str
    symbol: str
    unit: str
    theta: float
    se_fit: float
    prior: tuple[float, float]


def find_sensitivity(study_dir: Path, explicit: Path | None) -> tuple[Path, SensitivityResult] | None:
    """`bionic sensitivity`'s result: the explicit file (`--input-uncertainty`), else the study
    folder's sensitivity.json; None when there is neither.  Read before any engine run, so a bad
    file fails first."""
    path = explicit or Path(study_dir) / SENSITIVITY_JSON
    if explicit is None and not path.is_file():
        return None
    return path, read_sensitivity(path)


def carried(found: tuple[Path, SensitivityResult] | None, fitted: Sequence[Fitted]) -> dict[str, object] | None:
    """reconcile.json's / plan.json's ``input_uncertainty``: each fitted parameter's se fit-only and
    total (`combine`), and the effects the sensitivity result has no spread for."""
    if found is None:
        return None
    path, result = found
    parameters: list[dict[str, object]] = []
    missing: list[str] = []
    for f in fitted:
        spread = result.parameter(f.effect)
        if spread is None:
            missing.append(f.effect)
            continue
        c = combine(f.effect, f.symbol, f.unit, f.theta, f.se_fit, f.prior, spread)
        parameters.append({**asdict(c), "identifiable": c.identifiable, "words": c.words})
    return {"source": str(path), "parameters": parameters, "not_measured": missing}
