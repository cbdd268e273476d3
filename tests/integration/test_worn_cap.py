"""A stalk sphere pressed on one bump cap, unworn or worn flat, with the real engine
(kinds/wear_press.py): its force against indentation vs Hertz (docs/wear-evolving.md)."""

from __future__ import annotations

from pathlib import Path

import pytest

from bionic.engine.profile import EngineProfile
from bionic.engine.run import execute_folder, prepare_run
from bionic.kinds.wear_press import KIND, CapPress, press_spec
from bionic.study import load_study

R = 2.975e-3 / 2


def _press(engine: EngineProfile, workspace: Path, worn_m: float, rep: str, offset_m: float = 0.0) -> dict:
    study = load_study(None, overrides=["plate.bump_diameter_mm=2.975"])
    folder = prepare_run(press_spec(CapPress.of(study, R - worn_m, rep, offset_m=offset_m)), workspace, "t", engine)
    assert execute_folder(folder, engine).status == "done"
    return KIND.read(folder)


def test_a_worn_plateau_meshed_gives_the_exact_sphere_on_plane_hertz_force(engine: EngineProfile, workspace: Path):
    """Worn 0.25 mm (plateau radius 0.83 mm, the paper plate's end-of-test range): pressed 20 um at
    its centre and 0.45 mm off it (contact inside the plateau), the mesh's force follows
    F = 4/3 E* sqrt(r) d^1.5 within 1 % at every sample (measured +0.2 %, the press's damping);
    the unworn cap's mesh at its apex is 29 % stiff (a facet is a plane to the engine: R* = r, not
    r R / (r + R)), the fixed sphere exact (1 %)."""
    for offset in (0.0, 0.45e-3):
        m = _press(engine, workspace, 0.25e-3, "mesh", offset)
        assert 0.99 < m["force_ratio_min"] and m["force_ratio_max"] < 1.01, m
    sphere = _press(engine, workspace, 0.0, "spheres")
    assert 0.99 < sphere["force_ratio_min"] and sphere["force_ratio_max"] < 1.01, sphere
    apex = _press(engine, workspace, 0.0, "mesh")
    assert apex["force_ratio_mean"] == pytest.approx((1 + 1e-3 / R) ** 0.5, rel=0.01)
