"""Golden run identities: the built-in quick study's engine runs keep their folders.

A run folder is named by `engine.run.run_hash` (params, rendered deck, input bytes, outputs, mesh
counts, engine version), so a refactor that changes any of them silently makes every finished
study rerun from scratch.  This test prepares (no engine) the RunSpecs of the quick study's runs
- the bending calibration design, the DOE's sliding runs (with a fixed calibrated stiffness, as
`calibration.calibrated_study` would set it), confirmation-like runs (seeds design.seed + 10000 +
i at the design centre), one sliding_grit and one sliding_pushed run, and a few set-up modes
(mesh plate, servo load, free rotation + cohesion + trajectory) - through `engine.run.prepare_run`,
the path the Runner takes, and compares each folder's name (hash), the sha256 of its deck and of
every input file it writes with `tests/golden/quick_study_runs.json`.

Regenerate (only when a change of identity is intended, and say so in the commit):

    BIONIC_REGEN_GOLDEN=1 PYTHONPATH=$PWD/cli .venv/bin/python -m pytest tests/unit/test_golden_runs.py
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from bionic.calibration import bond_stiffness_for
from bionic.engine.profile import EngineProfile
from bionic.engine.run import DECK, PARAMS, RunSpec, prepare_run, run_hash
from bionic.kinds import registry
from bionic.study import Study, load_study
from bionic.workflows import calibrate as calibrate_flow
from bionic.workflows import doe as doe_flow
from bionic.workflows.optimize import CONFIRM_SEED_OFFSET

GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "quick_study_runs.json"
REGEN = os.environ.get("BIONIC_REGEN_GOLDEN") == "1"
#: the stalk's calibrated stiffness the sliding runs use (a value `bionic calibrate` could write)
EI_N_M2, GA_N = 0.05, 400.0
#: the engine version in every identity (a stand-in binary prints it; the real one differs)
VERSION_LINE = "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, golden stand-in)"


def _quick() -> Study:
    return load_study(None, profile="quick")


def _calibrated(study: Study) -> Study:
    return study.with_values(bond_stiffness_for(study, EI_N_M2, GA_N))


def golden_jobs() -> dict[str, Callable[[], tuple[str, Study, int]]]:
    """Label -> (kind name, study, seed) of every run the golden file covers (built lazily)."""
    study = _quick()
    jobs: dict[str, Callable[[], tuple[str, Study, int]]] = {}
    calibration = calibrate_flow.plan_calibration(study)
    for _, row in calibration.iterrows():
        jobs[f"calibration-{int(row['run'])}"] = lambda r=row: (
            "bending",
            calibrate_flow.point_study(study, r[calibrate_flow.KN], r[calibrate_flow.KT]),
            int(r["seed"]),
        )
    base = _calibrated(study)
    factors = doe_flow.design_factors(study)
    for _, row in doe_flow.plan_design(study).iterrows():
        jobs[f"doe-{int(row['run'])}"] = lambda r=row: (
            "sliding",
            doe_flow.point_study(base, r, factors),
            int(r["seed"]),
        )
    for i in (1, 2):
        row = {
            "run": i,
            "point_type": "confirmation",
            "plate_kind": "bumped",
            "seed": study.design.seed + CONFIRM_SEED_OFFSET + i,
            **{f.name: (f.low + f.high) / 2 for f in factors},
        }
        jobs[f"confirm-{i}"] = lambda r=row: ("sliding", doe_flow.point_study(base, r, factors), int(r["seed"]))
    jobs["grit"] = lambda: ("sliding_grit", base, 3)
    jobs["pushed"] = lambda: ("sliding_pushed", base, 4)
    jobs["pushed-servo"] = lambda: ("sliding_pushed", base.with_values({"sliding.load_mode": "servo"}), 0)
    jobs["mesh"] = lambda: ("sliding", base.with_values({"plate.representation": "mesh"}), 0)
    jobs["servo"] = lambda: ("sliding", base.with_values({"sliding.load_mode": "servo"}), 0)
    jobs["displacement"] = lambda: ("sliding", base.with_values({"sliding.load_mode": "displacement"}), 0)
    jobs["rolling-cohesion-trajectory"] = lambda: (
        "sliding",
        base.with_values(
            {
                "sliding.sphere_rotation": "free",
                "sliding.cohesion_energy_density_J_per_m3": 1.0e4,
                "sliding.trajectory_rate_Hz": 2000.0,
            }
        ),
        0,
    )
    return jobs


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def identity_of(spec: RunSpec, workspace: Path, profile: EngineProfile) -> dict[str, object]:
    """What a user sees of a prepared run: its folder name, its deck's and input files' sha256."""
    folder = prepare_run(spec, workspace, "golden", profile)
    return {
        "folder": folder.name,
        "deck_sha256": _sha((folder / DECK).read_bytes()),
        "inputs_sha256": {name: _sha((folder / name).read_bytes()) for name in sorted(spec.inputs)},
        "hash": json.loads((folder / PARAMS).read_text(encoding="utf-8"))["hash"],
    }


@pytest.fixture(scope="module")
def profile(tmp_path_factory: pytest.TempPathFactory) -> EngineProfile:
    path = tmp_path_factory.mktemp("engine") / "liggghts-version-only"
    path.write_text(f"#!{sys.executable}\nprint({VERSION_LINE!r})\n")
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return EngineProfile(binary=str(path))


def test_quick_study_runs_keep_their_folders_decks_and_inputs(tmp_path: Path, profile: EngineProfile) -> None:
    jobs = golden_jobs()
    got = {}
    for label, job in jobs.items():
        kind_name, study, seed = job()
        got[label] = {
            "kind": kind_name,
            "seed": seed,
            **identity_of(registry.get(kind_name).spec(study, seed), tmp_path / "runs", profile),
        }
    if REGEN:
        GOLDEN.parent.mkdir(parents=True, exist_ok=True)
        GOLDEN.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    expected = json.loads(GOLDEN.read_text(encoding="utf-8"))
    assert sorted(got) == sorted(expected)
    assert sum(1 for label in got if label.startswith("doe-")) >= 15  # the whole quick design
    changed = {
        label: [k for k in got[label] if got[label][k] != expected[label].get(k)]
        for label in got
        if got[label] != expected[label]
    }
    assert not changed, f"run identities changed (old run folders would not be found): {changed}"


@pytest.mark.parametrize("coretype", ["Prescott", "SkylakeX"])
def test_run_identity_does_not_depend_on_the_cpu_blas_kernel(coretype: str, tmp_path: Path) -> None:
    """The same study gets the same run folders on another CPU: OpenBLAS picks its kernel by CPU
    (OPENBLAS_CORETYPE forces one), which moved the last bits of the springs, the stable timestep
    and rotated coordinates, so every folder name changed with the machine (seen between two
    machines here: all 35 golden runs but one).  The model's constants and coordinates are now
    rounded far below physical precision (geometry.stalk.machine_independent)."""
    import subprocess

    labels = ["calibration-1", "doe-1", "pushed"]
    script = (
        "import json, sys; sys.path.insert(0, sys.argv[1]); import test_golden_runs as t\n"
        "from bionic.engine.run import run_hash; from bionic.kinds import registry\n"
        "jobs = t.golden_jobs(); out = {}\n"
        "for label in sys.argv[2:]:\n"
        "    kind, study, seed = jobs[label]()\n"
        "    spec = registry.get(kind).spec(study, seed); out[label] = run_hash(spec, spec.render(), 'v')\n"
        "print(json.dumps(out))\n"
    )
    env = {**os.environ, "OPENBLAS_CORETYPE": coretype}
    done = subprocess.run(
        [sys.executable, "-c", script, str(Path(__file__).parent), *labels],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    jobs = golden_jobs()
    here = {}
    for label in labels:
        kind_name, study, seed = jobs[label]()
        spec = registry.get(kind_name).spec(study, seed)
        here[label] = run_hash(spec, spec.render(), "v")
    assert json.loads(done.stdout.strip().splitlines()[-1]) == here
