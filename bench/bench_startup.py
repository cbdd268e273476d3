"""Start-up time of the CLI: medians of N runs of `bionic --version` and `bionic --help` against
the bare `python -c 'import typer, rich, pydantic, yaml'` (what any Typer CLI of this kind pays),
printed as ratios.  Goal: both ratios <= 2; heavy libraries (statsmodels, scipy,
matplotlib, dask, pandas) load only when a command that needs them runs.

    python bench/bench_startup.py [--runs N]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

GOAL_RATIO = 2.0


def _bionic() -> list[str]:
    """The installed console script next to this interpreter (else on PATH, else the module)."""
    script = Path(sys.executable).with_name("bionic")
    if script.is_file():
        return [str(script)]
    found = shutil.which("bionic")
    return [found] if found else [sys.executable, "-m", "bionic.app"]


def median_seconds(argv: list[str], runs: int) -> float:
    """Median wall time of `runs` runs of argv (one warm-up run first: file cache, .pyc)."""
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15)
    args = parser.parse_args()
    bare = median_seconds([sys.executable, "-c", "import typer, rich, pydantic, yaml"], args.runs)
    results = {
        "bionic --version": median_seconds([*_bionic(), "--version"], args.runs),
        "bionic --help": median_seconds([*_bionic(), "--help"], args.runs),
    }
    print(f"bare import typer+rich+pydantic+yaml: median {bare * 1e3:.0f} ms over {args.runs} runs")
    worst = 0.0
    for name, seconds in results.items():
        ratio = seconds / bare
        worst = max(worst, ratio)
        print(f"{name:18s}: median {seconds * 1e3:.0f} ms, ratio {ratio:.2f} (goal <= {GOAL_RATIO:g})")
    print(f"start-up ratio (worst): {worst:.2f} -> {'ok' if worst <= GOAL_RATIO else 'ABOVE GOAL'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
