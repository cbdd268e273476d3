"""`bionic report`: gather a study folder into `<study_dir>/report/`: a self-contained HTML page,
every figure as PNG, every table as CSV, the plate wear as VTK for ParaView.

Built only from files the other commands wrote (each section in `bionic.report.sections` names
the ones it reads, from `bionic.study_files`); a part whose files are missing says "not run yet" and the command that
makes it. Nothing is simulated here. The whole report is assembled in a hidden staging folder
and then swapped in place of the old `report/` (two renames), so a killed `bionic report` leaves
the previous report or none, never half of one; every file inside is written atomically too.

Definitions (docs/report.md): the runs shown are chosen by `bionic.report.sources.choose_runs`;
Fig. 9 shows the steady window (after the transient) of each run's timeseries.csv, time from
the start of that window, the stalk's normal displacement as the tracked sphere's height minus
its linear trend (the quantity `vibration_amplitude_m` is computed from); wear "over the test
duration" is the simulated Archard rate times `wear.test_duration_h`, as `mass_loss_mg` is.
"""

from __future__ import annotations

import os
import shutil
import uuid
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from bionic.engine.run import safe_folder
from bionic.errors import BionicError, DataError
from bionic.files import atomic_write_bytes, json_plain
from bionic.report import tables as tb
from bionic.report.context import Context, Facts, Finding, SectionSpec, load_inputs
from bionic.report.front import build_front
from bionic.report.html import Section, write_html
from bionic.report.output import FigureOptions
from bionic.report.sections import SECTIONS
from bionic.study import Study, load_study
from bionic.study.folder import (
    StudyOrigin,
    differences,
    find_folder,
    folders_of,
    list_folders,
    read_stored,
    study_key,
)
from bionic.study.model import PROFILE_PURPOSE
from bionic.study_files import REPORT_DIR, REPORT_HTML, STUDY_JSON

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session

__all__ = ["REPORT_DIR", "REPORT_HTML", "ReportFolder", "ReportResult", "build_report", "report_folder", "run_report"]


@dataclass
class ReportResult:
    """What `bionic report` wrote and found."""

    html: Path
    report_dir: Path
    sections: list[Section]
    files: dict[str, Path]
    headline: dict[str, Any] = field(default_factory=dict)
    out: Path | None = None
    #: the profile of the study reported (the folder's, from its study.json)
    profile: str = ""
    #: what a reader must know: the profile's caveat, which folder was reported and why
    warnings: list[str] = field(default_factory=list)

    def payload(self) -> dict[str, Any]:
        files = {name: str(path) for name, path in self.files.items()}
        files["html"] = str(self.html)
        if self.out is not None:
            files["out"] = str(self.out)
        return json_plain(
            {
                "html": str(self.html),
                "report_dir": str(self.report_dir),
                "sections": {s.key: s.status for s in self.sections},
                "not_run_yet": {s.key: s.todo for s in self.sections if s.todo},
                "problems": {s.key: s.problems for s in self.sections if s.problems},
                "headline": self.headline,
                "profile": self.profile,
                "warnings": self.warnings,
                "files": files,
            }
        )


def _build_section(spec: SectionSpec, ctx: Context) -> tuple[Section, Facts]:
    """One section; a section that fails becomes a problem and leaves none of its files. The read
    problems of the shared inputs it uses are its problems too."""
    written = len(ctx.files)
    try:
        section, facts = spec.build(ctx)
    except (BionicError, OSError, KeyError, ValueError, TypeError) as exc:
        for name in ctx.files[written:]:
            (ctx.staging / name).unlink(missing_ok=True)
        del ctx.files[written:]
        section, facts = (
            Section(spec.key, spec.title, "", status="problem", problems=[f"{exc.__class__.__name__}: {exc}"]),
            Facts(),
        )
    problems = ctx.inputs.problems_of(spec.uses)
    if problems:
        section.problems += problems
        section.status = "problem"
    return section, facts


def _stale_staging(study_dir: Path) -> None:
    """Remove staging folders of report builds that are no longer running."""
    for folder in study_dir.glob(".report-*"):
        try:
            pid = int(folder.name.split("-")[2])
        except (IndexError, ValueError):
            continue
        alive = True
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            alive = False
        except PermissionError:
            alive = True
        if not alive or pid == os.getpid():
            shutil.rmtree(folder, ignore_errors=True)


def build_report(
    study: Study,
    study_dir: Path,
    *,
    out: Path | None = None,
    command_args: str = "",
    options: FigureOptions | None = None,
    study_file: str | None = None,
    sections: Sequence[SectionSpec] = SECTIONS,
    warnings: Sequence[str] = (),
) -> ReportResult:
    """Write `<study_dir>/report/` (HTML + PNG + CSV + VTK) from the files in the study folder;
    `out` also gets a copy of the HTML. `command_args` is appended to the commands a missing part
    names (e.g. the study file and --workspace). `sections`: the page's sections in order."""
    study_dir = Path(study_dir)
    if not study_dir.is_dir():
        raise DataError(
            f"study folder {study_dir}: does not exist (run a bionic command for study "
            f"{study.name!r} first, or pass the --workspace it used)"
        )
    _stale_staging(study_dir)
    tag = f"{os.getpid()}-{uuid.uuid4().hex[:8]}"
    staging = study_dir / f".report-new-{tag}"
    staging.mkdir()
    try:
        inputs = load_inputs(study, study_dir)
        ctx = Context(study, study_dir, staging, options or FigureOptions(), inputs, command_args)
        built = [(spec, *_build_section(spec, ctx)) for spec in sections]
        ordered = [section for _, section, _ in built]
        findings: list[Finding] = [f for spec, _, facts in built for f in (*spec.front(inputs), *facts.findings)]
        headline: dict[str, Any] = {k: v for _, _, facts in built for k, v in facts.headline.items()}
        choice = inputs.choice
        front = build_front(
            study,
            study_file=study_file,
            findings=findings,
            engine=tb.engine_version([r.folder for r in (choice.smooth, choice.bumped) if r]),
        )
        write_html(
            staging,
            ordered,
            staging / REPORT_HTML,
            title=f"bionic report — {study.name}",
            source=str(study_dir),
            front=front,
        )
        final = study_dir / REPORT_DIR
        old = study_dir / f".report-old-{tag}"
        if final.exists():
            os.replace(final, old)
        os.replace(staging, final)
        shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    files = {name: final / name for name in dict.fromkeys(ctx.files)}
    caveat = PROFILE_PURPOSE.get(study.profile, "") if study.profile == "quick" else ""
    notes = [f"{study.profile} profile: {caveat}"] if caveat else []
    headline = {"profile": study.profile, **headline}
    result = ReportResult(
        final / REPORT_HTML, final, ordered, files, headline, profile=study.profile, warnings=[*notes, *warnings]
    )
    if out is not None:
        result.out = atomic_write_bytes(Path(out), (final / REPORT_HTML).read_bytes())
    return result


def run_report(
    session: Session, out: Path | None = None, command_args: str = "", options: FigureOptions | None = None
) -> ReportResult:
    """`bionic report` for a session (also the last step of `bionic study`)."""
    return build_report(session.study, session.study_dir, out=out, command_args=command_args, options=options)


@dataclass(frozen=True)
class ReportFolder:
    """The study folder `bionic report` reads, the study it was made from (its study.json's,
    not the command line's defaults), the inputs that reproduce it, and why this folder."""

    study_dir: Path
    study: Study
    origin: StudyOrigin
    notes: tuple[str, ...] = ()


def report_folder(workspace: Path, resolved: Study, origin: StudyOrigin) -> ReportFolder:
    """Which folder a `bionic report` call reports, and with which settings.

    The folder made from exactly the command's resolved study, if there is one. Otherwise, when
    the command chose no profile and no `--set`, the folder of that name with a study.json
    (`<name>/`, else the newest `<name>-<key8>/`) with the study stored in it, so a plain `bionic
    report` after `bionic study --profile quick` reports the quick study as quick. A folder from
    before study.json is reported at the profile its records name (no `--set`: its settings are
    not recorded, so none can be claimed; a `--profile` must agree). Otherwise a one-line error
    listing the folders of that name."""
    exact = find_folder(workspace, resolved)
    if exact is not None:
        return ReportFolder(exact.folder, exact.study or resolved, exact.origin)
    base = safe_folder(workspace, resolved.name)
    stored = read_stored(base)
    found = folders_of(workspace, resolved.name)
    described = [(s, s.study) for s in found if not s.legacy and s.study is not None]
    explicit = origin.profile is not None or bool(origin.overrides)
    if not explicit and described:
        chosen, study = next(((s, st) for s, st in described if s.folder == base), None) or max(
            described, key=lambda pair: (pair[0].folder / STUDY_JSON).stat().st_mtime
        )
        return ReportFolder(
            chosen.folder,
            study,
            chosen.origin,
            (
                f"reported {chosen.folder} with the settings stored in its {STUDY_JSON} (profile {chosen.profile}), "
                f"not this command's (they differ in {differences(study, resolved)})",
            ),
        )
    if (
        stored is not None
        and stored.legacy
        and not origin.overrides
        and (origin.profile is None or stored.profile in (None, origin.profile))
    ):
        profile = stored.profile or resolved.profile
        study = resolved if profile == resolved.profile else load_study(origin.file, profile=profile)
        return ReportFolder(
            base,
            study,
            StudyOrigin(origin.file, profile, origin.overrides),
            (
                f"study folder {base} predates study.json: reported at the profile its records name ({profile}) "
                "with this command's other settings (the folder does not record them)",
            ),
        )
    if stored is not None and stored.study is None and stored.problem and not explicit:
        return ReportFolder(base, resolved, origin, (f"{stored.problem}; reported with this command's study",))
    if not found:  # nothing made yet (or only runs): the report of this study says "not run yet"
        return ReportFolder(base, resolved, origin)
    raise DataError(
        f"no study folder was made from these inputs (profile {resolved.profile}, key {study_key(resolved)[:8]}); "
        f"folders of study {resolved.name}: {list_folders(found)}; report one "
        "with the inputs its study.json records, or make this one first (e.g. `bionic study` with these inputs)"
    )
