"""The next design region after an optimum on the edge (rsm/next_region.py, workflows/next_region.py):
the shift, the physical limit found by the study's own validators, and a written study file that
`load_study` accepts and that names its own folder."""

from __future__ import annotations

from pathlib import Path

import pytest

from bionic.rsm.next_region import FactorRange, corners, next_region
from bionic.study import load_study
from bionic.workflows.next_region import NEXT_REGION_YAML, plan_next_region, write_next_region

D = FactorRange("D", "plate.bump_diameter_mm", 2.0, 4.0)
S = FactorRange("S", "plate.bump_spacing_mm", 1.0, 3.0)


def test_an_edge_factor_moves_half_its_range_towards_the_edge_and_the_others_stay() -> None:
    region = next_region([D, S], {"D": "low"}, lambda corners: "")
    assert [(f.low, f.high) for f in region.factors] == [(1.0, 3.0), (1.0, 3.0)]
    (move,) = region.moves
    assert (move.factor, move.side, move.new, move.unit) == ("D", "low", (1.0, 3.0), "mm")
    assert move.describe() == "D 2-4 -> 1-3 mm"
    both = next_region([D, S], {"D": "low", "S": "high"}, lambda corners: "")
    assert [(f.low, f.high) for f in both.factors] == [(1.0, 3.0), (2.0, 4.0)]


def test_a_refused_corner_halves_the_step_and_a_factor_at_its_limit_stays() -> None:
    def above_1p2_mm(points) -> str:
        low = min(p["plate.bump_diameter_mm"] for p in points)
        return "" if low > 1.2 else f"bump_diameter_mm = {low:g}: too small"

    region = next_region([D, S], {"D": "low"}, above_1p2_mm)
    (move,) = region.moves
    assert move.new == (1.5, 3.5) and "too small" in move.limited_by  # 1.0 refused, half step taken
    # from 1.25 every step (1, 0.5, 0.25, 0.125, 0.0625 mm) lands at or below 1.2: it stays
    stuck = next_region([FactorRange("D", "plate.bump_diameter_mm", 1.25, 3.25), S], {"D": "low"}, above_1p2_mm)
    assert not stuck.moved and "physical limit" in stuck.moves[0].describe()


def test_every_corner_is_checked() -> None:
    assert len(corners([D, S])) == 4
    assert {(c["plate.bump_diameter_mm"], c["plate.bump_spacing_mm"]) for c in corners([D, S])} == {
        (2.0, 1.0),
        (2.0, 3.0),
        (4.0, 1.0),
        (4.0, 3.0),
    }


def test_the_study_validators_set_the_physical_limit() -> None:
    """A flattening of 0.9 mm needs D > 1.8 mm at every corner: D 2-4 at its low edge cannot move
    by the full 1 mm (D 1 refused by the study's own rule), only as far as the validator allows."""
    study = load_study(None, profile="quick", overrides=["plate.bump_flattening_mm=0.9"])
    (move,) = plan_next_region(study, {"D": "low"}).moves
    assert move.moved and move.new[0] > 1.8 and "bump_flattening_mm" in move.limited_by


def test_the_written_file_is_a_study_that_loads_with_its_own_name(tmp_path: Path) -> None:
    study = load_study(None, profile="quick")
    optimum = {"on_edge": True, "edge": {"D": "low", "S": "high"}, "x": {"D": 2.0, "S": 3.0}}
    written = write_next_region(study, optimum, tmp_path)
    assert written is not None and written.path == tmp_path / NEXT_REGION_YAML
    follow_up = load_study(written.path)
    assert follow_up.name == f"{study.name}-next"
    assert [(f.low, f.high) for f in follow_up.design.factors] == [(1.0, 3.0), (2.0, 4.0)]
    assert follow_up.profile == "quick"
    assert "bionic study" in written.path.read_text().splitlines()[3]


@pytest.mark.parametrize("optimum", [{"on_edge": False, "edge": {}}, {"on_edge": True, "edge": {}}])
def test_an_interior_optimum_writes_nothing(tmp_path: Path, optimum) -> None:
    assert write_next_region(load_study(None, profile="quick"), optimum, tmp_path) is None
    assert not (tmp_path / NEXT_REGION_YAML).exists()
