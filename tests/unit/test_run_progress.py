"""Progress inside a run: the deck's plan and the latest step of the engine's screen output,
on a real sliding deck and its real output (cut at every line, as a growing file is read)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from bionic.engine.progress import RunProgress, latest_step, plan_of_deck

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures"


def test_plan_sums_the_runs_and_reads_the_timestep() -> None:
    plan = plan_of_deck((FIXTURES / "sliding_deck.lmp").read_text())
    assert plan.total_steps == 51200 + 2 * 256000  # settle + two strokes
    assert plan.timestep_s == pytest.approx(7.794499932041561e-08, rel=1e-15)
    other = plan_of_deck("# run 5\nrun 10 # comment\nrun\t20\nrunning 3\n")  # comments and look-alikes ignored
    assert other.total_steps == 30 and other.timestep_s != other.timestep_s  # no timestep: nan


def test_latest_step_as_the_output_grows() -> None:
    lines = (FIXTURES / "liggghts_sliding_stdout.txt").read_text().splitlines()
    seen = []
    for n in range(len(lines) + 1):
        seen.append(latest_step("\n".join(lines[:n])))
    assert seen[0] is None and seen[-1] == 563200
    steps = [s for s in seen if s is not None]
    assert steps == sorted(steps)  # never goes back while the file grows
    # after the settle run's last row, before the first stroke printed a row: still 51200
    header_of_stroke_1 = next(i for i, line in enumerate(lines) if line.strip().startswith("Step") and i > 30)
    assert seen[header_of_stroke_1 + 1] == 51200
    assert latest_step("Loop time of 1.3 on 1 procs for 51200 steps\n") is None


def test_run_progress_reads_a_growing_file(tmp_path: Path) -> None:
    (tmp_path / "deck.lmp").write_text((FIXTURES / "sliding_deck.lmp").read_text())
    text = (FIXTURES / "liggghts_sliding_stdout.txt").read_text().splitlines()
    progress = RunProgress(tmp_path, started=time.monotonic() - 10.0)
    assert progress.poll() is None  # no output yet
    cut = next(i for i, line in enumerate(text) if line.strip().startswith("309760")) + 1
    (tmp_path / "stdout.txt").write_text("\n".join(text[:cut]) + "\n")
    snap = progress.poll()
    assert snap is not None and snap.step == 309760 and snap.total_steps == 563200
    assert snap.fraction == pytest.approx(309760 / 563200)
    assert snap.simulated_s == pytest.approx(309760 * 7.794499932041561e-08)
    assert snap.eta_s == pytest.approx(10.0 * (1 - snap.fraction) / snap.fraction, rel=0.05)


def test_tracker_shows_the_run_in_flight_and_moves_the_batch_bar(tmp_path: Path) -> None:
    """The executor's tracker: a pending folder whose screen output grows gets its own line
    (step of total, simulated time) and the batch bar moves by its fraction; done removes it."""
    from io import StringIO

    from rich.console import Console

    from bionic.engine import executors
    from bionic.engine.run import RunOutcome

    folder = tmp_path / "sliding-abc"
    folder.mkdir()
    (folder / "deck.lmp").write_text((FIXTURES / "sliding_deck.lmp").read_text())
    lines = (FIXTURES / "liggghts_sliding_stdout.txt").read_text().splitlines()
    cut = next(i for i, line in enumerate(lines) if line.strip().startswith("309760")) + 1
    sink = StringIO()
    old = executors.stderr_console
    executors.stderr_console = Console(file=sink, force_terminal=True, width=160)
    try:
        tracker = executors.ProgressTracker("simulate", 2)
        tracker.start()
        (folder / "stdout.txt").write_text("\n".join(lines[:cut]) + "\n")
        tracker.poll([folder])
        progress = tracker._progress
        tasks = {t.description.split(":")[0].strip(): t for t in progress.tasks}
        run = tasks["sliding-abc"]
        assert run.completed == 309760 and run.total == 563200 and run.fields["detail"] == "24.1 ms sim."
        assert run.fields["count"] == "55 %"
        assert progress.tasks[0].completed == pytest.approx(309760 / 563200)  # batch bar: a fraction of one run
        tracker.advance(RunOutcome(folder, "h", "done"))
        assert len(progress.tasks) == 1 and progress.tasks[0].completed == 1.0
        tracker.stop()
    finally:
        executors.stderr_console = old
