"""Rerun of a finished study: `bionic doe --profile quick` on a workspace whose runs are all done,
against `bionic --version` in the same run, printed as a ratio.  Goal: the rerun under 2 s
(issue 20: it took 7.2-7.9 s idle; nothing is simulated, so the time is imports and planning).

The finished quick DOE is built once under bench/out/rerun/ (the first call runs the engine:
minutes) and reused after; a timed rerun that executes a run is reported, not timed.  Both wall
and CPU time (user + sys of the child) are printed: on a shared machine the CPU time is the
steadier number.

    python bench/bench_rerun.py [--runs N] [--workspace DIR]
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

GOAL_S = 2.0
WORKSPACE = Path(__file__).parent / "out" / "rerun"


def _bionic() -> list[str]:
    """The installed console script next to this interpreter (else on PATH, else the module)."""
    script = Path(sys.executable).with_name("bionic")
    if script.is_file():
        return [str(script)]
    found = shutil.which("bionic")
    return [found] if found else [sys.executable, "-m", "bionic.app"]


def doe_argv(workspace: Path) -> list[str]:
    return [*_bionic(), "doe", "--profile", "quick", "--workspace", str(workspace), "--json"]


def status_counts(workspace: Path) -> dict[str, int]:
    """Run the quick DOE once (simulating what is missing) and return its status counts."""
    proc = subprocess.run(doe_argv(workspace), capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"bionic doe failed (exit {proc.returncode}): {proc.stderr.strip()[-500:]}")
    details = json.loads(proc.stdout).get("details", {})
    return {str(k): int(v) for k, v in (details.get("status") or {}).items()}


def ensure_finished(workspace: Path) -> dict[str, int]:
    """A workspace where every run of the quick DOE is done (built on the first call)."""
    workspace.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    counts = status_counts(workspace)
    if set(counts) != {"cached"}:
        print(
            f"built the finished quick DOE in {workspace} ({time.perf_counter() - started:.0f} s, {counts})", flush=True
        )
        counts = status_counts(workspace)
    if set(counts) != {"cached"}:
        raise SystemExit(f"the quick DOE in {workspace} still executes runs on a rerun: {counts}")
    return counts


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed(argv: list[str], runs: int) -> tuple[list[float], list[float]]:
    """Wall and CPU seconds of `runs` runs of argv (one warm-up run first: file cache, .pyc)."""
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    wall, cpu = [], []
    for _ in range(runs):
        start, start_cpu = time.perf_counter(), _children_cpu_s()
        subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
        wall.append(time.perf_counter() - start)
        cpu.append(_children_cpu_s() - start_cpu)
    return wall, cpu


def _line(name: str, wall: list[float], cpu: list[float]) -> str:
    return (
        f"{name}: median {statistics.median(wall):.2f} s wall ({', '.join(f'{t:.2f}' for t in wall)}), "
        f"{statistics.median(cpu):.2f} s CPU"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--workspace", type=Path, default=WORKSPACE)
    args = parser.parse_args()
    counts = ensure_finished(args.workspace)
    version_wall, version_cpu = timed([*_bionic(), "--version"], args.runs)
    rerun_wall, rerun_cpu = timed(doe_argv(args.workspace), args.runs)
    version_s, rerun_s = statistics.median(version_wall), statistics.median(rerun_wall)
    ratio, ratio_cpu = rerun_s / version_s, statistics.median(rerun_cpu) / statistics.median(version_cpu)
    print(_line("bionic --version", version_wall, version_cpu))
    print(_line(f"bionic doe --profile quick (all {sum(counts.values())} runs done)", rerun_wall, rerun_cpu))
    print(
        f"rerun / --version ratio: {ratio:.2f} wall, {ratio_cpu:.2f} CPU; rerun {rerun_s:.2f} s -> "
        f"{'ok' if rerun_s <= GOAL_S else 'ABOVE GOAL'} (goal <= {GOAL_S:g} s)"
    )
    print(
        json.dumps(
            {
                "bench": "rerun",
                "runs": args.runs,
                "version_s": version_s,
                "rerun_s": rerun_s,
                "ratio": ratio,
                "ratio_cpu": ratio_cpu,
                "version_wall_s": version_wall,
                "version_cpu_s": version_cpu,
                "rerun_wall_s": rerun_wall,
                "rerun_cpu_s": rerun_cpu,
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
