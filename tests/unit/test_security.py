"""A study file is untrusted: nothing but numbers and identifiers reaches a deck, and run folders
stay inside the workspace whatever a name says."""

from __future__ import annotations

from pathlib import Path

import pytest

from bionic.decks import check_context, check_deck
from bionic.engine.run import RunSpec, safe_folder
from bionic.errors import SecurityError, StudyError
from bionic.kinds.probe import probe_spec
from bionic.study import load_study


@pytest.mark.parametrize(
    "evil",
    ["x\nshell touch /tmp/pwned", "a b", "$(shell)", "../../etc/passwd", "/etc/passwd", "${x}", "a;b", ""],
)
def test_free_strings_never_reach_a_template(evil: str) -> None:
    with pytest.raises(SecurityError, match="only identifiers may reach a deck"):
        check_context({"wall_model": evil})


def test_non_finite_and_foreign_types_are_refused() -> None:
    with pytest.raises(SecurityError, match="not a finite number"):
        check_context({"x": float("inf")})
    with pytest.raises(SecurityError, match="may not reach a deck"):
        check_context({"x": object()})
    with pytest.raises(SecurityError, match="deck key"):
        check_context({"bad key": 1})


def test_render_refuses_an_evil_value_before_writing_anything() -> None:
    spec = probe_spec(wall_model="hertz\nshell touch pwned")
    with pytest.raises(SecurityError):
        spec.render()


@pytest.mark.parametrize(
    "line",
    ["shell touch x", "  SHELL rm -rf /", "python source x.py", "include other.lmp", "jump SELF loop", "label loop"],
)
def test_a_rendered_deck_may_not_run_code(line: str) -> None:
    with pytest.raises(SecurityError, match="is not allowed"):
        check_deck(f"units si\n{line}\nrun 1\n")


def test_comments_mentioning_shell_are_fine() -> None:
    check_deck("# the engine has a shell command; we never use it\nunits si\n")


def test_study_values_that_would_reach_a_deck_are_validated() -> None:
    with pytest.raises(StudyError, match="must match"):
        load_study(overrides=["name=x;shell"])
    with pytest.raises(StudyError, match="design.response"):
        load_study(overrides=["design.response=a b"])


@pytest.mark.parametrize("part", ["..", "../x", "a/b", "/abs", ".", "x/../../y", ""])
def test_run_folders_stay_inside_the_workspace(tmp_path: Path, part: str) -> None:
    with pytest.raises(SecurityError):
        safe_folder(tmp_path, "study", part)


def test_a_symlink_inside_the_workspace_cannot_lead_a_run_folder_out(tmp_path: Path) -> None:
    """A study folder that is a symlink to somewhere else is refused (the path is resolved)."""
    workspace, outside = tmp_path / "runs", tmp_path / "elsewhere"
    workspace.mkdir()
    outside.mkdir()
    (workspace / "study").symlink_to(outside, target_is_directory=True)
    with pytest.raises(SecurityError, match="outside the workspace"):
        safe_folder(workspace, "study", "sliding")
    assert safe_folder(workspace, "other", "sliding") == workspace.resolve() / "other" / "sliding"


def test_run_file_names_are_plain(tmp_path: Path) -> None:
    with pytest.raises(SecurityError, match="plain file name"):
        RunSpec(kind="probe", template="probe.lmp.j2", params={}, inputs={"../escape.stl": "x"})
    with pytest.raises(SecurityError, match="plain file name"):
        RunSpec(kind="probe", template="probe.lmp.j2", params={}, outputs=("done.json",))
    with pytest.raises(SecurityError, match="run kind"):
        RunSpec(kind="../probe", template="probe.lmp.j2", params={})


def test_the_engine_binary_is_not_a_study_field() -> None:
    with pytest.raises(StudyError, match="unknown field 'engine.binary'"):
        load_study(overrides=["engine.binary=/tmp/evil"])
