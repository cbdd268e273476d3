"""What the CLI pays to start: the app loads no rich, and planning the default design (a finished
study's `bionic doe` rerun) never imports pyDOE3, whose package import loads scipy.stats (~2 s);
the CCD blocks built without it are pyDOE3's."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pyDOE3 import bbdesign, ff2n
from pyDOE3.doe_star import star

import bionic
from bionic import doe

SOURCE = str(Path(bionic.__file__).resolve().parent.parent)


def _loaded_after(code: str, modules: tuple[str, ...]) -> list[str]:
    probe = f"import sys\n{code}\nprint(','.join(m for m in {modules!r} if m in sys.modules))"
    env = {**os.environ, "PYTHONPATH": SOURCE}
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, env=env, timeout=120, check=True
    )
    return [m for m in out.stdout.strip().split(",") if m]


def test_planning_the_default_design_does_not_import_pydoe3() -> None:
    code = (
        "from bionic.study import load_study\nfrom bionic.workflows.doe import plan_design\n"
        "assert len(plan_design(load_study(None, profile='quick'))) == 15"
    )
    assert _loaded_after(code, ("pyDOE3",)) == []


def test_other_designs_still_come_from_pydoe3() -> None:
    assert _loaded_after("from bionic.doe import box_behnken\nbox_behnken(3)", ("pyDOE3",)) == ["pyDOE3"]
    assert np.array_equal(doe.box_behnken(4, 2), bbdesign(4, center=2))


def test_importing_the_app_loads_no_rich() -> None:
    assert _loaded_after("import bionic.app", ("rich", "pyDOE3", "numpy")) == []


def test_a_bad_study_fails_before_the_session_and_workflow_imports(tmp_path: Path) -> None:
    """`bend`, `simulate`, `doe`, `calibrate` and `hertz` on a study over a limit answer with the
    one-line error (exit 2) having loaded neither pandas nor the executors (~0.85 CPU-s a command)."""
    over = "['--profile', 'quick', '--set', 'stalk.slice_spacing_mm=1e-6']"  # 3e8 spheres: over max_spheres
    code = (
        "from bionic.app import main\n"
        f"codes = [main([c, *{over}, '--workspace', {str(tmp_path)!r}]) for c in "
        "('bend', 'simulate', 'doe', 'calibrate', 'hertz')]\n"
        "assert codes == [2] * 5, codes"
    )
    assert _loaded_after(code, ("pandas", "bionic.engine.executors", "bionic.session")) == []


@pytest.mark.parametrize("k", range(1, 11))
def test_ccd_blocks_equal_pydoe3s(k: int) -> None:
    assert np.array_equal(doe._factorial_2level(k), ff2n(k)[:, ::-1])
    assert np.array_equal(doe._star_unit(k), star(k, alpha="faced")[0])
    assert doe._factorial_2level(k).dtype == np.float64 and doe._factorial_2level(k)[0].tolist() == [-1.0] * k
