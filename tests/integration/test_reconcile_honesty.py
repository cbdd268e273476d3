"""Honesty tests of `bionic reconcile` out of its own family (issue 13).

Hidden "measured" data the workflow is not told about; the truth lives here only:

(a) analytic beam theory, not the simulator: a hollow tube; a solid stalk with Timoshenko shear;
(b) the simulator itself at another discretisation (4 strands) and placement seed (3), a hidden
    hollow section;
(c) an effect outside the library: the modulus falls with the stalk diameter (9 conditions);
(d) two effects at once (analytic hollow tube with Timoshenko shear);
and a small measured confusion matrix on the cached candidate runs.

The reconcile's runs (base, candidates) are shared with tests/integration/test_reconcile.py
through the session's shared run workspace (tests/conftest.py `shared_runs`), so only the
re-simulations and the few new conditions cost engine time.  Each case prints its cost.
"""

from __future__ import annotations

import itertools
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bionic.engine.executors import LocalExecutor
from bionic.reconcile.confusion import Design, Trial, confusion_matrix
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
NINE = [
    {"span_mm": span, "stalk_diameter_mm": d, "sample_length_mm": span + 20.0}
    for span, d in itertools.product([30.0, 50.0, 70.0], [4.0, 5.0, 6.0])
]
BENDING = ["hollow_section", "hollow_modulus", "shear_compliance", "indentation"]
# beam theory of the study's bonded chain: E = k_n a, G = k_t a (docs/stalk-model.md)
E_PA = 2.592e12 * 1e-3
G_PA = 2.5e12 * 1e-3


@pytest.fixture(scope="module")
def session(engine, shared_runs: Path) -> Session:
    return Session(
        load_study(None, profile="quick"),
        shared_runs,
        engine,
        LocalExecutor(engine, workers=2, progress=False),
        progress=False,
    )


def beam_modulus_Pa(d_mm: float, span_mm: float, wall_mm: float | None = None, shear_GA_factor: float = 1.0) -> float:
    """Eq. (2) modulus on the solid I of a Timoshenko beam: a solid rod or a tube of wall w,
    E = k_n a, shear stiffness shear_GA_factor x G A (G = k_t a; < 1: softer in shear)."""
    d, span = d_mm * 1e-3, span_mm * 1e-3
    inner = d - 2 * wall_mm * 1e-3 if wall_mm else 0.0
    i_solid = math.pi * d**4 / 64
    i_tube = math.pi * (d**4 - inner**4) / 64
    area = math.pi * (d**2 - inner**2) / 4
    compliance = span**3 / (48 * E_PA * i_tube) + span / (4 * shear_GA_factor * G_PA * area)
    return span**3 / (48 * i_solid * compliance)


def _write(tmp: Path, name: str, conditions: list[dict], values: np.ndarray, seed: int) -> Path:
    rng = np.random.default_rng(seed)
    noisy = values * (1 + NOISE * rng.standard_normal(len(values)))
    frame = pd.DataFrame([{"kind": "bending", "id": f"m{i + 1}", **c} for i, c in enumerate(conditions)])
    frame["bending_modulus_Pa"] = noisy
    frame["u_bending_modulus_Pa"] = NOISE * values
    path = tmp / f"{name}.csv"
    frame.to_csv(path, index=False)
    return path


def _run(session: Session, measured: Path, out: Path, max_effects: int = 2) -> dict:
    started = time.time()
    p = reconcile(session, measured, ReconcileOptions(out_dir=out, effects=BENDING, max_effects=max_effects)).payload()
    g0, g1 = p["gap_before"], p["gap_after"]
    print(
        f"\n[{measured.stem}] verdict {p['verdict']}: {p['words']}\n"
        f"  before chi2/dof {g0['chi2_per_dof']:.3g}, max|z| {g0['max_abs_z']:.3g}; after "
        + (f"chi2/dof {g1['chi2_per_dof']:.3g}, max|z| {g1['max_abs_z']:.3g}, p {g1['p_value']:.3g}" if g1 else "-")
        + f"\n  engine runs executed {p['engine_runs']['executed']}, reused {p['engine_runs']['reused_from_cache']}, "
        f"wall {time.time() - started:.1f} s"
    )
    return p


def _named_consistently(p: dict) -> None:
    """The verdict matches the re-simulated numbers."""
    if p["verdict"] == "effect":
        assert p["significance_after"]["significant"] is False
        assert not any(prm["at_bound"] for prm in p["parameters"])
    if p["verdict"] in ("partly explained",):
        assert p["significance_after"]["significant"] is True


# ---------------------------------------------------------------------------- (a) analytic
def test_analytic_hollow_tube(session: Session, tmp_path: Path) -> None:
    values = np.array([beam_modulus_Pa(c["stalk_diameter_mm"], c["span_mm"], wall_mm=0.8) for c in CONDITIONS])
    p = _run(session, _write(tmp_path, "analytic_hollow", CONDITIONS, values, 11), tmp_path / "out")
    _named_consistently(p)
    assert p["verdict"] == "effect", p["verdict_reasons"]
    assert p["effects"] == ["hollow_section"]
    w = p["parameter"]
    assert abs(w["value"] - 0.8) <= 3 * w["se"] + 0.04, w


def test_analytic_timoshenko(session: Session, tmp_path: Path) -> None:
    """Shear stiffness 0.144 x the model's (kappa G = 0.36 GPa): 18 % lower modulus at d 6 / L 30."""
    values = np.array(
        [beam_modulus_Pa(c["stalk_diameter_mm"], c["span_mm"], shear_GA_factor=0.144) for c in CONDITIONS]
    )
    p = _run(session, _write(tmp_path, "analytic_timoshenko", CONDITIONS, values, 12), tmp_path / "out")
    _named_consistently(p)
    assert p["parameters"] and p["parameters"][0]["effect"] == "shear_compliance", p["words"]
    assert p["verdict"] in ("effect", "partly explained", "prior edge"), p["verdict_reasons"]
    assert p["gap_after"]["chi2"] < 0.2 * p["gap_before"]["chi2"]


# ---------------------------------------------------------------------------- (b) other discretisation
def test_simulator_at_another_discretisation_and_seed(engine, session: Session, tmp_path: Path) -> None:
    other = Session(
        load_study(None, profile="quick", overrides=["stalk.strands=4"]),
        session.workspace,
        engine,
        LocalExecutor(engine, workers=2, progress=False),
        progress=False,
    )
    frame, _ = synthetic_measurements(
        other,
        Synthetic(
            "bending", "bending_modulus_Pa", CONDITIONS, "hollow_section", 0.8, noise_rel=NOISE, rng_seed=13, sim_seed=3
        ),
    )
    path = tmp_path / "other_discretisation.csv"
    frame.to_csv(path, index=False)
    # one effect: whether it closes the gap is the question here (the second step is tested in (d))
    p = _run(session, path, tmp_path / "out", max_effects=1)
    _named_consistently(p)
    assert p["parameters"] and p["parameters"][0]["effect"] == "hollow_section"
    assert p["verdict"] in ("effect", "partly explained"), p["verdict_reasons"]


# ---------------------------------------------------------------------------- (c) outside the library
def test_effect_outside_the_library(session: Session, tmp_path: Path) -> None:
    """The modulus falls with the stalk diameter as (d / 5 mm)^-0.3: no library effect has that shape."""
    values = np.array(
        [beam_modulus_Pa(c["stalk_diameter_mm"], c["span_mm"]) * (c["stalk_diameter_mm"] / 5.0) ** -0.3 for c in NINE]
    )
    # one step: a second library effect cannot have this signature either (the forward selection is
    # tested in (d); on the full run docs/reconcile.md shows step 2 finds nothing)
    p = _run(session, _write(tmp_path, "outside_library", NINE, values, 14), tmp_path / "out", max_effects=1)
    _named_consistently(p)
    assert p["verdict"] not in ("effect", "prior edge"), p["words"]
    assert p["verdict"] in ("unexplained", "partly explained")
    (law,) = [d for d in p["discrepancy"]["base"] if d["response"] == "bending_modulus_Pa"]
    chosen = law["chosen"]
    assert chosen is not None and chosen["condition"] == "stalk_diameter_mm", law["words"]
    assert chosen["law"] == "power"
    # the exponent: -0.3 within 3 se plus the model-form error of the chain (0.3 %)
    assert abs(chosen["exponent"] + 0.3) <= 3 * chosen["exponent_se"] + 0.03, chosen
    assert "stalk_diameter_mm" in p["words"]


# ---------------------------------------------------------------------------- (d) two effects
def test_two_effects_at_once(session: Session, tmp_path: Path) -> None:
    """A hollow tube (w 0.8 mm) that is also soft in shear (0.144 x): both found, or the second reported."""
    values = np.array(
        [beam_modulus_Pa(c["stalk_diameter_mm"], c["span_mm"], wall_mm=0.8, shear_GA_factor=0.144) for c in CONDITIONS]
    )
    p = _run(session, _write(tmp_path, "two_effects", CONDITIONS, values, 15), tmp_path / "out")
    _named_consistently(p)
    found = [prm["effect"] for prm in p["parameters"]]
    assert found and found[0] in ("hollow_section", "shear_compliance")
    if sorted(found) == ["hollow_section", "shear_compliance"]:
        assert p["verdict"] in ("effect", "partly explained", "prior edge")
        if p["verdict"] == "effect":  # both found and the gap closed: the wall near the hidden 0.8 mm
            wall = next(prm for prm in p["parameters"] if prm["effect"] == "hollow_section")
            assert abs(wall["value"] - 0.8) <= 0.05, wall
    else:
        assert p["verdict"] in ("partly explained", "unexplained") and p["significance_after"]["significant"]


# ---------------------------------------------------------------------------- confusion matrix (small)
def test_confusion_matrix_small(session: Session) -> None:
    """20 noisy replicates per truth at 1 % noise on the cached runs: each effect named correctly in
    most sets, the null rarely named (the full table: bench/reconcile_confusion.py)."""
    truths = {
        None: None,
        "hollow_section": 0.8,
        "hollow_modulus": 0.6,
        "shear_compliance": 0.25 * 2.5e12,
        "indentation": 5.0e7,
    }
    table, costs = confusion_matrix(
        session,
        Design("bending", ["bending_modulus_Pa"], CONDITIONS),
        Trial(truths, [NOISE], 20, rng_seed=3, effects=BENDING),
    )
    print("\n" + table.to_string() + f"\n{costs}")
    by = table.set_index("truth")
    assert by.loc["none (null)", "no missing effect"] >= 0.85
    for name in ("hollow_section", "hollow_modulus", "shear_compliance", "indentation"):
        assert by.loc[name, "correct"] >= 0.7, table.to_string()
        assert by.loc[name, "wrong"] <= 0.15, table.to_string()
