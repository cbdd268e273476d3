"""What a workflow works with: the resolved study, where runs go, how they are executed.

Built by the CLI (`bionic.commands.common.SessionOptions.open_session`, which picks the executor
from the root options) or by a test with any Executor; the workflows below never reach up into the CLI.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from bionic.calibration import adopt_legacy_calibration
from bionic.engine.executors import Executor
from bionic.engine.profile import EngineProfile
from bionic.engine.run import safe_folder
from bionic.engine.runner import Runner
from bionic.study import Study
from bionic.study.folder import FolderChoice, StudyOrigin, choose_folder, find_folder


@dataclass
class Session:
    """The study, the workspace, the engine profile, the injected executor, force and progress."""

    study: Study
    workspace: Path
    profile: EngineProfile
    executor: Executor
    force: bool = False
    progress: bool = True
    #: the command-line inputs the study was resolved from (recorded in the folder's study.json)
    origin: StudyOrigin = StudyOrigin()
    #: where the one line goes that says the study writes to its own `<name>-<key8>/` folder (and
    #: the one line saying whether a legacy folder's calibration was adopted)
    notify: Callable[[str], None] | None = None

    @cached_property
    def folder(self) -> FolderChoice:
        """The study folder of this resolved study (`bionic.study.folder`), chosen and claimed
        once per session; its note, if any, is passed to `notify`."""
        choice = choose_folder(self.workspace, self.study, self.origin)
        lines = [choice.note] if choice.note else []
        if choice.legacy is not None:  # its calibration carries over if made from these inputs
            adopted = adopt_legacy_calibration(choice.legacy, choice.folder, self.study)
            lines += [adopted] if adopted else []
        if self.notify is not None:
            for line in lines:
                self.notify(line)
        return choice

    @property
    def study_dir(self) -> Path:
        """The study's own folder in the workspace (results, plots, reports):
        `<name>/`, or `<name>-<key8>/` when `<name>/` holds another resolved study. Run folders
        stay under `<workspace>/<name>/<kind>/` for both (content-addressed, so shared)."""
        return self.folder.folder

    @property
    def runs_study_dir(self) -> Path:
        """The folder a run-level command (`bionic simulate`, `bionic bend`) reads the calibration
        from and puts its CAD files in, without claiming a study folder (it writes no study-level
        output; its run folder records the stiffness it used): this study's own folder if one was
        made, else `<name>/`."""
        found = find_folder(self.workspace, self.study)
        if found is not None:
            return found.folder
        folder = safe_folder(self.workspace, self.study.name)
        folder.mkdir(parents=True, exist_ok=True)
        return folder

    @cached_property
    def runner(self) -> Runner:
        """The session's run loop (one per session: --force reruns a folder once per command)."""
        return self.new_runner()

    def new_runner(self) -> Runner:
        """A fresh run loop over the same workspace, profile and executor."""
        return Runner(
            Path(self.workspace), self.study.name, self.profile, self.executor, force=self.force, progress=self.progress
        )
