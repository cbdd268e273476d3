"""The adversarial probe of issue 15: one hostile input per class, run through the real CLI in a
subprocess under a memory limit and a timeout.

Used by tests/unit/test_adversarial.py (each class must answer with exit 2 and one bounded line
on stderr naming the field) and as a script that prints the before/after table:

    PYTHONPATH=cli python tests/unit/adversarial.py [--cli OTHER/cli] [--only NAME ...]

`--cli` points the subprocesses at another checkout (e.g. `git archive` of an old commit) to
measure "before".  No case launches a long engine run once the fixes are in; before them some
do (they are cut by the timeout and reported as such).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

#: address-space limit of every probe process (bytes); the CLI itself needs ~0.5 GiB
MEMORY_LIMIT_BYTES = 2 << 30
TIMEOUT_S = 60.0
#: GNU time reports each case's peak resident memory
TIME = "/usr/bin/time"
#: longest acceptable error line (characters)
MAX_LINE = 400

# ---------------------------------------------------------------------------------------- files
ALIAS_BOMB = "\n".join(
    ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    + [f"{n}: &{n} [{','.join(['*' + p] * 9)}]" for p, n in zip("abcdefg", "bcdefgh")]
    + ["stalk:", "  outer_diameter_mm: *h", ""]
)  # 9^8 = 43 M strings once expanded, 338 bytes
FIVE_FACTORS = (
    "design.factors=[{name: a, path: plate.bump_diameter_mm, low: 2, high: 3}, "
    "{name: b, path: plate.bump_spacing_mm, low: 1, high: 2}, {name: c, path: sliding.load_N, low: 0.4, "
    "high: 0.6}, {name: d, path: sliding.stroke_mm, low: 3, high: 4}, "
    "{name: e, path: sliding.speed_mm_per_s, low: 100, high: 200}]"
)
GOOD_CSV_HEAD = "kind,id,bending_modulus_Pa,u_bending_modulus_Pa\n"


def _write(path: Path, data: str | bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


@dataclass
class Case:
    """One attack: the CLI arguments (built in a scratch folder) and the words the answer must name."""

    name: str
    kind: str  # bad | weak (the classification before the fix)
    args: Callable[[Path], list[str]]
    names: tuple[str, ...]
    expect_code: int = 2
    stdout_names: tuple[str, ...] = ()


def _ws(tmp: Path) -> str:
    return str(tmp / "runs")


def _run(command: str, *overrides: str) -> Callable[[Path], list[str]]:
    """A quick-profile command with `--set` overrides in a scratch workspace."""
    sets = [part for o in overrides for part in ("--set", o)]
    return lambda tmp: [command, "--profile", "quick", *sets, "--workspace", _ws(tmp)]


def _study(name: str, text: str | bytes) -> Callable[[Path], list[str]]:
    return lambda tmp: ["config", "show", str(_write(tmp / name, text))]


def _measured(text: str | bytes) -> Callable[[Path], list[str]]:
    return lambda tmp: [
        "reconcile",
        "--profile",
        "quick",
        "--workspace",
        _ws(tmp),
        "--measured",
        str(_write(tmp / "measured.csv", text)),
    ]


def _damaged_params(tmp: Path) -> list[str]:
    _write(tmp / "runs" / "paper-default" / "bending" / "bending-0123456789ab" / "params.json", "[1, 2")
    _write(tmp / "runs" / "paper-default" / "bending" / "bending-ba9876543210" / "params.json", '{"params": 5}')
    return ["runs", "--workspace", _ws(tmp)]


def _tampered_calibration(tmp: Path) -> list[str]:
    stalk = {"outer_diameter_mm": 5.0, "wall_thickness_mm": 0.915, "section": "solid"}  # the study's stalk
    _write(
        tmp / "runs" / "paper-default" / "calibration.json",
        json.dumps(
            {
                "EI_N_m2": "lots",
                "GA_N": 1.0,
                "stalk": stalk,
                "normal_stiffness_N_per_m3": 1.0,
                "tangential_stiffness_N_per_m3": 1.0,
            }
        ),
    )
    return ["bend", "--calibrated", "--profile", "quick", "--workspace", _ws(tmp)]


def _stale_running(tmp: Path) -> list[str]:
    """A run folder whose client was SIGKILLed: running.json of a process that is gone."""
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    folder = tmp / "runs" / "paper-default" / "bending" / "bending-0123456789ab"
    _write(
        folder / "params.json", json.dumps({"hash": "0123456789ab" * 5, "kind": "bending", "params": {}, "outputs": []})
    )
    _write(folder / "running.json", json.dumps({"pid": dead.pid, "host": os.uname().nodename, "started": 0}))
    return ["runs", "--workspace", _ws(tmp)]


def _workspace_file(tmp: Path) -> list[str]:
    return ["bend", "--profile", "quick", "--workspace", str(_write(tmp / "runs-file", "not a folder"))]


def _deep(levels: int) -> str:
    return "stalk: " + "[" * levels + "]" * levels + "\n"


CASES: list[Case] = [
    Case(
        "spheres: stalk.slice_spacing_mm=1e-6",
        "bad",
        _run("bend", "stalk.slice_spacing_mm=1e-6"),
        ("stalk.slice_spacing_mm", "max_spheres"),
    ),
    Case(
        "bumps: plate.length_mm=1e9", "bad", _run("simulate", "plate.length_mm=1e9"), ("plate.length_mm", "max_bumps")
    ),
    Case(
        "spheres: sliding.stalk_length_mm=1e6",
        "bad",
        _run("simulate", "sliding.stalk_length_mm=1e6", "plate.length_mm=2e6"),
        ("sliding.stalk_length_mm", "max_"),
    ),
    Case(
        "triangles: plate.mesh_flat_cell_mm=1e-4",
        "bad",
        _run("simulate", "plate.representation=mesh", "plate.mesh_flat_cell_mm=1e-4"),
        ("plate.mesh_flat_cell_mm", "max_triangles"),
    ),
    Case(
        "steps: engine.timestep_s=1e-30",
        "weak",
        _run("bend", "engine.timestep_s=1e-30"),
        ("engine.timestep_s", "max_steps"),
    ),
    Case(
        "samples: sliding.sample_rate_Hz=1e9",
        "bad",
        _run("simulate", "sliding.sample_rate_Hz=1e9"),
        ("sliding.sample_rate_Hz", "max_samples"),
    ),
    Case(
        "design runs: full factorial 9^5",
        "bad",
        lambda t: [
            "doe",
            "--dry-run",
            "--profile",
            "quick",
            "--set",
            "design.kind=full-factorial",
            "--set",
            "design.levels=9",
            "--set",
            FIVE_FACTORS,
            "--workspace",
            _ws(t),
        ],
        ("design", "max_runs"),
    ),
    Case("YAML alias bomb (338 bytes)", "bad", _study("bomb.yaml", ALIAS_BOMB), ("alias",)),
    Case(
        "YAML duplicate key",
        "weak",
        _study("dup.yaml", "stalk:\n  strands: 3\n  strands: 4\n"),
        ("line 3", "duplicate key", "strands"),
    ),
    Case("YAML 50 000 nesting levels", "weak", _study("deep.yaml", _deep(50_000)), ("nested deeper",)),
    Case("study not UTF-8", "weak", _study("latin1.yaml", b"description: caf\xe9\n"), ("UTF-8", "line 1")),
    Case("study is /dev/zero", "weak", lambda t: ["config", "show", "/dev/zero"], ("/dev/zero", "larger than")),
    Case("study is a folder", "weak", lambda t: ["config", "show", str(t)], ("is a folder",)),
    Case(
        'number as a string "5"',
        "weak",
        _study("five.yaml", 'stalk:\n  outer_diameter_mm: "5"\n'),
        ("stalk.outer_diameter_mm", "number"),
    ),
    Case(
        'boolean as a string "yes"',
        "weak",
        _study("yes.yaml", 'stalk:\n  core_strand: "yes"\n'),
        ("stalk.core_strand", "boolean"),
    ),
    Case(
        "float overflow outer_diameter_mm=1e308",
        "weak",
        lambda t: ["bend", "--profile", "quick", "--set", "stalk.outer_diameter_mm=1e308", "--workspace", _ws(t)],
        ("stalk.outer_diameter_mm", "1e+30"),
    ),
    Case("--workers -5", "weak", lambda t: ["bend", "--workers", "-5", "--workspace", _ws(t)], ("--workers",)),
    Case(
        "CSV duplicate column",
        "weak",
        _measured(GOOD_CSV_HEAD.replace("id", "kind") + "bending,bending,2e9,2e7\n"),
        ("line 1", "'kind'", "twice"),
    ),
    Case(
        "CSV cell not UTF-8",
        "weak",
        _measured(GOOD_CSV_HEAD.encode() + b"bending,s1,2e9,2e7\nbending,s\xe92,2e9,2e7\n"),
        ("line 3", "column 2", "UTF-8"),
    ),
    Case(
        "CSV line numbers count comments",
        "bad",
        _measured("# comment\n\n" + GOOD_CSV_HEAD + "# another\nbending,s1,2e9,2e7\nbending,s2,two,2e7\n"),
        ("line 6", "bending_modulus_Pa"),
    ),
    Case(
        "CSV row longer than the header",
        "bad",
        _measured(GOOD_CSV_HEAD + "bending,s1,2e9,2e7,9,9\n"),
        ("line 2", "6 cells", "4 columns"),
    ),
    Case("corrupt params.json", "weak", _damaged_params, (), expect_code=0, stdout_names=("damaged",)),
    Case("tampered calibration.json", "weak", _tampered_calibration, ("calibration.json", "EI_N_m2")),
    Case(
        "config init into a missing folder",
        "weak",
        lambda t: ["config", "init", str(t / "missing" / "study.yaml")],
        ("does not exist",),
    ),
    Case("workspace is a regular file", "weak", _workspace_file, ("--workspace", "is a file")),
    Case("stale running.json after SIGKILL", "weak", _stale_running, (), expect_code=0, stdout_names=("interrupted",)),
]


@dataclass
class Answer:
    """What the CLI did with one case."""

    code: int | None
    stdout: str
    stderr: str
    seconds: float
    peak_rss_MB: float
    timed_out: bool = False
    lines: list[str] = field(default_factory=list)

    def verdict(self, case: Case) -> str:
        """ok | weak | bad, by the issue's standard: exit code, one bounded line naming the field."""
        if self.timed_out or self.code is None or self.code < 0 or "Traceback" in self.stderr:
            return "bad" if self.timed_out or self.code is None or self.code < 0 or case.kind == "bad" else "weak"
        if case.expect_code == 0:
            return "ok" if self.code == 0 and all(n in self.stdout for n in case.stdout_names) else case.kind
        one_line = len(self.lines) == 1 and len(self.lines[0]) <= MAX_LINE
        named = all(n in self.stderr for n in case.names)
        if self.code == case.expect_code and one_line and named:
            return "ok"
        if self.code == 0 or (one_line and not named):  # accepted, or a one-line error about the wrong thing
            return case.kind
        return "weak"

    def summary(self) -> str:
        if self.timed_out:
            return f"killed after {TIMEOUT_S:g} s"
        text = self.lines[-1] if self.lines else (self.stdout.strip().splitlines() or [""])[-1]
        more = f" [{len(self.lines)} lines, {len(self.stderr)} chars]" if len(self.lines) > 1 or len(text) > 160 else ""
        return f"exit {self.code}: {text[:160]}{more}"


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))


def run_case(case: Case, scratch: Path, cli_path: str | None = None) -> Answer:
    """Run one case in a subprocess (memory limit, timeout); exit code, output, time, peak RSS."""
    scratch.mkdir(parents=True, exist_ok=True)
    args = case.args(scratch)
    env = {**os.environ, "BIONIC_PROGRESS": "0", "COLUMNS": "200"}
    if cli_path:
        env["PYTHONPATH"] = cli_path
    code_text = "import sys; from bionic.app import main; sys.exit(main(sys.argv[1:]))"
    rss_file = scratch / ".peak_rss_kB"
    started = time.monotonic()
    proc = subprocess.Popen(
        [TIME, "-f", "%M", "-o", str(rss_file), sys.executable, "-c", code_text, *args],
        cwd=scratch,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        preexec_fn=_limit_memory,
        start_new_session=True,
    )
    timed_out = False
    try:
        out, err = proc.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        timed_out = True
        os.killpg(proc.pid, 9)
        out, err = proc.communicate()
    seconds = time.monotonic() - started
    try:
        peak_MB = float(rss_file.read_text().split()[-1]) / 1024
    except (OSError, ValueError, IndexError):
        peak_MB = float("nan")
    stderr = err.decode("utf-8", errors="replace")
    lines = [line for line in stderr.splitlines() if line.strip() and not line.startswith("Command exited")]
    return Answer(
        None if timed_out else proc.returncode,
        out.decode("utf-8", errors="replace"),
        stderr,
        seconds,
        peak_MB,
        timed_out,
        lines,
    )


def run_all(cases: list[Case], scratch: Path, cli_path: str | None = None, workers: int = 2) -> list[Answer]:
    """All cases, `workers` at a time (each in its own scratch folder)."""
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(lambda ic: run_case(ic[1], scratch / f"case{ic[0]:02d}", cli_path), enumerate(cases)))


def _main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cli", help="PYTHONPATH of the bionic to probe (default: the inherited one)")
    parser.add_argument("--only", nargs="*", help="run only cases whose name contains one of these")
    parser.add_argument("--scratch", default="/tmp/bionic-adversarial")
    parser.add_argument("--workers", type=int, default=1, help="cases at once (1: exact time per case)")
    parser.add_argument("--markdown", action="store_true")
    opts = parser.parse_args()
    cases = [c for c in CASES if not opts.only or any(o in c.name for o in opts.only)]
    answers = run_all(cases, Path(opts.scratch), opts.cli, workers=opts.workers)
    counts: dict[str, int] = {}
    for case, answer in zip(cases, answers):
        verdict = answer.verdict(case)
        counts[verdict] = counts.get(verdict, 0) + 1
        if opts.markdown:
            print(
                f"| {case.name} | {verdict} | {answer.summary().replace('|', '/')} | {answer.seconds:.1f} s, "
                f"{answer.peak_rss_MB:.0f} MB |"
            )
        else:
            print(
                f"{verdict:5s} {answer.seconds:5.1f}s {answer.peak_rss_MB:6.0f}MB  {case.name:45s} {answer.summary()}"
            )
    print(json.dumps(counts))


if __name__ == "__main__":
    _main()
