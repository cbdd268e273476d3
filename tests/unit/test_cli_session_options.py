"""The session options are declared once (`bionic.commands.common`) and reach every command as
one `SessionOptions`; the CLI uses typer's public API only (no `typer._click`, no patching)."""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Annotated

import pytest
import typer

import bionic
from bionic.app import main
from bionic.commands.common import (
    RUN_OPTIONS,
    STUDY_OPTIONS,
    SessionOptions,
    add_command,
    session_options,
)

PACKAGE_DIR = Path(bionic.__file__).resolve().parent
#: how `-h` shows each session option
SHOWN = {
    "study": "STUDY.yaml",
    "overrides": "--set KEY=VALUE",
    "profile": "--profile [quick|standard|paper]",
    "workspace": "--workspace DIR",
    "workers": "--workers N",
    "force": "--force",
    "liggghts": "--liggghts PATH",
    "json": "--json",
}


def _help(capsys: pytest.CaptureFixture[str], *command: str) -> str:
    assert main([*command, "-h"]) == 0
    return capsys.readouterr().out


@pytest.mark.parametrize(
    "command, names",
    [
        *[
            ((name,), RUN_OPTIONS)
            for name in ("bend", "calibrate", "simulate", "doe", "optimize", "reconcile", "study")
        ],
        (("hertz",), STUDY_OPTIONS),
        (("report",), STUDY_OPTIONS),
        (("runs",), ("workspace", "json")),
        (("doctor",), ("liggghts", "json")),
        (("config", "show"), ("study", "overrides", "profile", "json")),
        (("config", "init"), ("profile",)),
    ],
)
def test_help_lists_each_commands_session_options(
    command: tuple[str, ...], names: tuple[str, ...], capsys: pytest.CaptureFixture[str]
) -> None:
    out = _help(capsys, *command)
    for name in names:
        assert SHOWN[name] in out, (command, name, out)
    own = {"force"} if command == ("config", "init") else set()  # config init's own --force: overwrite the file
    for name in set(SHOWN) - set(names) - own:
        assert SHOWN[name] not in out, (command, name, out)


def _probe_app() -> tuple[typer.Typer, list[tuple[SessionOptions, int]]]:
    seen: list[tuple[SessionOptions, int]] = []
    app = typer.Typer(add_completion=False, rich_markup_mode=None)

    @session_options(*RUN_OPTIONS)
    def probe(options: SessionOptions, seed: Annotated[int, typer.Option("--seed")] = 0) -> None:
        """A probe command."""
        seen.append((options, seed))

    add_command(app, "probe", probe)

    @app.callback()
    def root() -> None:
        """Root (so `probe` is a subcommand)."""

    return app, seen


def test_the_command_gets_its_options_as_one_session_options() -> None:
    app, seen = _probe_app()
    command = typer.main.get_command(app)
    command.main(
        [
            "probe",
            "s.yaml",
            "--set",
            "a.b=1",
            "--set",
            "c=2",
            "--profile",
            "quick",
            "--workspace",
            "ws",
            "--workers",
            "3",
            "--force",
            "--liggghts",
            "/bin/lig",
            "--json",
            "--seed",
            "7",
        ],
        prog_name="bionic",
        standalone_mode=False,
    )
    command.main(["probe"], prog_name="bionic", standalone_mode=False)
    assert seen == [
        (
            SessionOptions(
                study=Path("s.yaml"),
                overrides=("a.b=1", "c=2"),
                profile="quick",
                workspace=Path("ws"),
                workers=3,
                force=True,
                liggghts="/bin/lig",
                json=True,
            ),
            7,
        ),
        (SessionOptions(), 0),
    ]


def test_a_command_cannot_redeclare_a_session_option() -> None:
    def clashing(options: SessionOptions, force: bool = False) -> None:
        """Declares --force itself."""

    with pytest.raises(TypeError, match="force"):
        session_options(*RUN_OPTIONS)(clashing)
    session_options("profile")(clashing)  # config init's own --force: fine when --force is not requested
    with pytest.raises(TypeError, match="unknown"):
        session_options("study", "colour")  # type: ignore[arg-type]


def test_bare_groups_print_their_help_and_options_alone_are_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("Usage: bionic [OPTIONS] COMMAND") and "doctor" in out and err == ""
    assert main(["config"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("Usage: bionic config") and "init" in out and err == ""
    assert main(["--executor", "dask"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == "error: Missing command. (see bionic -h)\n"


def _typer_bindings(tree: ast.Module) -> set[str]:
    """Local names bound to typer or anything imported from it."""
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {(a.asname or a.name).split(".")[0] for a in node.names if a.name.split(".")[0] == "typer"}
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "typer":
            names |= {a.asname or a.name for a in node.names}
    return names


def _private_typer_use(path: Path) -> list[str]:
    """Imports of private typer modules or names, and assignments to attributes of typer objects."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    bound = _typer_bindings(tree)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            modules = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            typer_modules = [m for m in modules if m.split(".")[0] == "typer"]
            found += [
                f"{path.name}:{node.lineno} imports {m}"
                for m in typer_modules
                if any(part.startswith("_") for part in m.split("."))
            ]
            if isinstance(node, ast.ImportFrom) and typer_modules:
                found += [f"{path.name}:{node.lineno} imports {a.name}" for a in node.names if a.name.startswith("_")]
        if isinstance(node, (ast.Assign, ast.AugAssign, ast.AnnAssign)):
            for target in node.targets if isinstance(node, ast.Assign) else [node.target]:
                root = target
                while isinstance(root, ast.Attribute):
                    root = root.value
                if isinstance(target, ast.Attribute) and isinstance(root, ast.Name) and root.id in bound:
                    found.append(f"{path.name}:{node.lineno} assigns {ast.unparse(target)}")
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "setattr" and node.args:
            first = node.args[0]
            if isinstance(first, ast.Name) and first.id in bound:
                found.append(f"{path.name}:{node.lineno} setattr on {first.id}")
    return found


def test_the_checker_sees_private_imports_and_patches(tmp_path: Path) -> None:
    sample = tmp_path / "sample.py"
    sample.write_text(
        "import typer\nfrom typer._click.exceptions import ClickException\n"
        "from typer.core import _TyperParameter\n_TyperParameter.display_type = len\n"
        "typer.echo = print\nfrom typer.core import TyperCommand\n"
    )
    assert len(_private_typer_use(sample)) == 4


def test_the_cli_uses_no_private_typer_api_and_patches_nothing() -> None:
    offenders = [hit for path in sorted(PACKAGE_DIR.rglob("*.py")) for hit in _private_typer_use(path)]
    assert offenders == []
