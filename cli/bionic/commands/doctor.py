"""`bionic doctor`: is the engine installed, which version, can it run, what is missing."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Annotated

import typer

from bionic.commands.common import SessionOptions, add_command, console, emit, session_options
from bionic.engine.profile import INSTALL_HINT, EngineProfile
from bionic.errors import BionicError, EngineError

ORDER = 1
#: Styles the bionic decks rely on, by `liggghts -h` category.
REQUIRED_STYLES = {
    "Atom styles": {"granular", "hybrid", "molecular"},
    "Fix styles": {"wall/gran", "mesh/surface", "addforce", "move", "ave/time", "print"},
    "Compute styles": {"wall/gran/local", "pair/gran/local", "reduce"},
}


@session_options("liggghts", "json")
def doctor(
    options: SessionOptions,
    run: Annotated[bool, typer.Option("--run", help="also run a tiny real deck")] = False,
) -> None:
    """Check the LIGGGHTS binary, its version and styles, mpirun and stdbuf."""
    profile = EngineProfile.from_environment(binary=options.liggghts)
    report: dict[str, object] = {"ok": True, "problems": []}
    problems: list[str] = report["problems"]  # type: ignore[assignment]
    try:
        report["liggghts"] = profile.resolve_binary()
        report["version"] = profile.version()
        styles = profile.styles()
        missing = sorted(
            f"{cat.split()[0].lower()} {name}"
            for cat, names in REQUIRED_STYLES.items()
            for name in names - styles.get(cat, set())
        )
        if missing:
            problems.append("missing styles: " + ", ".join(missing))
    except BionicError as exc:
        report["liggghts"] = None
        problems.append(str(exc))
    report["mpirun"] = shutil.which(profile.mpirun)
    if report["mpirun"] is None:
        problems.append(
            "mpirun not found (only needed for engine.np > 1): apt-get install -y --no-install-recommends openmpi-bin"
        )
    report["stdbuf"] = shutil.which("stdbuf")
    if report["stdbuf"] is None:
        problems.append("stdbuf not found: error lines may be lost; apt-get install coreutils")
    if run and report.get("liggghts"):
        report["probe"] = _probe_run(profile, problems)
    report["ok"] = not problems or all(p.startswith("mpirun") for p in problems)

    def human() -> None:
        console().print(f"liggghts : {report.get('liggghts') or 'NOT FOUND'}  {report.get('version', '')}")
        console().print(f"mpirun   : {report['mpirun'] or 'not found'}")
        console().print(f"stdbuf   : {report['stdbuf'] or 'not found'}")
        if "probe" in report:
            console().print(f"probe run: {report['probe']}")
        for problem in problems:
            console().print(f"[red]problem[/red]: {problem}")
        if not report.get("liggghts"):
            console().print(f"fix: {INSTALL_HINT}")
        console().print("[green]ready[/green]" if report["ok"] else "[red]not ready[/red]")

    tools = {name: report.get(name) for name in ("liggghts", "mpirun", "stdbuf") if report.get(name)}
    emit(
        options.json,
        report,
        human,
        command="doctor",
        headline={"ready": report["ok"], "version": report.get("version")},
        files=tools,
        warnings=[p for p in problems if p.startswith(("mpirun", "stdbuf"))],
        error=None if report["ok"] else {"message": problems[0] if problems else "not ready", "exit_code": 1},
    )
    if not report["ok"]:
        raise typer.Exit(1)


def _probe_run(profile: EngineProfile, problems: list[str]) -> str:
    from bionic.engine.executors import LocalExecutor
    from bionic.engine.runner import Runner
    from bionic.kinds.probe import KIND as PROBE

    with tempfile.TemporaryDirectory(prefix="bionic-doctor-") as tmp:
        runner = Runner(Path(tmp), "doctor", profile, LocalExecutor(profile, workers=1, timeout_s=120, progress=False))
        try:
            _, metrics = runner.run_one(PROBE, None, 0, label="probe")
        except EngineError as exc:
            problems.append(f"probe run failed: {exc}")
            return "failed"
        wall = runner.last.outcomes[0].wall_time_s
        return f"ok in {wall:.2f} s (wall force {metrics['wall_force_N']:.3e} N, weight {metrics['weight_N']:.3e} N)"


def register(app: typer.Typer) -> None:
    add_command(app, "doctor", doctor)
