"""`bionic config show|init`: the resolved study, or a commented template to start from."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated

import typer

from bionic.commands.common import BionicCommand, BionicGroup, SessionOptions, console, emit, session_options
from bionic.errors import StudyError

ORDER = 90
config_app = typer.Typer(
    help="Show the resolved study or write a commented study template.", no_args_is_help=True, cls=BionicGroup
)


@config_app.command("show", cls=BionicCommand)
@session_options("study", "overrides", "profile", "json")
def show(options: SessionOptions) -> None:
    """Print the resolved study (defaults <- profile <- file <- --set)."""
    from bionic.study import study_to_yaml

    resolved = options.load_study()
    emit(
        options.json,
        resolved.model_dump(mode="json"),
        lambda: typer.echo(study_to_yaml(resolved, comments=False), nl=False),
        command="config show",
        study=resolved.name,
        headline={"name": resolved.name, "profile": resolved.profile},
        files={"study_file": str(options.study)} if options.study is not None else None,
    )


def name_from_file(path: Path) -> str:
    """The study name a new file gets: its file name without the suffix, as an identifier
    (letters, digits, '_' and '-'; `my study.yaml` -> `my-study`), so two files never share a folder."""
    name = re.sub(r"[^A-Za-z0-9_-]+", "-", path.stem).strip("-_")[:64]
    return name or "study"


@config_app.command("init", cls=BionicCommand)
@session_options("profile")
def init(
    options: SessionOptions,
    path: Annotated[Path, typer.Argument(help="file to write")] = Path("study.yaml"),
    force: Annotated[bool, typer.Option("--force", help="overwrite an existing file")] = False,
) -> None:
    """Write a commented study template with every field, its unit and its source; the study's
    name is the file's name, the fields a profile sets are left to the profile (commented)."""
    if path.is_dir():
        raise StudyError(f"{path}: is a folder; give the file to write, e.g. {path / 'study.yaml'}")
    from bionic.files import atomic_write_text
    from bionic.study import load_study, study_to_yaml

    if path.exists() and not force:
        raise StudyError(f"{path} exists; use --force to overwrite it")
    if not path.parent.is_dir():
        raise StudyError(f"{path}: folder {path.parent} does not exist (create it first)")
    study = load_study(None, profile=options.profile, overrides=[f"name={name_from_file(path)}"])
    try:
        atomic_write_text(path, study_to_yaml(study, comments=True, leave_to_profile=True))
    except OSError as exc:
        raise StudyError(f"{path}: cannot write ({exc.strerror})") from None
    console().print(f"wrote {path}")


def register(app: typer.Typer) -> None:
    app.add_typer(config_app, name="config")
