"""Terminal output for people and the one JSON envelope (issue 23): progress that fits 80 columns on
a terminal and is one plain line per milestone anywhere else; batch tables with units and no empty
column; `bionic study` ending with the calibrated stalk, both optima (value, unit, prediction
interval) and the report's absolute path; every command's `--json` with the same keys."""

from __future__ import annotations

import json
import re
from dataclasses import replace
from io import StringIO
from pathlib import Path

import pytest
import typer
from rich.console import Console
from wear_study import FORCE, WEAR, fake_run_design, make_results, study

from bionic.app import app, main
from bionic.commands.envelope import ENVELOPE_KEYS
from bionic.commands.text import optimum_lines, sig
from bionic.engine import executors
from bionic.engine.run import RunOutcome
from bionic.workflows import doe as doe_flow
from bionic.workflows.study_summary import FactorValue, OptimumSummary

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures"


def _sliding_folder(tmp_path: Path, name: str = "sliding-70a0fcd9d9fa") -> tuple[Path, list[str], int]:
    folder = tmp_path / name
    folder.mkdir()
    (folder / "deck.lmp").write_text((FIXTURES / "sliding_deck.lmp").read_text())
    lines = (FIXTURES / "liggghts_sliding_stdout.txt").read_text().splitlines()
    cut = next(i for i, line in enumerate(lines) if line.strip().startswith("309760")) + 1
    return folder, lines, cut


def _frame(tracker: executors.ProgressTracker) -> list[str]:
    """What the live display shows now, as an 80-column terminal draws it."""
    assert tracker._progress is not None
    console = Console(file=StringIO(), width=80, force_terminal=True, color_system=None, record=True)
    console.print(tracker._progress.make_tasks_table(tracker._progress.tasks))
    return [line.rstrip() for line in console.export_text().splitlines() if line.strip()]


def _batch(console: Console, folder: Path, lines: list[str], cut: int, every_s: float = 0.0) -> list[list[str]]:
    """One batch of 11 runs (2 cached) with one run in flight at 55 %, then done; the live
    display's frames on a terminal (none elsewhere)."""
    frames = []
    tracker = executors.ProgressTracker("confirm wear optimum", 11, console=console)
    tracker.plain_every_s = every_s  # 0: a long run's quarter lines without waiting 30 s
    tracker.start(cached=2)
    (folder / "stdout.txt").write_text("\n".join(lines[:cut]) + "\n")
    tracker.poll([folder])
    if tracker._progress is not None:
        frames.append(_frame(tracker))
    outcome = RunOutcome(folder, "h", "done", wall_time_s=4.25)
    tracker.advance(outcome)
    if tracker._progress is not None:
        frames.append(_frame(tracker))
    tracker.stop()
    tracker.summarize([outcome])
    return frames


def test_progress_on_an_80_column_terminal_is_readable(tmp_path: Path) -> None:
    """Nothing elided (the old bar collapsed to `... 0... ETA 0...` at 80 columns): the label, the
    runs n of N, the in-flight run's fraction and simulated time, elapsed and ETA all fit."""
    folder, lines, cut = _sliding_folder(tmp_path)
    console = Console(file=StringIO(), width=80, force_terminal=True, color_system=None)
    in_flight, finished = _batch(console, folder, lines, cut)
    for row in in_flight + finished:
        assert len(row) <= 80 and "…" not in row, row
        assert re.search(r"\d:\d\d:\d\d ETA (\d:\d\d:\d\d|-:--:--)$", row), row  # elapsed and ETA in full
    bar, run = in_flight
    assert bar.startswith("confirm wear optimum ") and "2/11" in bar and "2 cached" in bar
    assert run.startswith("  sliding-70a0fcd9d9fa ") and "55 %" in run and "24.1 ms sim." in run
    assert len(finished) == 1 and "3/11" in finished[0]  # the finished run's line is gone


def test_progress_to_a_file_is_one_line_per_milestone(tmp_path: Path) -> None:
    folder, lines, cut = _sliding_folder(tmp_path)
    sink = StringIO()
    assert _batch(Console(file=sink, width=80, force_terminal=False), folder, lines, cut) == []
    text = sink.getvalue()
    assert "━" not in text and "┃" not in text  # no bar, no table (the lines carry every run)
    assert text.splitlines() == [
        "confirm wear optimum: 11 runs, 2 cached, 9 to run",
        "confirm wear optimum: sliding-70a0fcd9d9fa started",
        "confirm wear optimum: sliding-70a0fcd9d9fa 50 % (step 309,760 of 563,200, 24.1 ms simulated)",
        "confirm wear optimum: sliding-70a0fcd9d9fa done in 4.2 s (3 of 11)",
        "confirm wear optimum: finished 3 of 11 runs (1 done, 0 failed, 2 cached) in 0 s",
    ]
    short = StringIO()  # a run shorter than 30 s: started and done only, no quarter lines
    (folder / "stdout.txt").unlink()
    _batch(Console(file=short, width=80, force_terminal=False), folder, lines, cut, every_s=30.0)
    said = short.getvalue().splitlines()
    assert len(said) == 4 and "% (step" not in short.getvalue()
    assert said[1].endswith("sliding-70a0fcd9d9fa started") and " done in 4.2 s (3 of 11)" in said[2]


def test_summary_table_has_a_message_column_only_for_a_failure(tmp_path: Path) -> None:
    def table(*outcomes: RunOutcome) -> str:
        console = Console(file=StringIO(), width=80, record=True)
        executors.print_summary(outcomes, "doe", console)
        return console.export_text()

    ok = table(RunOutcome(tmp_path / "sliding-a", "h", "done", wall_time_s=12.34))
    assert "wall [s]" in ok and "12.3" in ok and "message" not in ok
    failed = table(RunOutcome(tmp_path / "sliding-b", "h", "failed", message="engine exited 1 [see log]"))
    assert "message" in failed and "engine exited 1 [see log]" in failed  # brackets kept, not read as markup


def test_numbers_are_rounded_with_units() -> None:
    assert [sig(0.062766666), sig(12.0, 3, "mm"), sig(1818273880784.0054, 3, "N/m^3"), sig(None)] == [
        "0.0628",
        "12 mm",
        "1.82e12 N/m^3",
        "-",
    ]
    optimum = OptimumSummary(
        "force",
        FORCE,
        "N",
        (FactorValue("D", 3.0166, "mm"), FactorValue("S", 1.0, "mm")),
        0.0627661,
        (0.05123456, 0.0743219),
        True,
        0.06111,
        2,
        -87.65,
        Path("/x/optimum.json"),
    )
    assert optimum_lines(optimum, "force") == [
        "force optimum: D = 3.02 mm, S = 1 mm (on the edge of the design region)",
        f"  {FORCE} = 0.0628 N (95 % PI 0.0512 to 0.0743 N)",
        "  -87.7 % vs the smooth plate; 2 confirmation runs: mean 0.0611 N",
    ]
    # confirmation runs inside their interval say nothing more; outside it, one line says so
    inside = replace(optimum, confirmed_inside_interval=True, confirmation_interval=(0.055, 0.070))
    assert optimum_lines(inside, "force") == optimum_lines(optimum, "force")
    outside = replace(
        optimum, confirmed_mean=0.0522, confirmed_inside_interval=False, confirmation_interval=(0.0577, 0.0666)
    )
    assert (
        optimum_lines(outside, "force")[-1] == "  not confirmed: their mean is outside its 95 % PI 0.0577 to 0.0666 N"
    )
    assert outside.headline()["force_confirmed_inside_interval"] is False


@pytest.fixture
def optimised(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A workspace whose quick study has results.csv; confirmation runs answered without the engine."""
    workspace = tmp_path / "ws"
    make_results(study(), workspace / "paper-default")
    monkeypatch.setattr(doe_flow, "run_design", fake_run_design)
    return workspace


@pytest.mark.slow
def test_study_ends_with_both_optima_and_the_report_path(
    optimised: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Both optimisation steps for real (fake confirmation runs), then the terminal output at 80
    columns and the --json headline and files (absolute) of the same study, all steps up to date."""
    args = ["study", "--profile", "quick", "--workspace", str(optimised), "--only", "optimize", "--only"]
    args += ["optimize_wear", "--confirm", "2"]
    monkeypatch.setenv("COLUMNS", "80")
    assert main(args) == 0
    out, _ = capsys.readouterr()
    assert "{" not in out and "}" not in out  # no Python dict reprs
    assert "study optimize: running" in out and re.search(r"study optimize: done in [\d.]+ s", out)
    assert not re.search(r"\d\.\d{6,}", out)  # no 16-digit floats
    tail = out.splitlines()
    too_long = [line for line in tail if len(line) > 80 and str(optimised) not in line]  # a path may be longer
    assert not too_long, too_long
    force = tail.index(next(line for line in tail if line.startswith("force optimum: ")))
    wear = tail.index(next(line for line in tail if line.startswith("wear optimum: ")))
    assert re.fullmatch(r"force optimum: D = [\d.]+ mm, S = [\d.]+ mm( \(on the edge.*\))?", tail[force])
    assert re.fullmatch(rf"  {FORCE} = [\d.]+ N \(95 % PI [\d.]+ to [\d.]+ N\)", tail[force + 1])
    assert re.fullmatch(rf"  {WEAR} = [\d.]+ mg \(95 % PI [\d.]+ to [\d.]+ mg\)", tail[wear + 1])
    assert "2 confirmation runs: mean" in tail[force + 2] and "2 confirmation runs: mean" in tail[wear + 2]
    assert " % vs the smooth plate" in tail[force + 2]
    study_dir = (optimised / "paper-default").resolve()
    assert tail[-1] == f"study folder: {study_dir}" and tail[-2].startswith("report: not built yet")
    assert main([*args, "--json"]) == 0
    payload = json.loads(capsys.readouterr()[0])
    assert list(payload) == sorted(ENVELOPE_KEYS)  # printed with sorted keys
    head = payload["headline"]
    optimum = json.loads((study_dir / "optimum.json").read_text())
    assert head["force_response"] == FORCE and head["force_unit"] == "N" and head["wear_unit"] == "mg"
    assert head["force_optimum_D_mm"] == optimum["x"]["D"] and head["force_interval"] == optimum["interval"]
    assert head["wear_response"] == WEAR and head["wear_confirmed_mean"] is not None
    assert payload["details"]["steps"]["optimize"]["status"] == "skipped"  # up to date: same numbers
    files = payload["files"]
    assert files["force_optimum_json"] == str(study_dir / "optimum.json")
    assert files["optimize_wear.confirmation_csv"] == str(study_dir / "responses" / WEAR / "confirmation.csv")
    assert all(Path(p).is_absolute() and Path(p).is_file() for p in files.values()), files
    stamp = json.loads((study_dir / "steps" / "optimize_wear.json").read_text())
    assert stamp["files"]["confirmation_csv"] == f"responses/{WEAR}/confirmation.csv"  # on disk: relative


def _every_command() -> list[list[str]]:
    """Every command the app registers (`config show`, `config init` for the group)."""
    root = typer.main.get_command(app)
    found = []
    for name, command in getattr(root, "commands", {}).items():
        if hasattr(command, "commands"):  # a group (typer's click may be its own copy: no isinstance)
            found += [[name, sub] for sub in command.commands]
        else:
            found.append([name])
    return found


def test_every_command_prints_the_same_envelope_keys(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Each command's --json, once on success where that needs no engine (runs, doctor, config
    show, reconcile --list-effects, doe --dry-run) and once as an error (a bad --set, or a usage
    error for a command without --set): always the envelope's keys, plus `error` when not ok."""
    monkeypatch.chdir(tmp_path)
    ws = ["--workspace", str(tmp_path / "ws")]
    (tmp_path / "ws").mkdir()
    commands = _every_command()
    names = {" ".join(c) for c in commands}
    assert {"study", "runs", "simulate", "report", "hertz", "config show"} <= names
    calls = [
        ["runs", *ws],
        ["doctor"],
        ["config", "show", "--profile", "quick"],
        ["reconcile", "--list-effects"],
        ["doe", "--dry-run", "--profile", "quick", *ws],
    ]
    calls += [[*c, "--set", "sliding.load_N=-3", *ws] for c in commands]
    for call in calls:
        main([*call, "--json"])
        out, _ = capsys.readouterr()
        payload = json.loads(out)
        keys = set(payload) - {"error"}
        assert keys == set(ENVELOPE_KEYS), (call, sorted(payload))
        assert ("error" in payload) == (payload["ok"] is False), call
        assert all(Path(p).is_absolute() for p in payload["files"].values()), (call, payload["files"])
    assert json.loads(_run(capsys, "runs", *ws))["study"] is None  # an empty workspace names no study


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    main([*args, "--json"])
    return capsys.readouterr()[0]


def test_runs_names_its_study_and_help_lists_the_registry(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """`runs --json` names the study its runs belong to and gives their folders absolute (from a
    relative --workspace); `runs -h` lists every kind of the registry (more than the old three)."""
    from bionic.kinds import registry

    run = tmp_path / "ws" / "paper-default" / "sliding" / "sliding-abc"
    run.mkdir(parents=True)
    (run / "params.json").write_text(json.dumps({"kind": "sliding", "hash": "abc", "params": {"seed": 3}}))
    monkeypatch.chdir(tmp_path)
    payload = json.loads(_run(capsys, "runs", "--workspace", "ws"))
    assert payload["study"] == "paper-default" and payload["headline"]["count"] == 1
    assert payload["details"]["rows"][0]["folder"] == str(run.resolve())
    assert main(["runs", "--workspace", "ws"]) == 0
    table = capsys.readouterr()[0]
    assert "paper-default" in table and "sliding-abc" in table and "D [mm]" not in table  # no empty column
    assert main(["runs", "-h"]) == 0
    out = " ".join(capsys.readouterr()[0].split())
    assert len(registry.names()) > 3 and all(kind in out for kind in registry.names())
