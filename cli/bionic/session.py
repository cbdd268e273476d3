"""What a workflow works with: the resolved study, where runs go, how they are executed.

Built by the CLI (`bionic.commands.common.SessionOptions.open_session`, which picks the executor
from the root options) or by a test with any Executor; the workflows below never reach up into the CLI.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from bionic.engine.executors import Executor
from bionic.engine.profile import EngineProfile
from bionic.engine.run import safe_folder
from bionic.engine.runner import Runner
from bionic.study import Study


@dataclass
class Session:
    """The study, the workspace, the engine profile, the injected executor, force and progress."""

    study: Study
    workspace: Path
    profile: EngineProfile
    executor: Executor
    force: bool = False
    progress: bool = True

    @property
    def study_dir(self) -> Path:
        """The study's own folder in the workspace (results, plots, reports)."""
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
