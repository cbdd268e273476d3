"""The measured-data CSV of `bionic reconcile`: one row per experiment.

Columns (docs/reconcile.md):

* ``kind`` (required): ``bending`` or ``sliding`` -- which simulation predicts the row;
* ``id`` (optional): a label for the row (default ``row<N>``);
* condition columns (optional; a missing one takes the study's value): see :data:`CONDITIONS`;
* response columns: see :data:`RESPONSES`; a row fills one or more responses of its kind;
* ``u_<response>`` (optional): the standard uncertainty of that value, same unit;
* ``data_origin`` (optional): ``measured`` (blank: the same) or ``synthetic`` -- values made by a
  model, not a lab (`synthetic.py` writes it); a file with a synthetic row is marked synthetic in
  reconcile.json, reconcile.md and the study report.

Rows of the same kind with identical conditions are replicates: their mean is compared with the
model, its uncertainty is the pooled within-group standard deviation / sqrt(n) (or, when
``u_<response>`` is given, sqrt(mean u^2 / n)).  Rows with neither a stated uncertainty nor
replicates get the uncertainty from the scatter of the residuals (``uncertainty: scatter``), or
from ``--u-rel`` when the user states a relative uncertainty.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from bionic.errors import DataError

if TYPE_CHECKING:  # pandas, numpy and the responses (the study, geometry) are imported where used: the
    # CSV's syntax (duplicate column, not UTF-8, a row longer than the header) is checked without them
    import pandas as pd

KINDS = ("bending", "sliding")


def __getattr__(name: str) -> Any:
    """`RESPONSES` (bionic.reconcile.responses), still importable from here, loaded on first use."""
    if name == "RESPONSES":
        from bionic.reconcile.responses import RESPONSES

        return RESPONSES
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class Condition:
    """A condition column: how it sets the study of a row."""

    name: str
    kinds: tuple[str, ...]
    unit: str
    description: str
    to_study: Callable[[Any], dict[str, Any]]
    low: float = 0.0
    high: float = math.inf
    choices: tuple[str, ...] = ()  # a categorical condition

    @property
    def categorical(self) -> bool:
        return bool(self.choices)


def _diameter(value: Any) -> dict[str, Any]:
    # the bond disk is the stalk's outer radius (the study's default): change both together
    return {"stalk.outer_diameter_mm": float(value), "stalk.bond.radius_mm": float(value) / 2}


CONDITIONS: dict[str, Condition] = {
    c.name: c
    for c in (
        Condition(
            "stalk_diameter_mm",
            KINDS,
            "mm",
            "stalk outer diameter d (sets stalk.outer_diameter_mm and the bond radius d/2)",
            _diameter,
            0.5,
            50.0,
        ),
        Condition(
            "span_mm",
            ("bending",),
            "mm",
            "support span L of the bending test",
            lambda v: {"bending.span_mm": float(v)},
            1.0,
            1000.0,
        ),
        Condition(
            "sample_length_mm",
            ("bending",),
            "mm",
            "bending sample length",
            lambda v: {"bending.sample_length_mm": float(v)},
            1.0,
            1000.0,
        ),
        Condition(
            "load_N",
            ("sliding",),
            "N",
            "normal load of the sliding test",
            lambda v: {"sliding.load_N": float(v)},
            1e-4,
            1e3,
        ),
        Condition(
            "speed_mm_per_s",
            ("sliding",),
            "mm/s",
            "sliding speed",
            lambda v: {"sliding.speed_mm_per_s": float(v)},
            1e-3,
            1e4,
        ),
        Condition(
            "bump_diameter_mm",
            ("sliding",),
            "mm",
            "bump diameter D",
            lambda v: {"plate.bump_diameter_mm": float(v)},
            0.01,
            30.0,
        ),
        Condition(
            "bump_spacing_mm",
            ("sliding",),
            "mm",
            "bump spacing S",
            lambda v: {"plate.bump_spacing_mm": float(v)},
            0.0,
            30.0,
        ),
        Condition(
            "test_duration_h",
            ("sliding",),
            "h",
            "hours of the wear test at which the plate was weighed (interrupted weighing; bionic plan)",
            lambda v: {"wear.test_duration_h": float(v)},
            1e-2,
            1e5,
        ),
        Condition(
            "plate_kind",
            ("sliding",),
            "",
            "bottom plate: smooth or bumped",
            lambda v: {"plate.kind": str(v)},
            choices=("smooth", "bumped"),
        ),
    )
}

RESERVED = ("kind", "id", "data_origin")
#: the values of the data_origin column (blank = measured)
ORIGINS = ("measured", "synthetic")


@dataclass
class MeasuredData:
    """Validated measurements as observations (one per row group and response)."""

    source: str
    observations: pd.DataFrame  # obs, label, kind, response, value, u, n, + condition columns
    conditions: list[str]
    uncertainty: str  # stated | replicates | mixed | relative | scatter
    rows_read: int
    notes: list[str] = field(default_factory=list)
    synthetic: bool = False  # a row says data_origin = synthetic (made by a model, not measured)

    @property
    def n(self) -> int:
        return int(len(self.observations))

    def condition_values(self, index: int) -> dict[str, Any]:
        """The condition columns a row states (missing = the study's value)."""
        row = self.observations.iloc[index]
        out: dict[str, Any] = {}
        for name in self.conditions:
            value = row[name]
            if isinstance(value, str) or (value is not None and not (isinstance(value, float) and math.isnan(value))):
                out[name] = value
        return out


def _number(text: Any, where: str, low: float, high: float, allow_zero: bool = True) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise DataError(f"{where} = {text!r}: not a number") from None
    if not math.isfinite(value):
        raise DataError(f"{where} = {text!r}: must be a finite number")
    ok_low = value >= low if allow_zero else value > low
    if not ok_low or value > high:
        bound = ">=" if allow_zero else ">"
        raise DataError(f"{where} = {value:g}: allowed range is {bound} {low:g} and <= {high:g}")
    return value


def _blank(value: Any) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value)) or str(value).strip() == ""


#: The largest measured-data CSV read [bytes] (a lab's table is a few kB).
MAX_CSV_BYTES = 16 << 20


def read_measured(path: str | Path, u_rel: float | None = None) -> MeasuredData:
    """Read and validate a measured-data CSV; raise DataError naming row, column, value and range."""
    return parse_measured(read_measured_table(Path(path)), str(path), u_rel=u_rel)


def read_measured_table(path: Path) -> pd.DataFrame:
    """The CSV as a table of text cells; its `attrs["lines"]` holds the file line of each row.

    Comment (`#`) and blank lines are skipped but counted, so errors name the line an editor
    shows; a duplicate column, a row with more cells than the header, a cell that is not UTF-8
    are one-line errors naming the line (and column)."""
    import csv
    import io

    where = f"--measured {path}"
    if path.is_dir():
        raise DataError(f"{where}: is a folder, not a CSV file")
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_CSV_BYTES + 1)
    except FileNotFoundError:
        raise DataError(f"{where}: no such file") from None
    except OSError as exc:
        raise DataError(f"{where}: cannot read ({exc.strerror})") from None
    if len(data) > MAX_CSV_BYTES:
        raise DataError(f"{where}: larger than {MAX_CSV_BYTES} bytes (refused)")
    header: list[str] | None = None
    rows: list[list[str]] = []
    lines: list[int] = []
    for number, raw in enumerate(data.splitlines(), start=1):
        try:
            text = raw.decode("utf-8-sig" if number == 1 else "utf-8")
        except UnicodeDecodeError as exc:
            column = raw[: exc.start].count(b",") + 1
            raise DataError(f"{where} line {number} column {column}: not UTF-8 text") from None
        if not text.strip() or text.lstrip().startswith("#"):
            continue
        try:
            cells = [c.strip() for c in next(csv.reader(io.StringIO(text), skipinitialspace=True))]
        except csv.Error as exc:
            raise DataError(f"{where} line {number}: not a CSV row ({exc})") from None
        if header is None:
            header = cells
            seen: dict[str, int] = {}
            for index, name in enumerate(header, start=1):
                if name in seen:
                    raise DataError(
                        f"{where} line {number}: column {name[:40]!r} appears twice (columns {seen[name]} and {index})"
                    )
                seen[name] = index
            continue
        if len(cells) > len(header):
            raise DataError(f"{where} line {number}: {len(cells)} cells, the header has {len(header)} columns")
        rows.append(cells + [""] * (len(header) - len(cells)))
        lines.append(number)
    if header is None:
        raise DataError(f"{where}: no header row (an empty file?)")
    import pandas as pd

    frame = pd.DataFrame(rows, columns=header, dtype=str)
    frame.attrs["lines"] = lines
    return frame


def parse_measured(frame: pd.DataFrame, source: str = "measured", u_rel: float | None = None) -> MeasuredData:
    """Validate a table of measurements (all cells as text or numbers) into observations."""
    import pandas as pd

    from bionic.reconcile.responses import RESPONSES

    if u_rel is not None and not (0 < u_rel < 1):
        raise DataError(f"--u-rel {u_rel}: a relative standard uncertainty must be in (0, 1)")
    frame = frame.rename(columns=lambda c: str(c).strip())
    columns = list(frame.columns)
    allowed = set(RESERVED) | set(CONDITIONS) | set(RESPONSES) | {f"u_{r}" for r in RESPONSES}
    for column in columns:
        if column not in allowed:
            raise DataError(
                f"{source}: unknown column {column!r} (allowed: kind, id, data_origin, conditions "
                f"{', '.join(CONDITIONS)}; responses {', '.join(RESPONSES)}; u_<response>)"
            )
    if "kind" not in columns:
        raise DataError(f"{source}: column 'kind' is required (bending or sliding)")
    if len(set(columns)) != len(columns):
        raise DataError(f"{source}: a column name appears twice")
    for column in columns:
        if column.startswith("u_") and column[2:] not in columns:
            raise DataError(f"{source}: column {column!r} without its response column {column[2:]!r}")
    if frame.empty:
        raise DataError(f"{source}: no data rows")
    conditions = [c for c in CONDITIONS if c in columns]
    responses = [r for r in RESPONSES if r in columns]
    if not responses:
        raise DataError(f"{source}: no response column (one of {', '.join(RESPONSES)})")

    records: list[dict[str, Any]] = []
    labels: set[str] = set()
    synthetic_rows: list[str] = []
    file_lines = frame.attrs.get("lines")
    for position, (i, row) in enumerate(frame.iterrows()):
        line = file_lines[position] if file_lines else int(i) + 2  # header is line 1
        where = f"{source} line {line}"
        kind = str(row["kind"]).strip()
        if kind not in KINDS:
            raise DataError(f"{where}: kind = {kind!r}: allowed values are {', '.join(KINDS)}")
        label = str(row["id"]).strip() if "id" in columns and not _blank(row["id"]) else f"row{position + 1}"
        if not label.replace("_", "").replace("-", "").replace(".", "").isalnum() or len(label) > 64:
            raise DataError(f"{where}: id = {label!r}: letters, digits, '_', '-', '.' only (at most 64)")
        labels.add(label)
        if "data_origin" in columns and not _blank(row["data_origin"]):
            origin = str(row["data_origin"]).strip()
            if origin not in ORIGINS:
                raise DataError(f"{where}: data_origin = {origin!r}: allowed values are {', '.join(ORIGINS)}")
            if origin == "synthetic":
                synthetic_rows.append(label)
        cond: dict[str, Any] = {}
        for name in conditions:
            spec = CONDITIONS[name]
            value = row[name]
            if _blank(value):
                cond[name] = None
                continue
            if kind not in spec.kinds:
                raise DataError(
                    f"{where}: {name} = {value!r}: not a condition of a {kind} experiment "
                    f"(only {', '.join(spec.kinds)})"
                )
            if spec.categorical:
                text = str(value).strip()
                if text not in spec.choices:
                    raise DataError(f"{where}: {name} = {text!r}: allowed values are {', '.join(spec.choices)}")
                cond[name] = text
            else:
                cond[name] = _number(value, f"{where}: {name}", spec.low, spec.high, allow_zero=spec.low == 0)
        filled = 0
        for name in responses:
            response = RESPONSES[name]
            value = row[name]
            if _blank(value):
                continue
            if response.kind != kind:
                raise DataError(f"{where}: {name} = {value!r}: a {response.kind} response in a {kind} row")
            y = _number(value, f"{where}: {name}", response.low, response.high, allow_zero=response.allow_zero)
            u = math.nan
            ucol = f"u_{name}"
            if ucol in columns and not _blank(row[ucol]):
                u = _number(row[ucol], f"{where}: {ucol}", 0.0, math.inf, allow_zero=False)
            records.append({"label": label, "kind": kind, "response": name, "value": y, "u_row": u, **cond})
            filled += 1
        if filled == 0:
            raise DataError(
                f"{where}: no response value (fill one of "
                f"{', '.join(r for r in responses if RESPONSES[r].kind == kind) or 'the ' + kind + ' responses'})"
            )
    long = pd.DataFrame.from_records(records)
    data = _group_replicates(long, source, conditions, u_rel, rows_read=len(frame))
    if synthetic_rows:
        data.synthetic = True
        share = "every row" if len(synthetic_rows) == len(frame) else f"rows {', '.join(synthetic_rows)}"
        data.notes.append(f"synthetic data: {share} made by a model (data_origin = synthetic), not measured")
    return data


def _group_key(frame: pd.DataFrame, conditions: list[str]) -> pd.Series:
    import pandas as pd

    parts = [frame["kind"], frame["response"]] + [
        frame[c].map(lambda v: "" if v is None else repr(v)) for c in conditions
    ]
    return pd.Series(["|".join(str(p) for p in t) for t in zip(*parts)], index=frame.index)


def _group_replicates(
    long: pd.DataFrame, source: str, conditions: list[str], u_rel: float | None, rows_read: int
) -> MeasuredData:
    import numpy as np
    import pandas as pd

    long = long.copy()
    long["key"] = _group_key(long, conditions)
    notes: list[str] = []
    groups = list(long.groupby("key", sort=False))
    # pooled within-group variance per response (replicate scatter)
    pooled: dict[str, float] = {}
    for response, part in long.groupby("response"):
        ss, dof = 0.0, 0
        for _, g in part.groupby("key"):
            if len(g) >= 2:
                ss += float(((g["value"] - g["value"].mean()) ** 2).sum())
                dof += len(g) - 1
        if dof > 0:
            pooled[str(response)] = math.sqrt(ss / dof)
    out: list[dict[str, Any]] = []
    modes: set[str] = set()
    for obs, (_, g) in enumerate(groups):
        first = g.iloc[0]
        n = len(g)
        mean = float(g["value"].mean())
        stated = g["u_row"].to_numpy(dtype=float)
        if np.isfinite(stated).all():
            u = math.sqrt(float(np.mean(stated**2)) / n)
            modes.add("stated")
        elif n >= 2 or first["response"] in pooled:
            sd = pooled.get(str(first["response"]), math.nan)
            if not math.isfinite(sd) or sd <= 0:
                raise DataError(
                    f"{source}: replicates of {first['response']} at {first['label']} are identical "
                    f"(zero scatter): state u_{first['response']}"
                )
            u = sd / math.sqrt(n)
            modes.add("replicates")
        elif u_rel is not None:
            u = u_rel * abs(mean)
            modes.add("relative")
        else:
            u = math.nan
            modes.add("scatter")
        if np.isfinite(stated).any() and not np.isfinite(stated).all():
            raise DataError(
                f"{source}: replicates of {first['response']} at {first['label']}: give "
                f"u_{first['response']} on all of them or on none"
            )
        label = first["label"] if n == 1 else "+".join(dict.fromkeys(g["label"]))
        rec = {
            "obs": obs,
            "label": label,
            "kind": first["kind"],
            "response": first["response"],
            "value": mean,
            "u": u,
            "n": n,
        }
        for c in conditions:
            rec[c] = first[c]
        out.append(rec)
    if "scatter" in modes and len(modes) > 1:
        raise DataError(
            f"{source}: some values have an uncertainty (u_ column or replicates) and some have none; "
            f"give all an uncertainty, or none (then it comes from the residual scatter), or use --u-rel"
        )
    mode = modes.pop() if len(modes) == 1 else "mixed"
    obs_frame = pd.DataFrame.from_records(out)
    if mode == "scatter":
        notes.append(
            "no stated uncertainty and no replicates: the uncertainty is estimated from the scatter of "
            "the residuals (chi^2 tests become F tests)"
        )
        if obs_frame["response"].nunique() > 1:
            raise DataError(
                f"{source}: several responses without uncertainties: state u_<response> or --u-rel "
                f"(one scatter cannot serve quantities of different units)"
            )
    return MeasuredData(source, obs_frame, conditions, mode, rows_read, notes)
