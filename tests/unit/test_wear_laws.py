"""The wear-law registry (bionic.metrics.mechanisms): a new wear law is one module's worth of code.

A load-power law defined here, dV = K/H Fn (Fn / 1 N)^(n-1) ds on the continuum patches (n = 1 is
Archard), is registered without touching any package module; its response curve then appears in a
run's metrics, its columns in design.wear_response's allowed values, the labels and the report's
mechanism table, and the study-parameter machinery reads it back from the curve."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from pydantic import ValidationError
from synthetic_contacts import small_bumped_run

from bionic.metrics import mechanisms as mech
from bionic.metrics.mechanisms import registry
from bionic.metrics.mechanisms.contacts import RunContacts
from bionic.metrics.mechanisms.laws import pressure_power as pp
from bionic.report import labels
from bionic.report import plates as pl
from bionic.study.design import DesignSection, wear_responses

LOAD_EXPONENT = registry.Parameter(
    field="load_exponent",
    symbol="n",
    unit="",
    low=0.5,
    high=3.0,
    neutral=1.0,
    grid=(0.5, 1.0, 1.5, 2.0),
    token="n",
    setup_key="load_exponent",
)


def load_power_mg(run: RunContacts, n: float, K: float | None = None) -> float:
    """K/H sum_patches F (F / 1 N)^(n-1) v dt, scaled to the test."""
    p = run.patches
    force = p["force_N"].to_numpy()
    volume = run.coefficient(K) / run.H_Pa * np.sum(force * force ** (n - 1.0) * p["slip_m_per_s"].to_numpy())
    return run.to_mg(float(volume) * run.sample_dt_s)


def load_power_metrics(run: RunContacts, values: Mapping[str, float]) -> dict[str, float]:
    return {"wear_load_power_mass_loss_mg": load_power_mg(run, values["load_exponent"])}


LOAD_POWER = registry.WearLaw(
    name="load_power",
    title="load power law dV = K/H F^n ds",
    label="Mass loss, load power law (study's n)",
    spread_pct=5.0,
    parameter=LOAD_EXPONENT,
    study_column="wear_load_power_mass_loss_mg",
    curve_label="Mass loss, load power law",
    curve=load_power_mg,
    study_metrics=load_power_metrics,
)


@pytest.fixture
def load_power() -> Iterator[registry.WearLaw]:
    registry.register(LOAD_POWER)
    try:
        yield LOAD_POWER
    finally:
        registry.unregister(LOAD_POWER.name)


def test_a_law_defined_outside_the_package_gets_its_columns_in_the_run_metrics(load_power) -> None:
    """Its curve at every grid value and its study column are metrics of the run; at n = 1 it is
    the built-in Archard patch wear (1e-12), at n = 2 the hand sum K/H sum F^2 v dt (1e-12)."""
    contacts, steps, setup, params = small_bumped_run()
    metrics = mech.run_mechanism_metrics(contacts, steps, setup, params, steady_time_s=6e-3)
    curve = {n: metrics[f"wear_load_power_n{registry.token(n)}_mass_loss_mg"] for n in LOAD_EXPONENT.grid}
    assert set(load_power.curve_columns()) <= set(metrics) and "wear_load_power_n1p5_mass_loss_mg" in metrics
    archard = mech.mechanism_metrics(
        mech.RunContacts.build(contacts, steps, setup, mech.ContactGeometry.from_run(setup, params, 2.5e-3), 6e-3),
        {"pressure_exponent": 0.5},
        names=["archard"],
    )
    assert curve[1.0] == pytest.approx(archard["wear_archard_patch_mass_loss_mg"], rel=1e-12)
    steady = contacts[contacts["step"].isin(steps)]
    by_patch = steady.groupby(["step", "body"]).agg(f=("fn_N", "sum"), v=("slip_m_per_s", "mean"))
    by_patch = by_patch[by_patch.index.get_level_values("body") > 0]
    flat = steady[steady["body"] == 0].groupby("step")["fn_N"].sum()  # the 4 slices: one stretch per sample
    hand = 1e-5 / 1.6e9 * (np.sum(by_patch["f"] ** 2 * by_patch["v"]) + np.sum(flat**2 * 0.2)) * 1e-3
    assert curve[2.0] == pytest.approx(hand / 6e-3 * 240 * 3600 * 7850 * 1e6, rel=1e-12)
    assert metrics["wear_load_power_mass_loss_mg"] == pytest.approx(curve[2.0], rel=1e-12)
    assert metrics["wear_load_exponent"] == 2.0
    assert "wear_pressure_power_mass_loss_mg" not in metrics  # only the named law's study column


def test_a_registered_law_is_an_allowed_wear_response_with_labels_and_a_report_entry(load_power) -> None:
    column = "wear_load_power_n1p5_mass_loss_mg"
    with pytest.raises(ValidationError, match="wear_load_power_n"):
        DesignSection(wear_response="wear_load_power_n9_mass_loss_mg")  # not on the grid
    assert DesignSection(wear_response=column).wear_response == column
    assert {column, "wear_load_power_mass_loss_mg"} <= set(wear_responses())
    assert "wear_load_power_n{0p5,1,1p5,2}_mass_loss_mg" in registry.wear_responses_text()
    assert labels.label(column) == "Mass loss, load power law n = 1.5 (mg)"
    assert labels.label("wear_load_power_mass_loss_mg") == "Mass loss, load power law (study's n) (mg)"
    curve = pl.mechanism_of(column)
    assert (curve.key, curve.parameter, curve.name, curve.flagged) == (
        "load_power",
        "n = 1.5",
        "load power law dV = K/H F^n ds",
        False,
    )
    assert pl.mechanism_of("wear_load_power_mass_loss_mg", load_exponent=2.0).parameter == "n = 2 (wear.load_exponent)"
    # the study-parameter mass loss is read back from the curve (log-linear), rescaled to the study's K
    stored = {f"wear_load_power_n{registry.token(n)}_mass_loss_mg": 3.0 * math.exp(n) for n in LOAD_EXPONENT.grid}
    stored.update(archard_K=1e-5, hardness_Pa=1.6e9)
    wear = SimpleNamespace(mechanisms=("load_power",), load_exponent=1.25, archard_K=2e-5, hardness_Pa=1.6e9)
    assert mech.study_mechanism_mass_loss_mg(stored, wear) == pytest.approx(2 * 3.0 * math.exp(1.25), rel=1e-12)


def test_unregistered_the_law_is_gone_again() -> None:
    assert "load_power" not in {w.name for w in registry.laws()}
    with pytest.raises(ValidationError, match="allowed are none, mass_loss_mg"):
        DesignSection(wear_response="wear_load_power_n1p5_mass_loss_mg")


def test_every_curve_law_is_archard_at_its_neutral_parameter() -> None:
    """The registry's `neutral` is where each law reduces to plain Archard (the same mass loss as the
    archard law's patch sum, 1e-9): what keeps a K calibrated with Archard meaningful.  A calibrated
    curve (the run-in) is Archard at the K that gives the smooth plate the paper's rate."""
    contacts, steps, setup, params = small_bumped_run()
    run = RunContacts.build(contacts, steps, setup, mech.ContactGeometry.from_run(setup, params, 2.5e-3), 6e-3)
    archard = mech.mechanism_metrics(run, {}, names=["archard"])["wear_archard_patch_mass_loss_mg"]
    curve_laws = registry.curve_laws()
    assert {w.name for w in curve_laws} == {"pressure_power", "pressure_power_run_in", "track_engagement"}
    assert [w.name for w in curve_laws if w.calibrated_curve] == ["pressure_power_run_in"]
    for w in curve_laws:
        assert w.parameter is not None and w.curve is not None
        expected = archard
        if w.calibrated_curve:
            rate_mg = registry.PAPER_SMOOTH_MG * run.duration_s / (registry.PAPER_TEST_HOURS * 3600.0)
            expected = archard * rate_mg / pp.smooth_plate_mass_mg(run, 1.0)
        assert w.curve(run, w.parameter.neutral * w.parameter.si_scale) == pytest.approx(expected, rel=1e-9), w.name
        other = max(w.parameter.grid, key=lambda v: abs(v - w.parameter.neutral))  # the farthest grid value
        assert w.curve(run, other * w.parameter.si_scale) != pytest.approx(archard, rel=1e-3), w.name


def _fresh(code: str) -> str:
    env = {**os.environ, "PYTHONPATH": str(Path(mech.__file__).resolve().parents[3])}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120, check=True)
    return out.stdout.strip()


def test_the_built_in_laws_are_the_package_modules_and_their_columns() -> None:
    """By name, also when a law module is imported before anything asked the registry (a fresh
    interpreter: the order must not depend on which module was imported first)."""
    names = [w.name for w in registry.laws()]
    assert names == ["archard", "pressure_power", "pressure_power_run_in", "track_engagement"]
    first = (
        "from bionic.metrics.mechanisms.laws import track_engagement; "
        "from bionic.metrics.mechanisms import registry; print(','.join(w.name for w in registry.laws()))"
    )
    assert _fresh(first) == ",".join(names)
    assert registry.curve_column("track_engagement", 0.03) == "wear_track_engagement_l0p03_mass_loss_mg"
    assert registry.study_columns() == (
        "wear_pressure_power_mass_loss_mg",
        "wear_pressure_power_run_in_mass_loss_mg",
        "wear_track_engagement_mass_loss_mg",
    )
    with pytest.raises(ValueError, match="unknown wear mechanism 'plain'; known: archard, pressure_power"):
        registry.law("plain")


def test_the_schema_side_of_the_registry_loads_no_numeric_library() -> None:
    """Loading a study (which validates design.wear_response against every law) imports neither
    numpy, pandas nor scipy: the laws' arithmetic imports them only when it runs."""
    assert (
        _fresh(
            "import sys; from bionic.study import load_study; load_study(None); "
            "from bionic.metrics.mechanisms import registry; registry.laws(); "
            "print(','.join(x for x in ('numpy', 'pandas', 'scipy') if x in sys.modules))"
        )
        == ""
    )
