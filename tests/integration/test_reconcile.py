"""`bionic reconcile` against the real simulator (issue #5).

Honesty tests: measured data made by the real LIGGGHTS bending simulation with one effect
switched on (the workflow is not told which) plus 1 % Gaussian noise of stated size; a null data
set (the base model at another placement seed, plus noise); the paper's own hollow-stalk case.
All data sets share the six bending conditions (spans 30/50/70 mm x diameters 4/6 mm, samples
span + 20 mm long) and one workspace, so the base and candidate runs are simulated once.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import pandas as pd
import pytest

from bionic.app import main
from bionic.commands.envelope import flatten
from bionic.engine.executors import LocalExecutor
from bionic.reconcile.synthetic import Synthetic, synthetic_measurements
from bionic.reconcile.workflow import ReconcileOptions, reconcile
from bionic.session import Session
from bionic.study import load_study

pytestmark = pytest.mark.engine

NOISE = 0.01
CONDITIONS = [
    {"span_mm": span, "stalk_diameter_mm": d, "sample_length_mm": span + 20.0}
    for span, d in itertools.product([30.0, 50.0, 70.0], [4.0, 6.0])
]
K_T0 = 2.5e12


@pytest.fixture(scope="module")
def workspace_dir(shared_runs: Path) -> Path:
    """The session's shared run workspace (tests/conftest.py): the base and candidate runs are
    simulated once for every reconcile engine test, whichever xdist worker asks first."""
    return shared_runs


@pytest.fixture(scope="module")
def session(engine, workspace_dir: Path) -> Session:
    return Session(
        load_study(None, profile="quick"),
        workspace_dir,
        engine,
        LocalExecutor(engine, workers=2, progress=False),
        progress=False,
    )


def _measured(
    session: Session, tmp: Path, name: str, effect: str | None, theta: float | None, sim_seed: int = 0
) -> Path:
    frame, _ = synthetic_measurements(
        session,
        Synthetic(
            "bending", "bending_modulus_Pa", CONDITIONS, effect, theta, noise_rel=NOISE, rng_seed=7, sim_seed=sim_seed
        ),
    )
    path = tmp / f"{name}.csv"
    frame.to_csv(path, index=False)
    return path


@pytest.mark.parametrize(
    "effect, theta",
    [
        ("hollow_section", 0.8),  # wall 0.8 mm
        ("shear_compliance", 0.25 * K_T0),  # a quarter of the bond's tangential stiffness
        ("indentation", 5.0e7),  # crosshead deflection, stalk contact modulus 50 MPa
    ],
)
def test_hidden_effect_is_named_and_the_gap_shrinks(
    session: Session, tmp_path: Path, effect: str, theta: float
) -> None:
    measured = _measured(session, tmp_path, effect, effect, theta)
    result = reconcile(session, measured, ReconcileOptions(out_dir=tmp_path / "out"))
    p = result.payload()
    assert p["verdict"] == "effect", p["decision"]["reasons"]
    assert p["effect"] == effect
    fitted = p["parameter"]
    # the fitted parameter: within 3 standard errors plus 5 % (interpolation) of the hidden value
    assert abs(fitted["value"] - theta) <= 3 * fitted["se"] + 0.05 * theta, fitted
    before = p["gap_before"]["per_response"]["bending_modulus_Pa"]
    after = p["gap_after"]["per_response"]["bending_modulus_Pa"]
    # the gap shrinks at least by half, or to the noise level (1 % of the value, +50 % for 6 samples)
    assert after["rmse"] <= 0.5 * before["rmse"] or after["rmse_relative"] <= 1.5 * NOISE
    assert p["gap_after"]["max_abs_z"] < p["gap_before"]["max_abs_z"]
    assert p["engine_runs"]["distinct_runs"] >= 12
    for key in ("json", "report", "plot", "rows", "candidates", "study"):
        assert Path(p["files"][key]).stat().st_size > 0
    written = load_study(p["files"]["study"], profile="quick")
    assert written.model_dump() != session.study.model_dump()
    rows = pd.read_csv(p["files"]["rows"])
    assert {"measured", "u", "base", "z_base", "after", "z_after"} <= set(rows.columns)
    assert result.words.startswith(p["candidates"][effect]["title"])


def test_null_data_give_no_missing_effect(session: Session, tmp_path: Path) -> None:
    """The base model at another placement seed (discretisation scatter ~0.3 %) plus 1 % noise."""
    measured = _measured(session, tmp_path, "null", None, None, sim_seed=1)
    p = reconcile(session, measured, ReconcileOptions(out_dir=tmp_path / "out")).payload()
    assert p["verdict"] == "no missing effect", p["decision"]["reasons"]
    assert p["significance"]["significant"] is False
    assert p["gap_after"] is None and p["new_study"] is None
    assert "study" not in p["files"]


def test_cli_json(session: Session, tmp_path: Path, workspace_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`bionic reconcile --json` prints one JSON object with the verdict and every output path (the
    runs are the cached ones of the tests above, or run now)."""
    measured = _measured(session, tmp_path, "cli", "hollow_section", 0.8)
    code = main(
        [
            "reconcile",
            "--measured",
            str(measured),
            "--profile",
            "quick",
            "--workspace",
            str(workspace_dir),
            "--workers",
            "2",
            "--effects",
            "hollow_section,shear_compliance",
            "--out",
            str(tmp_path / "cli"),
            "--json",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0
    payload = flatten(json.loads(out))
    assert payload["envelope_command"] == "reconcile" and payload["envelope_ok"] is True
    assert payload["verdict"] == "effect" and payload["effect"] == "hollow_section"
    assert set(payload["files"]) >= {"json", "report", "plot", "rows", "candidates", "study"}
    assert "hollow cross-section: wall thickness" in Path(payload["files"]["report"]).read_text()


# ---------------------------------------------------------------------------- the paper's case
def _paper_row(tmp: Path, modulus_Pa: float) -> Path:
    """The paper's one bending number (2.2): d = 5 mm; span and scatter are not reported, so the
    study's span (70 mm) and a stated 2 % standard uncertainty are assumptions."""
    path = tmp / "paper.csv"
    pd.DataFrame(
        [
            {
                "kind": "bending",
                "id": "paper",
                "stalk_diameter_mm": 5.0,
                "span_mm": 70.0,
                "bending_modulus_Pa": modulus_Pa,
                "u_bending_modulus_Pa": 0.02 * modulus_Pa,
            }
        ]
    ).to_csv(path, index=False)
    return path


def test_paper_case_measured_modulus_on_the_tube(engine, workspace_dir: Path, tmp_path: Path) -> None:
    """Measured 2.164 GPa (on the hollow stalk's I) against the solid model calibrated to 1.814 GPa:
    the workflow names the hollow section's moment-of-inertia correction and fits w = 0.915 mm
    (w/d = 0.183) within its uncertainty."""
    study = load_study(None, profile="quick", overrides=["stalk.bond.normal_stiffness_N_per_m3=1.814e12"])
    session = Session(study, workspace_dir, engine, LocalExecutor(engine, workers=2, progress=False), progress=False)
    p = reconcile(session, _paper_row(tmp_path, 2.164e9), ReconcileOptions(out_dir=tmp_path / "out")).payload()
    assert p["verdict"] == "effect", p["decision"]["reasons"]
    assert p["effect"] == "hollow_modulus"
    w, se = p["parameter"]["value"], p["parameter"]["se"]
    assert abs(w - 0.915) <= max(3 * se, 0.03), (w, se)
    base_model = p["gap_before"]["per_response"]["bending_modulus_Pa"]
    assert abs(base_model["bias_relative"]) == pytest.approx(1 - 1.814 / 2.164, abs=0.01)
    assert p["gap_after"]["per_response"]["bending_modulus_Pa"]["rmse_relative"] < 0.01
    # the solid stalk made hollow with the same wall material goes the wrong way: no help
    assert p["candidates"]["hollow_section"]["p_value"] > 0.01


def test_paper_case_solid_model_with_the_wall_modulus(engine, workspace_dir: Path, tmp_path: Path) -> None:
    """The physical reading: a solid chain with the wall material's modulus (2.164 GPa, no I
    correction) against the stalk's measured flexural stiffness expressed on the solid I
    (1.814 GPa): the hollow cross-section candidate fits w = 0.915 mm.  One measurement at one
    span cannot tell a hollow section from shear or indentation compliance: the workflow must
    then say 'ambiguous' and name span as the separating condition (or name the hollow section)."""
    study = load_study(None, profile="quick", overrides=["stalk.bond.normal_stiffness_N_per_m3=2.164e12"])
    session = Session(study, workspace_dir, engine, LocalExecutor(engine, workers=2, progress=False), progress=False)
    p = reconcile(session, _paper_row(tmp_path, 1.814e9), ReconcileOptions(out_dir=tmp_path / "out")).payload()
    hollow = p["candidates"]["hollow_section"]
    assert abs(hollow["theta"] - 0.915) <= max(3 * hollow["theta_se"], 0.05), hollow
    assert p["verdict"] in ("effect", "ambiguous"), p["decision"]["reasons"]
    assert "hollow_section" in [p["best_candidate"], *p["tied"]]
    if p["verdict"] == "ambiguous":
        assert any("span_mm" in text for text in p["separating_conditions"].values())
