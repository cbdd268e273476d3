"""One study folder = one resolved study.

A resolved study (defaults <- profile <- file <- `--set`) has a key: the sha256 of its fields
that can change a result (all but `description`, `engine.workers`, `engine.timeout_s`). The
study folder `<workspace>/<name>/` describes itself in `study.json` (the key, the profile, the
resolved study and the command that first wrote it). A command whose resolved study has another
key never writes into that folder: it writes into its own `<workspace>/<name>-<key[:8]>/` and says
so in one line, so study-level outputs (calibration, doe results, optimum, responses/, hertz/,
reconcile/, report/) of two sets of inputs are never mixed. Readers (`bionic report`) take the
profile and settings from the folder's `study.json`, not from the command line's defaults.

A folder written before `study.json` existed (legacy) is never written into again (its inputs
are unknown, so nothing could be added to it without risking a mix): a writer goes to
`<name>-<key8>/`; `bionic report` still reads it, at the profile its doe.json / calibration.json
record.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bionic import __version__
from bionic.engine.run import safe_folder
from bionic.errors import DataError, StudyError
from bionic.files import atomic_write_text
from bionic.study.model import Study, validate_study
from bionic.study_files import (
    CALIBRATION_FAILED_JSON,
    CALIBRATION_JSON,
    HERTZ_DIR,
    OPTIMUM_JSON,
    RECONCILE_DIR,
    REPORT_DIR,
    RESPONSES_DIR,
    RESULTS_CSV,
    STUDY_JSON,
)

#: fields that never change a result: free text and how runs are scheduled
NOT_IN_KEY: tuple[str, ...] = ("description", "engine.workers", "engine.timeout_s", "plan", "sensitivity")
#: fields added after studies existed: left out of the key while at this value (the behaviour
#: before the field), so the folders of earlier studies keep their key
KEY_OMITTED_AT: dict[str, object] = {
    "stalk.representation": "truss",
    "wear.stages": 0,
    "wear.stage_first_s": 600.0,
    "wear.stage_law": "archard",
    "wear.stage_rule": "start",
    "wear.run_in_level": "paper_smooth_rate",
}
#: what marks a folder as holding study-level outputs (a folder with only run folders holds none)
STUDY_OUTPUTS: tuple[str, ...] = (
    CALIBRATION_JSON,
    CALIBRATION_FAILED_JSON,
    RESULTS_CSV,
    OPTIMUM_JSON,
    RESPONSES_DIR,
    HERTZ_DIR,
    RECONCILE_DIR,
    REPORT_DIR,
    "steps",
)
#: files in which earlier versions recorded the profile of a folder's outputs
_PROFILE_RECORDS: tuple[str, ...] = ("doe.json", CALIBRATION_JSON)
SHORT_KEY = 8


@dataclass(frozen=True)
class StudyOrigin:
    """The command-line inputs a study was resolved from (for study.json and the commands a
    report names): the study file, `--profile` and the `--set` items."""

    file: str | None = None
    profile: str | None = None
    overrides: tuple[str, ...] = ()

    def args(self, workspace: str | None = None) -> list[str]:
        """The inputs as command-line arguments (study file, --workspace, --profile, --set ...)."""
        out = [self.file] if self.file else []
        if workspace:
            out += ["--workspace", workspace]
        if self.profile:
            out += ["--profile", self.profile]
        for item in self.overrides:
            out += ["--set", item]
        return out


def _identity(study: Study) -> dict[str, Any]:
    data = study.model_dump(mode="json")
    for dotted in NOT_IN_KEY:
        *parents, last = dotted.split(".")
        node = data
        for part in parents:
            node = node.get(part, {})
        node.pop(last, None)
    for dotted, value in KEY_OMITTED_AT.items():
        *parents, last = dotted.split(".")
        node = data
        for part in parents:
            node = node.get(part, {})
        if node.get(last) == value:
            node.pop(last)
    return data


def study_key(study: Study) -> str:
    """The hash of a resolved study's result-relevant fields (sha256 hex)."""
    text = json.dumps(_identity(study), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(data, Mapping):
        out: dict[str, Any] = {}
        for key, value in data.items():
            out.update(_flatten(value, f"{prefix}{key}."))
        return out
    return {prefix.rstrip("."): data}


def differences(old: Study, new: Study, limit: int = 3) -> str:
    """The fields two resolved studies differ in, as `field old -> new`, at most `limit` of them."""
    a, b = _flatten(_identity(old)), _flatten(_identity(new))
    changed = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    shown = [f"{k} {a.get(k, '-')} -> {b.get(k, '-')}" for k in changed[:limit]]
    more = f" (+{len(changed) - limit} more)" if len(changed) > limit else ""
    return ", ".join(shown) + more if shown else "no field"


@dataclass(frozen=True)
class StoredStudy:
    """A study folder's `study.json`: the key, the resolved study (None if it no longer
    validates) and how it was made. `legacy`: the folder predates study.json (profile from
    its records, no key)."""

    folder: Path
    key: str
    profile: str | None
    study: Study | None
    origin: StudyOrigin = StudyOrigin()
    legacy: bool = False
    problem: str = ""

    @property
    def short(self) -> str:
        return self.key[:SHORT_KEY] if self.key else "no key"

    def describe(self) -> str:
        """`runs/paper-default (profile quick, key 1a2b3c4d)`."""
        what = "no study.json" if self.legacy else f"key {self.short}"
        return f"{self.folder} (profile {self.profile or '?'}, {what})"


def _recorded_profile(folder: Path) -> str | None:
    for name in _PROFILE_RECORDS:
        try:
            value = json.loads((folder / name).read_text(encoding="utf-8")).get("profile")
        except (OSError, ValueError, AttributeError):
            continue
        if isinstance(value, str) and value:
            return value
    return None


def has_outputs(folder: Path) -> bool:
    """True if the folder holds study-level outputs (not only run folders)."""
    return any((Path(folder) / name).exists() for name in STUDY_OUTPUTS)


def read_stored(folder: Path) -> StoredStudy | None:
    """The folder's self-description; a legacy one for a folder with outputs but no study.json;
    None for a folder that does not exist or holds no study-level outputs yet."""
    folder = Path(folder)
    path = folder / STUDY_JSON
    if not path.is_file():
        if folder.is_dir() and has_outputs(folder):
            return StoredStudy(folder, "", _recorded_profile(folder), None, legacy=True)
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        key = str(data["key"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DataError(
            f"{path}: not a readable study.json ({exc.__class__.__name__}); remove it or the folder"
        ) from None
    origin_data = data.get("origin") if isinstance(data.get("origin"), dict) else {}
    origin = StudyOrigin(
        origin_data.get("file"), origin_data.get("profile"), tuple(str(s) for s in origin_data.get("overrides", ()))
    )
    study: Study | None = None
    problem = ""
    try:
        study = validate_study(data.get("study") or {}, source=str(path))
    except StudyError as exc:
        problem = f"{exc} (written by bionic {data.get('bionic', '?')})"
    return StoredStudy(folder, key, data.get("profile"), study, origin, problem=problem)


def write_stored(folder: Path, study: Study, origin: StudyOrigin) -> StoredStudy:
    """Write the folder's study.json (atomically) for this resolved study."""
    key = study_key(study)
    document = {
        "key": key,
        "name": study.name,
        "profile": study.profile,
        "origin": {"file": origin.file, "profile": origin.profile, "overrides": list(origin.overrides)},
        "bionic": __version__,
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "not_in_key": list(NOT_IN_KEY),
        "study": study.model_dump(mode="json"),
    }
    atomic_write_text(Path(folder) / STUDY_JSON, json.dumps(document, indent=2, sort_keys=True) + "\n")
    return StoredStudy(Path(folder), key, study.profile, study, origin)


@dataclass(frozen=True)
class FolderChoice:
    """The study folder a command writes into, and the one line saying why when it is not
    `<workspace>/<name>/` or the folder was adopted (None otherwise)."""

    folder: Path
    stored: StoredStudy
    note: str | None = None
    #: the legacy `<name>/` folder (no study.json) this study's own folder stands beside, if any
    legacy: Path | None = None


def variant_name(study: Study) -> str:
    """`<name>-<key[:8]>`: the folder of a resolved study whose name's folder holds another."""
    return f"{study.name}-{study_key(study)[:SHORT_KEY]}"


def _other(stored: StoredStudy, study: Study) -> str:
    if stored.study is not None:
        return differences(stored.study, study)
    return f"profile {stored.profile or '?'} -> {study.profile}"


def choose_folder(workspace: Path, study: Study, origin: StudyOrigin = StudyOrigin()) -> FolderChoice:
    """The folder this resolved study's outputs go to (created and claimed with study.json):
    `<name>/` if it is this study's or free, else `<name>-<key8>/`."""
    key = study_key(study)
    base = safe_folder(workspace, study.name)
    stored = read_stored(base)
    if stored is None:
        base.mkdir(parents=True, exist_ok=True)
        return FolderChoice(base, write_stored(base, study, origin))
    if stored.key == key:
        return FolderChoice(base, stored)
    variant = safe_folder(workspace, variant_name(study))
    there = read_stored(variant)
    if there is not None and there.key != key:
        raise StudyError(
            f"study folder {variant}: holds another study ({there.describe()}); rename this study (--set name=...)"
        )
    if there is None:
        variant.mkdir(parents=True, exist_ok=True)
        there = write_stored(variant, study, origin)
    if stored.legacy:
        note = (
            f"study folder {base} predates study.json (its inputs are not recorded), so this study writes to "
            f"{variant} (its runs are reused)"
        )
    else:
        note = (
            f"study folder {base} holds other inputs (profile {stored.profile or '?'}); this study differs in "
            f"{_other(stored, study)}, so it writes to {variant}"
        )
    return FolderChoice(variant, there, note, legacy=base if stored.legacy else None)


def folders_of(workspace: Path, name: str) -> list[StoredStudy]:
    """Every study folder of this study name in the workspace: `<name>/` first, then its variants."""
    root = Path(workspace)
    found: list[StoredStudy] = []
    base = read_stored(root / name)
    if base is not None:
        found.append(base)
    if root.is_dir():
        for folder in sorted(root.glob(f"{name}-*")):
            stored = read_stored(folder) if folder.is_dir() else None
            if stored is not None and not stored.legacy and stored.study is not None and stored.study.name == name:
                found.append(stored)
    return found


def find_folder(workspace: Path, study: Study) -> StoredStudy | None:
    """The existing folder made from exactly this resolved study (nothing is created)."""
    key = study_key(study)
    return next((s for s in folders_of(workspace, study.name) if s.key == key), None)


def list_folders(stored: Sequence[StoredStudy]) -> str:
    """The folders as one clause: `runs/a (profile quick, key 1a2b3c4d); runs/a-... (...)`."""
    return "; ".join(s.describe() for s in stored) or "none"


def runs_dir(study_dir: Path) -> Path:
    """Where the run folders of a study folder's outputs live: `<workspace>/<name>/<kind>/...`
    for every folder of that name (run folders are content-addressed, so the variants of a study
    share them); the study folder itself for a legacy folder or one without study.json."""
    study_dir = Path(study_dir)
    try:
        name = json.loads((study_dir / STUDY_JSON).read_text(encoding="utf-8")).get("name")
    except (OSError, ValueError, AttributeError):
        return study_dir
    if not isinstance(name, str) or not name or name == study_dir.name:
        return study_dir
    shared = study_dir.parent / name
    return shared if shared.is_dir() else study_dir
