"""`bionic study`: calibrate -> doe -> optimize (+ confirm) -> optimize_wear (+ confirm) -> hertz ->
report, resumable.

`optimize` analyses the design response (design.response) into the study folder;
`optimize_wear` the wear response (design.wear_response, goal min; `none` switches it off) into
`responses/<name>/`, each with its own confirmation runs, so neither overwrites the other.

Each step leaves a stamp `<study_dir>/steps/<step>.json` written atomically after it finished:
the hash of its inputs (the resolved study, the stamps of the steps before it, the bionic
version and the deck templates) and the files it produced.  A step whose stamp matches and whose
files exist is skipped; any other step runs, and its engine runs come from the run-folder cache
when they are done.  "Up to date" means the same inputs and the same file contents (sha256
recorded in the stamp): a step's file rewritten by a standalone command since makes that step
run again.  The study folder is the resolved study's own (`bionic.study.folder`), so a stamp is
never compared with another study's outputs.  So a study interrupted at any point (Ctrl-C or
SIGKILL) continues where it stopped: finished runs are reused, unfinished ones redone, and no
step is taken as done before its stamp is written.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict

from bionic import __version__
from bionic.decks import templates_dir
from bionic.engine.run import canonical_json
from bionic.files import atomic_write_text
from bionic.study_files import HERTZ_DIR

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session

STEPS_DIR = "steps"


@dataclass
class StepOutcome:
    name: str
    status: str  # "ran" | "skipped"
    seconds: float
    files: dict[str, str] = field(default_factory=dict)
    headline: dict[str, Any] = field(default_factory=dict)


@dataclass
class StudyResult:
    steps: list[StepOutcome]
    study_dir: Path

    def absolute(self, path: str) -> str:
        """A step's file as an absolute path (the stamps keep them relative to the study folder)."""
        return os.path.abspath(self.study_dir / path)

    def payload(self) -> dict[str, Any]:
        """The study's --json details: each step's status, time and files (absolute paths); every
        step's files also under `files` as `<step>.<name>`."""
        return {
            "study_dir": os.path.abspath(self.study_dir),
            "steps": {
                s.name: {
                    "status": s.status,
                    "seconds": round(s.seconds, 2),
                    "files": {k: self.absolute(v) for k, v in s.files.items()},
                    "headline": s.headline,
                }
                for s in self.steps
            },
            "files": {f"{s.name}.{k}": self.absolute(v) for s in self.steps for k, v in s.files.items()},
        }


def _code_fingerprint() -> str:
    digest = hashlib.sha256(__version__.encode())
    for path in sorted(templates_dir().glob("*.j2")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _stamp_path(study_dir: Path, name: str) -> Path:
    return study_dir / STEPS_DIR / f"{name}.json"


class StepStamp(TypedDict):
    """The stamp of a finished step, `<study_dir>/steps/<step>.json`."""

    step: str
    inputs: str  # hash of everything the step read
    files: dict[str, str]  # name -> path, relative to the study folder when inside it
    digests: dict[str, str]  # name -> sha256 of the file as the step wrote it
    headline: dict[str, Any]
    seconds: float
    finished: float  # time.time() when the step finished


def _read_stamp(study_dir: Path, name: str) -> StepStamp | None:
    try:
        return json.loads(_stamp_path(study_dir, name).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _digest(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def _digests(files: dict[str, str], study_dir: Path) -> dict[str, str]:
    return {name: _digest(Path(study_dir) / p) or "" for name, p in files.items()}


def _up_to_date(stamp: StepStamp | None, inputs: str, study_dir: Path) -> bool:
    """The stamp's inputs match and every file it names is there with the content the step
    wrote (a file another command rewrote since, e.g. a standalone `bionic hertz`, makes the
    step run again; a stamp without digests, from before they were recorded, is not trusted)."""
    if not stamp or stamp.get("inputs") != inputs:
        return False
    files, digests = stamp.get("files", {}), stamp.get("digests")
    if not isinstance(digests, dict) or set(digests) != set(files):
        return False
    return all(_digest(Path(study_dir) / p) == digests[name] for name, p in files.items())


def _files_of(payload: dict[str, Any], study_dir: Path) -> dict[str, str]:
    """The step's files, relative to the study folder when inside it (a copied or moved study
    folder keeps working); files elsewhere keep their absolute path."""
    files = payload.get("files", {}) if isinstance(payload, dict) else {}
    root = Path(study_dir).resolve()
    out = {}
    for k, v in files.items():
        if isinstance(v, (str, Path)) and Path(v).is_file():
            path = Path(v).resolve()
            out[str(k)] = path.relative_to(root).as_posix() if path.is_relative_to(root) else str(path)
    return out


def _headline(payload: dict[str, Any], keys: tuple[str, ...]) -> dict[str, Any]:
    return {k: payload[k] for k in keys if k in payload and isinstance(payload[k], (int, float, str, bool))}


def _calibrate(session: Session) -> dict[str, Any]:
    from bionic.workflows.calibrate import run_calibration

    return run_calibration(session).payload()


def _doe(session: Session) -> dict[str, Any]:
    from bionic.workflows.doe import run_doe

    return run_doe(session).payload()


def _optimize(session: Session, confirm_runs: int) -> dict[str, Any]:
    from bionic.workflows import optimize as flow

    report = flow.analyze(flow.study_request(session), session.study_dir, study=session.study)
    if confirm_runs:
        flow.confirm(session, report, confirm_runs)
    return report.payload()


def _optimize_wear(session: Session, confirm_runs: int) -> dict[str, Any]:
    from bionic.workflows import optimize as flow

    report = flow.wear_analysis(session, confirm_runs)
    if report is None:
        return {"response": "none", "files": {}}
    return report.payload()


def _hertz(session: Session) -> dict[str, Any]:
    from bionic.workflows.hertz import run_hertz

    result = run_hertz(session.study, session.study_dir / HERTZ_DIR)
    return {"files": {k: str(v) for k, v in result.files.items()}}


def _report(session: Session) -> dict[str, Any]:
    from bionic.workflows.report import run_report

    return run_report(session).payload()


def plan_steps(confirm_runs: int) -> list[tuple[str, Callable[[Session], dict[str, Any]], tuple[str, ...]]]:
    """The study's steps in order, with the headline keys each reports."""
    return [
        ("calibrate", _calibrate, ("normal_stiffness_N_per_m3", "verified_modulus_Pa", "relative_error")),
        ("doe", _doe, ("response", "runs", "baseline")),
        ("optimize", lambda s: _optimize(s, confirm_runs), ("response",)),
        (
            "optimize_wear",
            lambda s: _optimize_wear(s, confirm_runs),
            ("response", "predicted", "on_edge", "change_vs_baseline_percent"),
        ),
        ("hertz", _hertz, ()),
        ("report", _report, ()),
    ]


def run_study(
    session: Session, confirm_runs: int = 2, only: tuple[str, ...] = (), progress: Callable[[str], None] | None = None
) -> StudyResult:
    """Run every step whose inputs changed or whose files are missing; skip the rest."""
    study_dir = session.study_dir
    (study_dir / STEPS_DIR).mkdir(parents=True, exist_ok=True)
    base = canonical_json(
        {"study": session.study.model_dump(mode="json"), "code": _code_fingerprint(), "confirm": confirm_runs}
    )
    upstream = ""
    outcomes: list[StepOutcome] = []
    for name, action, keys in plan_steps(confirm_runs):
        inputs = hashlib.sha256(f"{name}|{base}|{upstream}".encode()).hexdigest()
        upstream = hashlib.sha256(f"{upstream}|{inputs}".encode()).hexdigest()
        if only and name not in only:
            continue
        stamp = _read_stamp(study_dir, name)
        started = time.perf_counter()
        if not session.force and stamp is not None and _up_to_date(stamp, inputs, study_dir):
            outcomes.append(StepOutcome(name, "skipped", 0.0, stamp.get("files", {}), stamp.get("headline", {})))
            if progress:
                progress(f"{name}: up to date, skipped")
        else:
            if progress:
                progress(f"{name}: running")
            payload = action(session)
            files = _files_of(payload, study_dir)
            headline = _headline(payload, keys)
            seconds = time.perf_counter() - started
            stamp = {
                "step": name,
                "inputs": inputs,
                "files": files,
                "digests": _digests(files, study_dir),
                "headline": headline,
                "seconds": seconds,
                "finished": time.time(),
            }
            atomic_write_text(_stamp_path(study_dir, name), json.dumps(stamp, indent=2, sort_keys=True) + "\n")
            outcomes.append(StepOutcome(name, "ran", seconds, files, headline))
            if progress:
                progress(f"{name}: done in {seconds:.1f} s")
    return StudyResult(outcomes, study_dir)
