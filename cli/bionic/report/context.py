"""What a report section is given and what it gives back.

A section (`bionic.report.sections.<name>`) is a `SectionSpec`: its key, title, the files it reads
(relative to the study folder), the shared inputs it uses and `build(context) -> (Section, Facts)`.
The shared inputs (`Inputs`: calibration.json, optimum.json, results.csv, the chosen runs ...) are
read once, before any section; a section reads nothing another section computed, so the order
they are built in does not matter. `Facts` is all a section hands on: headline numbers for
`--json` and lines for the front page.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import pandas as pd

from bionic import study_files as sf
from bionic.errors import BionicError, DataError
from bionic.files import atomic_write_bytes, write_csv
from bionic.report import sources as src
from bionic.report.html import Section
from bionic.report.output import FigureOptions
from bionic.study import Study

_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

#: a JSON document as a producer wrote it (optimum.json, calibration.json, hertz.json): read as is
JsonDoc = dict[str, Any]


class Finding(NamedTuple):
    """One line of the front page's headline results: a topic, the result, its caveat."""

    topic: str
    result: str
    caveat: str


@dataclass(frozen=True)
class Facts:
    """What a section hands on: headline numbers (`--json`) and its front-page findings."""

    headline: Mapping[str, object] = field(default_factory=dict)
    findings: tuple[Finding, ...] = ()


@dataclass
class Inputs:
    """The files several sections read, read once; `problems` maps an input's name (a field of
    this class, or "runs") to why it could not be read."""

    study: Study
    calibration: JsonDoc | None = None
    optimum: JsonDoc | None = None
    results: pd.DataFrame | None = None
    confirmation: pd.DataFrame | None = None
    hertz: JsonDoc | None = None
    wear_optimum: JsonDoc | None = None
    wear_confirmation: pd.DataFrame | None = None
    choice: src.RunChoice = field(default_factory=lambda: src.RunChoice(None, None, {}, ""))
    #: every done sliding run of the study (design, confirmation, `bionic simulate`), the choice's candidates
    runs: list[src.SlidingRun] = field(default_factory=list)
    run_notes: list[str] = field(default_factory=list)
    problems: dict[str, list[str]] = field(default_factory=dict)

    @property
    def response(self) -> str:
        """The design response: optimum.json's, else the study's."""
        if self.optimum and self.optimum.get("response"):
            return str(self.optimum["response"])
        return self.study.design.response

    @property
    def wear_response(self) -> str:
        return self.study.design.wear_response

    def problems_of(self, uses: tuple[str, ...]) -> list[str]:
        """The problems of the inputs named in `uses`, in the order they were read."""
        return [p for name, found in self.problems.items() if name in uses for p in found]


def load_inputs(study: Study, study_dir: Path) -> Inputs:
    """Read the shared inputs once; an unreadable file is recorded as a problem of that input
    (the sections that use it show it; the others are built as usual)."""
    inputs = Inputs(study)

    def read(reader: Callable[[Path], Any], relative: str, name: str) -> Any:
        try:
            return reader(study_dir / relative)
        except (BionicError, OSError) as exc:
            inputs.problems.setdefault(name, []).append(str(exc))
            return None

    inputs.calibration = read(src.read_json_file, sf.CALIBRATION_JSON, "calibration")
    inputs.optimum = read(src.read_json_file, sf.OPTIMUM_JSON, "optimum")
    inputs.results = read(src.read_csv_file, sf.RESULTS_CSV, "results")
    inputs.confirmation = read(src.read_csv_file, sf.CONFIRMATION_CSV, "confirmation")
    inputs.hertz = read(src.read_json_file, f"{sf.HERTZ_DIR}/{sf.HERTZ_JSON}", "hertz")
    wear = inputs.wear_response
    if wear != "none":
        folder = sf.response_dir(Path("."), wear).as_posix()
        inputs.wear_optimum = read(src.read_json_file, f"{folder}/{sf.OPTIMUM_JSON}", "wear_optimum")
        inputs.wear_confirmation = read(src.read_csv_file, f"{folder}/{sf.CONFIRMATION_CSV}", "wear_confirmation")
    try:
        runs = src.collect_runs(study_dir, study, inputs.results, inputs.confirmation, inputs.run_notes)
    except (BionicError, OSError) as exc:
        runs = []
        inputs.problems.setdefault("runs", []).append(f"sliding runs: {exc}")
    inputs.runs = runs
    inputs.choice = src.choose_runs(runs, study, inputs.optimum)
    return inputs


@dataclass
class Context:
    """What a section's `build` gets: the study, its folder, the staging folder the report is
    assembled in, the figure options, the shared inputs, and helpers that write into the staging
    folder and record each file written (a failed section's files are removed by the caller)."""

    study: Study
    study_dir: Path
    staging: Path
    options: FigureOptions
    inputs: Inputs
    command_args: str = ""
    files: list[str] = field(default_factory=list)

    def cmd(self, command: str) -> str:
        """A command as a missing part names it (with the report call's study file, --workspace ...)."""
        return f"{command} {self.command_args}".strip()

    def source(self, relative: str) -> Path | None:
        """A file of the study folder (inside it, existing), else None."""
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
        """Write a table into the report; returns its name."""
        write_csv(frame, self.staging / name)
        self.files.append(name)
        return name

    def figure(self, build: Callable[..., Any], name: str, *args: Any, **kwargs: Any) -> str:
        """Draw a figure (`build` returns a matplotlib Figure) and save it in every requested
        format (`--format`, `--dpi`); returns the PNG's name (the page shows the PNG)."""
        for written in self.options.save(build(*args, **kwargs), self.staging / name):
            self.files.append(written.name)
        return name

    def written(self, name: str) -> str:
        """Record a file a section wrote into the staging folder itself (e.g. VTK)."""
        self.files.append(name)
        return name


def _no_findings(inputs: Inputs) -> tuple[Finding, ...]:
    return ()


@dataclass(frozen=True)
class SectionSpec:
    """One report section: `key` (HTML id, --json), `title` (shown if its build fails), the files
    it reads relative to the study folder, the shared inputs it `uses` (their read problems are
    its problems), `build`, and `front`: front-page findings from the shared inputs alone (shown
    even if `build` fails; findings `build` computes go in its Facts)."""

    key: str
    title: str
    reads: tuple[str, ...]
    uses: tuple[str, ...]
    build: Callable[[Context], tuple[Section, Facts]]
    front: Callable[[Inputs], tuple[Finding, ...]] = _no_findings


def set_status(section: Section, present: list[bool], what: str) -> None:
    """done / partial / missing from which parts are present; a missing or partial part with a
    `what` names the command that makes it."""
    section.status = "done" if all(present) else "partial" if any(present) else "missing"
    if section.status == "missing" and what:
        section.todo.append(f"Not run yet: {what}. Produce with {section.command}.")
    elif section.status == "partial" and what:
        section.todo.append(f"Partly missing: {what}. Produce with {section.command}.")


def g(value: Any) -> str:
    """A number as 4 significant digits; '?' if not a finite number."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return "?"
    return f"{number:.4g}" if math.isfinite(number) else "?"


def file_prefix(optimum: JsonDoc | None) -> str:
    """File prefix `bionic optimize` uses for several responses (none for one)."""
    if not optimum or len(optimum.get("analyses", []) or []) <= 1:
        return ""
    return f"{sf.safe_name(str(optimum.get('response')))}_"
