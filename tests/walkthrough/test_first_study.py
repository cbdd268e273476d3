"""docs/first-study.md followed as written (issue 23): its marked commands run in order in a fresh
copy of the repository, then every number the doc quotes is checked against the study folder the
run produced, within the rounding the doc quotes it with.

The doc marks what this test reads (HTML comments, invisible when the Markdown is rendered):

* `<!-- walkthrough -->` on the line before a fenced block: run its commands, one per line
  (`#` starts a comment), as argument lists (no shell), in the copy's folder, in doc order;
* `<!--n KEY-->12.3<!--/n-->` around a quoted number: KEY names the quantity (`QUOTED` below
  reads it from the study folder's JSON/CSV); `12.3` is compared with that value to half its last
  digit (`0.0628` means 0.06275..0.06285; `1.82e12` means 1.815e12..1.825e12).

`make install` runs for real: in the copy, `.venv` is a stand-in for the venv this test runs in
(its `bionic` runs the copy's `cli/`), stamped as installed, so the target checks the system
packages (LIGGGHTS, MPI) and finds the venv up to date. A whole quick study: 42.5 min on 2 loaded
cores, so it is marked `walkthrough` and run only by `make test-walkthrough`.
"""

from __future__ import annotations

import json
import math
import os
import re
import shlex
import shutil
import stat
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path

import pandas as pd
import pytest

from bionic.study import load_study

pytestmark = [pytest.mark.walkthrough, pytest.mark.timeout(4 * 3600)]

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "first-study.md"
#: what a fresh clone holds that the walkthrough uses
COPIED = ("Makefile", "pyproject.toml", "README.md", "cli", "templates", "docs", "examples")
RUN_MARK = "<!-- walkthrough -->"
OUTPUT_MARK = "<!-- walkthrough-output -->"
QUOTE = re.compile(r"<!--n ([\w.]+)-->(.*?)<!--/n-->", re.S)
NUMBER = re.compile(r"[-+\u2212]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
FENCE = re.compile(r"^```")


# ------------------------------------------------------------------ reading the doc
def _blocks_after(text: str, mark: str) -> list[list[str]]:
    lines = text.splitlines()
    blocks: list[list[str]] = []
    i = 0
    while i < len(lines):
        if lines[i].strip() == mark:
            j = i + 1
            if j >= len(lines) or not FENCE.match(lines[j]):
                raise AssertionError(f"{DOC.name}:{i + 1}: {mark} is not followed by a fenced block")
            k = j + 1
            while k < len(lines) and not FENCE.match(lines[k]):
                k += 1
            blocks.append(lines[j + 1 : k])
            i = k
        i += 1
    return blocks


def marked_blocks(text: str) -> list[list[str]]:
    """The commands of every fenced block right after a RUN_MARK line, in doc order."""
    return [[c for c in block if shlex.split(c, comments=True)] for block in _blocks_after(text, RUN_MARK)]


@dataclass(frozen=True)
class Quoted:
    key: str
    text: str  # the number as the doc prints it

    @property
    def value(self) -> float:
        found = NUMBER.search(self.text.replace(",", ""))
        if found is None:
            raise AssertionError(f"quoted {self.key}: no number in {self.text!r}")
        return float(found.group().replace("\u2212", "-"))

    @property
    def half_step(self) -> float:
        """Half the last digit the doc prints: the rounding it quotes the number with."""
        found = NUMBER.search(self.text.replace(",", ""))
        assert found is not None
        exponent = Decimal(found.group().replace("\u2212", "-")).as_tuple().exponent
        assert isinstance(exponent, int)
        return 0.5 * 10.0**exponent


def quoted_numbers(text: str) -> list[Quoted]:
    return [Quoted(key, value.strip()) for key, value in QUOTE.findall(text)]


# ------------------------------------------------------------------ what the run produced
@dataclass
class Run:
    """The finished walkthrough: the copy's folder and its study folder."""

    home: Path

    @property
    def study(self) -> Path:
        return self.home / "runs" / "paper-default"

    def json(self, relative: str) -> dict:
        return json.loads((self.study / relative).read_text(encoding="utf-8"))

    def csv(self, relative: str) -> pd.DataFrame:
        return pd.read_csv(self.study / relative)

    @property
    def wear_dir(self) -> str:
        return f"responses/{self.json('study.json')['study']['design']['wear_response']}"

    def runs_shown(self) -> pd.DataFrame:
        """The report's table of the two sliding runs of Fig. 9 (one column per plate)."""
        return self.csv("report/sliding_runs.csv")

    def shown(self, case: str, metric: str) -> float:
        table = self.runs_shown()
        column = next(c for c in table.columns if c.startswith(case))
        row = table[table.iloc[:, 0] == metric]
        if row.empty:
            raise AssertionError(f"report/sliding_runs.csv: no row {metric!r} (rows: {list(table.iloc[:, 0])})")
        return float(row[column].iloc[0])

    def resolution_Hz(self) -> float:
        series = self.csv("report/sliding_time_series.csv")
        t = series[series["case"] == "bumped"]["time_s"].to_numpy()
        return 1.0 / (float(t[-1] - t[0]) * t.size / (t.size - 1))


#: every KEY the doc may quote -> its value from the run's files (in the doc's units)
QUOTED: dict[str, Callable[[Run], float]] = {}


def _force(run: Run) -> dict:
    return run.json("optimum.json")


def _wear(run: Run) -> dict:
    return run.json(f"{run.wear_dir}/optimum.json")


def _signal(run: Run) -> dict:
    return _force(run)["analyses"][0]["signal"]


def _model_row(run: Run, model: str) -> pd.Series:
    table = run.csv("fit_summary_models.csv")
    return table[table["model"] == model].iloc[0]


def _which(run: Run, plate: str, column: str) -> float:
    table = run.csv("report/which_plate_summary.csv")
    cell = str(table[table["plate"] == plate][column].iloc[0])  # "-87.5 (predicted -87.7)"
    found = NUMBER.search(cell)
    if found is None:
        raise AssertionError(f"which_plate_summary.csv {plate}/{column}: no number in {cell!r}")
    return float(found.group())


def _wear_of_shown(run: Run, case: str, metric: str) -> float:
    """`metric` of the run the report's wear section shows for `case` (its metrics.json)."""
    table = run.csv("report/wear.csv")
    folder = str(table[table["case"] == case]["run_folder"].iloc[0])
    return float(json.loads((run.study / "sliding" / folder / "metrics.json").read_text())[metric])


def _change_of_shown(run: Run, metric: str) -> float:
    return 100 * (_wear_of_shown(run, "bumped", metric) / _wear_of_shown(run, "smooth", metric) - 1)


def _hertz(run: Run, column: str) -> float:
    table = run.csv("report/hertz_summary.csv")
    return float(table[table["body"] == "stalk"][column].iloc[0])


def _confirmation_peaks(run: Run) -> list[float]:
    table = run.csv("confirmation.csv")
    return sorted(table[table["point_type"] == "confirmation"]["vibration_frequency_Hz"].astype(float))


POWER = "wear_pressure_power_m0p6_mass_loss_mg"
TRACK = "wear_track_engagement_l1_mass_loss_mg"  # the default design.wear_response
QUOTED.update(
    {
        "cal.runs": lambda r: r.json("calibration.json")["runs"],
        "cal.k_n": lambda r: r.json("calibration.json")["normal_stiffness_N_per_m3"],
        "cal.E_GPa": lambda r: r.json("calibration.json")["verified_modulus_Pa"] / 1e9,
        "cal.target_GPa": lambda r: r.json("calibration.json")["target_modulus_Pa"] / 1e9,
        "cal.error_pct": lambda r: 100 * r.json("calibration.json")["relative_error"],
        "doe.runs": lambda r: len(r.csv("results.csv")),
        "doe.design_runs": lambda r: int((r.csv("results.csv")["point_type"] != "baseline").sum()),
        "force.D": lambda r: _force(r)["x"]["D"],
        "force.S": lambda r: _force(r)["x"]["S"],
        "force.predicted_N": lambda r: _force(r)["predicted"],
        "force.pi_low_N": lambda r: _force(r)["interval"][0],
        "force.pi_high_N": lambda r: _force(r)["interval"][1],
        "force.change_pct": lambda r: _force(r)["change_vs_baseline_percent"],
        "force.confirmed_N": lambda r: _force(r)["confirmation"]["mean"],
        "force.signal_to_noise": lambda r: _signal(r)["signal_to_noise"],
        "force.signal_p": lambda r: _signal(r)["p"],
        "force.terms": lambda r: _force(r)["statistics"]["terms"],
        "force.distinct_points": lambda r: _signal(r)["points"],
        "force.lack_of_fit_df": lambda r: _signal(r)["points"] - _force(r)["statistics"]["terms"],
        "force.r2": lambda r: _force(r)["statistics"]["r2"],
        "force.quadratic_r2": lambda r: float(_model_row(r, "Quadratic")["r2"]),
        "force.quadratic_pred_r2": lambda r: float(_model_row(r, "Quadratic")["pred_r2"]),
        "wear.D": lambda r: _wear(r)["x"]["D"],
        "wear.S": lambda r: _wear(r)["x"]["S"],
        "wear.predicted_mg": lambda r: _wear(r)["predicted"],
        "wear.change_pct": lambda r: _wear(r)["change_vs_baseline_percent"],
        "wear.confirmed_mg": lambda r: _wear(r)["confirmation"]["mean"],
        "sliding.smooth_patch_N": lambda r: r.shown("smooth", "normal_force_per_patch_mean_N"),
        "sliding.bumped_patch_N": lambda r: r.shown("bumped", "normal_force_per_patch_mean_N"),
        "sliding.patch_change_pct": lambda r: r.shown("change", "normal_force_per_patch_mean_N"),
        "sliding.patch_drop_pct": lambda r: -r.shown("change", "normal_force_per_patch_mean_N"),
        "sliding.smooth_contact_time": lambda r: r.shown("smooth", "contact_time_fraction"),
        "sliding.bumped_contact_time": lambda r: r.shown("bumped", "contact_time_fraction"),
        "sliding.bumped_vibration_mm": lambda r: 1e3 * r.shown("bumped", "vibration_amplitude_m"),
        "sliding.smooth_total_N": lambda r: r.shown("smooth", "normal_force_total_mean_N"),
        "sliding.bumped_total_N": lambda r: r.shown("bumped", "normal_force_total_mean_N"),
        "which.force_plate_force_pct": lambda r: _which(r, "force-optimal", "force_change_vs_smooth_percent"),
        "which.force_plate_wear_pct": lambda r: _which(r, "force-optimal", "wear_change_vs_smooth_percent"),
        "which.wear_plate_force_pct": lambda r: _which(r, "wear-optimal", "force_change_vs_smooth_percent"),
        "which.wear_plate_wear_pct": lambda r: _which(r, "wear-optimal", "wear_change_vs_smooth_percent"),
        "wear.archard_smooth_mg": lambda r: _wear_of_shown(r, "smooth", "mass_loss_mg"),
        "wear.archard_bumped_mg": lambda r: _wear_of_shown(r, "bumped", "mass_loss_mg"),
        "wear.archard_change_pct": lambda r: _change_of_shown(r, "mass_loss_mg"),
        "wear.power_smooth_mg": lambda r: _wear_of_shown(r, "smooth", POWER),
        "wear.power_bumped_mg": lambda r: _wear_of_shown(r, "bumped", POWER),
        "wear.power_change_pct": lambda r: _change_of_shown(r, POWER),
        "wear.track_smooth_mg": lambda r: _wear_of_shown(r, "smooth", TRACK),
        "wear.track_bumped_mg": lambda r: _wear_of_shown(r, "bumped", TRACK),
        "wear.track_change_pct": lambda r: _change_of_shown(r, TRACK),
        "hertz.flat_mm2": lambda r: _hertz(r, "flat_area_mm2"),
        "hertz.bump_mm2": lambda r: _hertz(r, "bump_area_at_max_mm2"),
        "peak.Hz": lambda r: r.shown("bumped", "vibration_frequency_Hz"),
        "peak.resolution_Hz": lambda r: r.resolution_Hz(),
        "peak.window_s": lambda r: 1.0 / r.resolution_Hz(),
        "peak.replicate_low_Hz": lambda r: _confirmation_peaks(r)[0],
        "peak.replicate_high_Hz": lambda r: _confirmation_peaks(r)[-1],
    }
)


def output_blocks(text: str) -> list[list[str]]:
    """The lines of every fenced block right after an OUTPUT_MARK line: what a command prints."""
    return _blocks_after(text, OUTPUT_MARK)


# ------------------------------------------------------------------ running it
def fresh_copy(home: Path) -> Path:
    """The repository as a clone would hold it, with a stand-in `.venv` for this test's venv."""
    for name in COPIED:
        source = ROOT / name
        if source.is_dir():
            shutil.copytree(source, home / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "runs"))
        else:
            shutil.copy2(source, home / name)
    bin_dir = home / ".venv" / "bin"
    bin_dir.mkdir(parents=True)
    (bin_dir / "python").symlink_to(sys.executable)
    bionic = bin_dir / "bionic"
    bionic.write_text(
        "#!/bin/sh\n"
        f'PYTHONPATH="{home / "cli"}" exec "{sys.executable}" -c '
        "'import sys; from bionic.app import main; sys.exit(main())' \"$@\"\n"
    )
    bionic.chmod(bionic.stat().st_mode | stat.S_IEXEC)
    (home / ".venv" / ".installed").touch()  # newer than the copied pyproject.toml: up to date
    return home


@dataclass
class Step:
    command: str
    seconds: float
    stdout: str
    stderr: str
    problems: list[str]


def _print_formats(home: Path) -> list[str]:
    report = home / "runs" / "paper-default" / "report"
    return [f"no {ext} figure in {report}" for ext in ("svg", "pdf") if not list(report.glob(f"*.{ext}"))]


#: what the doc says a command leaves behind, checked right after it (a later command may replace it)
AFTER: dict[str, Callable[[Path], list[str]]] = {"--format png,svg,pdf": _print_formats}


def run_commands(home: Path, blocks: list[list[str]]) -> list[Step]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("BIONIC_") and k != "PYTHONPATH"}
    steps = []
    for command in (c for block in blocks for c in block):
        argv = shlex.split(command, comments=True)
        started = time.monotonic()
        done = subprocess.run(argv, cwd=home, env=env, capture_output=True, text=True, check=False)
        problems = [p for key, check in AFTER.items() if key in command for p in check(home)]
        step = Step(command, time.monotonic() - started, done.stdout, done.stderr, problems)
        print(f"walkthrough: {command}  ({step.seconds:.0f} s, exit {done.returncode})", file=sys.stderr)
        if done.returncode != 0:
            raise AssertionError(f"`{command}` exited {done.returncode}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
        steps.append(step)
    return steps


@pytest.fixture(scope="module")
def walked(tmp_path_factory: pytest.TempPathFactory) -> tuple[Run, list[Step]]:
    """The walkthrough, run once per session. `BIONIC_WALKTHROUGH_HOME=DIR` (never in CI) checks
    the numbers of a walkthrough already run in DIR instead, while the doc's text is edited."""
    reuse = os.environ.get("BIONIC_WALKTHROUGH_HOME")
    if reuse:
        return Run(Path(reuse)), []
    home = fresh_copy(tmp_path_factory.mktemp("first-study"))
    blocks = marked_blocks(DOC.read_text(encoding="utf-8"))
    print(f"walkthrough: in {home}", file=sys.stderr)
    return Run(home), run_commands(home, blocks)


# ------------------------------------------------------------------ the checks
def test_the_doc_marks_commands_and_numbers_this_test_knows() -> None:
    text = DOC.read_text(encoding="utf-8")
    blocks = marked_blocks(text)
    commands = [c for b in blocks for c in b]
    assert commands[0].startswith("make install") and any(" study " in f" {c} " for c in commands)
    keys = [q.key for q in quoted_numbers(text)]
    assert keys, "the doc quotes no marked number"
    unknown = sorted(set(keys) - set(QUOTED))
    assert not unknown, f"quoted keys without a reader in QUOTED: {unknown}"


def test_every_command_of_the_doc_runs(walked: tuple[Run, list[Step]]) -> None:
    run, steps = walked
    if not steps:
        pytest.skip("BIONIC_WALKTHROUGH_HOME: the commands ran before")
    doctor = next(s for s in steps if " doctor" in s.command)
    assert doctor.stdout.strip().splitlines()[-1].strip().endswith("ready"), doctor.stdout
    assert (run.study / "report" / "report.html").is_file()
    total = sum(s.seconds for s in steps)
    print(f"walkthrough: {len(steps)} commands, {total:.0f} s", file=sys.stderr)


def test_what_the_doc_shows_a_command_print_is_what_it_printed(walked: tuple[Run, list[Step]]) -> None:
    """Each line of an OUTPUT_MARK block is a line some command printed (`…` stands for any text)."""
    run, steps = walked
    if not steps:
        pytest.skip("BIONIC_WALKTHROUGH_HOME: the output was not kept")
    printed = [line.rstrip() for s in steps for line in (s.stdout + "\n" + s.stderr).splitlines()]
    blocks = output_blocks(DOC.read_text(encoding="utf-8"))
    assert blocks
    missing = []
    for line in (line.rstrip() for block in blocks for line in block if line.strip()):
        pattern = re.compile(".*".join(re.escape(part) for part in line.split("\u2026")) + "$")
        if not any(pattern.match(p) for p in printed):
            missing.append(line)
    assert not missing, "printed by no command:\n" + "\n".join(missing)


def test_the_files_the_doc_promises_are_there(walked: tuple[Run, list[Step]]) -> None:
    """The print formats, the config file and the snapshots of the trajectory recipe."""
    run, steps = walked
    report = run.study / "report"
    assert (report / "sliding_snapshots_bumped.png").is_file()
    assert list(report.glob("trajectory_bumped_*.vtk"))
    html = (report / "report.html").read_text(encoding="utf-8")
    assert "sliding_snapshots_bumped.png" in html and "has no trajectory dump" in html
    follow_up = load_study(run.study / "next_region.yaml")  # the doc: D shifted to 1-3 mm, its own name
    assert follow_up.name == "paper-default-next"
    assert [(f.name, f.low, f.high) for f in follow_up.design.factors][0] == ("D", 1.0, 3.0)
    config = (run.home / "my-study.yaml").read_text(encoding="utf-8")
    assert re.search(r"^name: my-study\b", config, re.M)
    assert re.search(r"^\s*# strokes: ", config, re.M) and re.search(r"^\s*# center_points: ", config, re.M)
    if steps:
        assert not [p for s in steps for p in s.problems], [p for s in steps for p in s.problems]
        assert any(s.problems == [] and "--format png,svg,pdf" in s.command for s in steps)
        listed = json.loads(next(s for s in steps if s.command.endswith("runs --workspace runs --json")).stdout)
        assert listed["ok"] is True


def test_every_number_the_doc_quotes_is_the_runs(walked: tuple[Run, list[Step]]) -> None:
    run, _ = walked
    wrong = []
    for q in quoted_numbers(DOC.read_text(encoding="utf-8")):
        actual = QUOTED[q.key](run)
        if not (math.isfinite(actual) and abs(actual - q.value) <= q.half_step * (1 + 1e-9)):
            wrong.append(f"{q.key}: the doc says {q.text}, the run gives {actual:.6g}")
    assert not wrong, "\n".join(wrong)
