"""Designs in coded units and their scaling (bionic.doe), checked against textbook formulas and
the defining properties of each design (orthogonality, rotatability, levels)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from engine_stand_in import version_only_binary
from pyDOE3 import ccdesign

from bionic import doe
from bionic.errors import DesignError


# ------------------------------------------------------------------------------------ alpha
@pytest.mark.parametrize("k", [2, 3, 4, 5, 6])
def test_rotatable_alpha_is_fourth_root_of_factorial_runs(k: int) -> None:
    assert doe.ccd_alpha(k, "rotatable", 3) == pytest.approx((2**k) ** 0.25, rel=1e-15)


@pytest.mark.parametrize("k", [2, 3, 4, 5])
def test_pydoe3_rotatable_alpha_matches_textbook(k: int) -> None:
    """pyDOE3's own CCD uses the same rotatable alpha (we build on its blocks)."""
    design = ccdesign(k, center=(0, 0), alpha="rotatable", face="ccc")
    assert np.max(np.abs(design)) == pytest.approx((2**k) ** 0.25, rel=1e-12)


def test_textbook_alpha_values() -> None:
    """Tabulated values (Montgomery, DAE; Myers & Montgomery, RSM): rotatable k=2 1.414,
    k=3 1.682, k=4 2.000; orthogonal with one centre point k=2 1.000, k=3 1.215."""
    assert doe.ccd_alpha(2, "rotatable") == pytest.approx(1.414, abs=5e-4)
    assert doe.ccd_alpha(3, "rotatable") == pytest.approx(1.682, abs=5e-4)
    assert doe.ccd_alpha(4, "rotatable") == pytest.approx(2.000, abs=5e-4)
    assert doe.ccd_alpha(2, "orthogonal", 1) == pytest.approx(1.000, abs=5e-4)
    assert doe.ccd_alpha(3, "orthogonal", 1) == pytest.approx(1.215, abs=5e-4)
    assert doe.ccd_alpha(2, "face", 5) == 1.0


@pytest.mark.parametrize("k", [2, 3, 4])
@pytest.mark.parametrize("n0", [1, 2, 5, 6])
def test_orthogonal_alpha_formula_and_property(k: int, n0: int) -> None:
    """alpha = ((sqrt(F+T) - sqrt(F))^2 F / 4)^(1/4), T = 2k + n0; and with it the centred
    pure-quadratic columns of the design are mutually orthogonal (the defining property)."""
    f, t = 2**k, 2 * k + n0
    expected = ((math.sqrt(f + t) - math.sqrt(f)) ** 2 * f / 4) ** 0.25
    assert doe.ccd_alpha(k, "orthogonal", n0) == pytest.approx(expected, rel=1e-14)
    design = doe.central_composite(k, "orthogonal", n0)
    squares = design**2 - (design**2).mean(axis=0)
    gram = squares.T @ squares
    off = gram[~np.eye(k, dtype=bool)]
    assert np.max(np.abs(off)) < 1e-10 * np.max(np.abs(gram))


def test_pydoe3_orthogonal_alpha_is_for_blocking_not_quadratic_orthogonality() -> None:
    """Why bionic computes the orthogonal alpha itself: pyDOE3's 'orthogonal' alpha is the
    orthogonal-blocking formula and does not make the quadratic columns orthogonal."""
    k, nco, nao = 2, 4, 2  # pyDOE3 takes centre points per block (factorial block, axial block)
    design = ccdesign(k, center=(nco, nao), alpha="orthogonal", face="ccc")
    axial = design[np.sum(design != 0, axis=1) == 1]
    theirs = float(np.max(np.abs(axial)))
    na, nf = 2 * k, 2**k
    assert theirs == pytest.approx(math.sqrt(k * (1 + nao / na) / (1 + nco / nf)), rel=1e-12)
    squares = design**2 - (design**2).mean(axis=0)
    assert abs(squares[:, 0] @ squares[:, 1]) > 0.1
    ours = doe.central_composite(k, "orthogonal", nco + nao)
    assert theirs != pytest.approx(doe.ccd_alpha(k, "orthogonal", nco + nao), rel=1e-2)
    ours_sq = ours**2 - (ours**2).mean(axis=0)
    assert abs(ours_sq[:, 0] @ ours_sq[:, 1]) < 1e-12


@pytest.mark.parametrize("k", [2, 3])
def test_rotatable_design_has_prediction_variance_depending_on_radius_only(k: int) -> None:
    """Rotatable: Var(y_hat(x)) of the quadratic model is the same at every point of a sphere."""
    design = doe.central_composite(k, "rotatable", 3)

    def row(x: np.ndarray) -> np.ndarray:
        parts = [1.0, *x, *(x[i] * x[j] for i, j in itertools.combinations(range(k), 2)), *(x**2)]
        return np.asarray(parts)

    X = np.array([row(x) for x in design])
    inv = np.linalg.inv(X.T @ X)
    rng = np.random.default_rng(0)
    for radius in (0.5, 1.0, 1.3):
        dirs = rng.normal(size=(20, k))
        pts = radius * dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
        var = np.array([row(p) @ inv @ row(p) for p in pts])
        assert np.ptp(var) < 1e-10 * var.mean()


# ------------------------------------------------------------------------------- CCD layout
def test_face_ccd_two_factors_is_papers_14_run_design_in_standard_order() -> None:
    design = doe.central_composite(2, "face", 6)
    expected = np.array([[-1, -1], [1, -1], [-1, 1], [1, 1], [-1, 0], [1, 0], [0, -1], [0, 1]] + [[0, 0]] * 6)
    np.testing.assert_array_equal(design, expected)
    for j in range(2):
        assert sorted(set(design[:, j])) == [-1.0, 0.0, 1.0]  # 3 levels per factor (paper 2.3)
    assert doe.ccd_point_types(2, 6) == ["factorial"] * 4 + ["axial"] * 4 + ["center"] * 6


@pytest.mark.parametrize("variant", doe.CCD_VARIANTS)
@pytest.mark.parametrize("k", [2, 3, 4])
def test_ccd_run_count_and_blocks(variant: str, k: int) -> None:
    n0 = 3
    design = doe.central_composite(k, variant, n0)
    assert design.shape == (2**k + 2 * k + n0, k)
    alpha = doe.ccd_alpha(k, variant, n0)
    factorial, axial, centre = design[: 2**k], design[2**k : 2**k + 2 * k], design[2**k + 2 * k :]
    scale = 1 / alpha if variant == "inscribed" else 1.0
    np.testing.assert_allclose(np.abs(factorial), scale)
    assert len({tuple(r) for r in factorial}) == 2**k
    reach = 1.0 if variant == "inscribed" else alpha
    for i in range(k):  # axial pairs in order -x_i, +x_i
        np.testing.assert_allclose(axial[2 * i], -reach * np.eye(k)[i], atol=1e-15)
        np.testing.assert_allclose(axial[2 * i + 1], reach * np.eye(k)[i], atol=1e-15)
    assert not np.any(centre)
    # Yates order: first factor changes fastest
    np.testing.assert_array_equal(np.sign(factorial[:, 0]), np.tile([-1, 1], 2 ** (k - 1)))


def test_inscribed_ccd_stays_inside_the_unit_box() -> None:
    design = doe.central_composite(3, "inscribed", 1)
    assert np.max(np.abs(design)) == pytest.approx(1.0)
    assert np.abs(design[0, 0]) == pytest.approx(1 / 8**0.25)


@pytest.mark.parametrize(
    "bad",
    [
        lambda: doe.central_composite(1, "face", 1),
        lambda: doe.central_composite(2, "spherical", 1),
        lambda: doe.central_composite(2, "face", -1),
        lambda: doe.ccd_alpha(2.5, "face", 1),  # type: ignore[arg-type]
        lambda: doe.box_behnken(2, 1),
        lambda: doe.full_factorial([1, 3]),
        lambda: doe.full_factorial([]),
    ],
)
def test_bad_design_requests_are_design_errors(bad) -> None:
    with pytest.raises(DesignError):
        bad()


def test_bad_variant_message_names_allowed_values() -> None:
    with pytest.raises(DesignError, match="allowed are face, rotatable, orthogonal, inscribed"):
        doe.central_composite(2, "spherical", 1)


# ------------------------------------------------------------------ Box-Behnken / factorial
@pytest.mark.parametrize("k,edges", [(3, 12), (4, 24), (5, 40)])
def test_box_behnken_points_are_edge_midpoints(k: int, edges: int) -> None:
    design = doe.box_behnken(k, 3)
    assert design.shape == (edges + 3, k)
    body = design[:edges]
    assert set(np.unique(body)) == {-1.0, 0.0, 1.0}
    assert np.all(np.sum(body != 0, axis=1) == 2)  # each run varies exactly two factors
    assert len({tuple(r) for r in body}) == edges
    assert not np.any(design[edges:])


def test_full_factorial_levels_equally_spaced_in_yates_order() -> None:
    design = doe.full_factorial([2, 3])
    expected = np.array([[-1, -1], [1, -1], [-1, 0], [1, 0], [-1, 1], [1, 1]], dtype=float)
    np.testing.assert_array_equal(design, expected)
    four = doe.full_factorial([4])
    np.testing.assert_allclose(four[:, 0], [-1, -1 / 3, 1 / 3, 1])


def test_build_design_full_factorial_counts_centre_runs() -> None:
    coded, types = doe.build_design("full-factorial", 2, center_points=3, levels=3)
    assert len(coded) == 9 + 2  # the 3x3 grid has one centre; two more replicate it
    assert types.count("center") == 3


# ------------------------------------------------------------------------------- scaling
def test_to_natural_and_back_vectorised_over_columns() -> None:
    low, high = [2.0, 1.0, -5.0], [4.0, 3.0, 5.0]
    coded = doe.central_composite(3, "rotatable", 2)
    natural = doe.to_natural(coded, low, high)
    np.testing.assert_allclose(natural[-1], [3.0, 2.0, 0.0])  # centre
    np.testing.assert_allclose(natural[0], [2.0, 1.0, -5.0])  # (-1, -1, -1)
    np.testing.assert_allclose(natural[7], [4.0, 3.0, 5.0])  # (+1, +1, +1)
    np.testing.assert_allclose(natural[8, 0], 3.0 - doe.ccd_alpha(3, "rotatable"), rtol=1e-14)
    np.testing.assert_allclose(doe.to_coded(natural, low, high), coded, atol=1e-14)


def test_scaling_scalars_and_single_factor() -> None:
    assert doe.to_natural(0.5, 2.0, 4.0) == pytest.approx(3.5)
    assert doe.to_coded(2.0, 2.0, 4.0) == pytest.approx(-1.0)
    np.testing.assert_allclose(doe.to_coded([2.0, 3.0, 4.0], 2.0, 4.0), [-1, 0, 1])


@pytest.mark.parametrize(
    "low,high,match",
    [
        ([2.0], [2.0], "low must be finite and below high"),
        ([3.0, 1.0], [2.0, 3.0], "factor 0: low = 3, high = 2"),
        ([1.0, 1.0], [2.0], "give one pair per factor"),
    ],
)
def test_scaling_bad_ranges(low, high, match) -> None:
    with pytest.raises(DesignError, match=match):
        doe.to_natural(np.zeros((2, len(low))), low, high)


def test_scaling_column_mismatch() -> None:
    with pytest.raises(DesignError, match="3 columns, ranges are given for 2 factors"):
        doe.to_natural(np.zeros((4, 3)), [0, 0], [1, 1])


def test_design_table_paper_default() -> None:
    factors = [doe.Factor("D", 2.0, 4.0, "plate.bump_diameter_mm"), doe.Factor("S", 1.0, 3.0, "plate.bump_spacing_mm")]
    table = doe.design_table(factors, "ccd", variant="face", center_points=6)
    assert list(table.columns) == ["std_order", "point_type", "coded_D", "coded_S", "D", "S"]
    assert len(table) == 14
    assert sorted(table["D"].unique()) == [2.0, 3.0, 4.0]
    assert sorted(table["S"].unique()) == [1.0, 2.0, 3.0]
    assert (table["point_type"] == "center").sum() == 6
    with pytest.raises(DesignError, match="unique"):
        doe.design_table([factors[0], factors[0]])


# ------------------------------------------------------------------- the design workflow
# No engine here: a stand-in executor marks prepared folders done, and the metrics come from
# each folder's params.json through a known formula, so the table plumbing (one validated study
# per point, seeds, baseline, results.csv) is checked exactly.  The real engine runs the same
# machinery in tests/integration/test_doe_machinery.py and test_doe_sliding.py.
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import pandas as pd  # noqa: E402

from bionic.engine.profile import EngineProfile  # noqa: E402
from bionic.engine.run import PARAMS, RunOutcome  # noqa: E402
from bionic.errors import DataError, StudyError  # noqa: E402
from bionic.kinds.base import RunKind  # noqa: E402
from bionic.kinds.probe import probe_spec  # noqa: E402
from bionic.session import Session  # noqa: E402
from bionic.study import load_study  # noqa: E402
from bionic.workflows import doe as doe_flow  # noqa: E402


class _MarkDone:
    """Stand-in executor: every folder counts as run; records what it was asked to run."""

    def __init__(self) -> None:
        self.calls: list[list[Path]] = []

    def run(self, folders, *, force=False, label="runs", accept=None):
        self.calls.append(list(folders))
        return [RunOutcome(Path(f), "x", "done") for f in folders]


def _session(tmp_path: Path, overrides: list[str] | None = None) -> Session:
    study = load_study(profile="quick", overrides=overrides or [])
    profile = EngineProfile(binary=version_only_binary(tmp_path))
    return Session(study, tmp_path / "runs", profile, _MarkDone(), progress=False)


def _fake_spec(study, seed: int):
    spec = probe_spec()
    spec.params.update(
        {
            "D_mm": study.plate.bump_diameter_mm,
            "S_mm": study.plate.bump_spacing_mm,
            "smooth": study.plate.kind == "smooth",
            "seed_value": seed,
        }
    )
    return spec


def _fake_metrics(folder: Path) -> dict[str, float]:
    p = json.loads((folder / PARAMS).read_text())["params"]
    force = 0.5 if p["smooth"] else 0.2 + 0.02 * (p["D_mm"] - 3) ** 2 + 0.03 * p["S_mm"]
    value = force + 1e-4 * p["seed_value"]  # one contact patch: the per-patch force (the design response) is the total
    return {
        "normal_force_total_mean_N": value,
        "normal_force_per_patch_mean_N": value,
        "contacts_mean": 3.0,
        "note": "text",
    }


class _FakeKind(RunKind):
    """A design kind over the probe deck whose metrics come from the run's params (no engine)."""

    name = "probe"

    def __init__(self, spec=_fake_spec) -> None:
        super().__init__()
        self._spec = spec

    def spec(self, study, seed=0):
        return self._spec(study, seed)

    def read(self, folder, *, write=True):
        return _fake_metrics(Path(folder))


FAKE = _FakeKind()


def test_plan_design_default_study_is_14_runs_plus_baseline() -> None:
    table = doe_flow.plan_design(load_study(profile="quick"))
    assert len(table) == 15
    design, base = doe_flow.split_baseline(table)
    assert len(design) == 14 and len(base) == 1
    assert list(design["seed"]) == list(range(1, 15))  # centre replicates differ by seed
    assert base["plate_kind"].iloc[0] == "smooth"
    assert set(design["D"]) == {2.0, 3.0, 4.0} and set(design["S"]) == {1.0, 2.0, 3.0}


def test_adding_centre_points_keeps_earlier_seeds(tmp_path: Path) -> None:
    few = doe_flow.plan_design(load_study(overrides=["design.center_points=1"]))
    many = doe_flow.plan_design(load_study(overrides=["design.center_points=3"]))
    a, b = doe_flow.split_baseline(few)[0], doe_flow.split_baseline(many)[0]
    pd.testing.assert_frame_equal(a, b.iloc[: len(a)])


def test_run_doe_writes_results_with_every_column(tmp_path: Path) -> None:
    session = _session(tmp_path, ["design.center_points=2"])
    result = doe_flow.run_doe(session, FAKE)
    table = pd.read_csv(result.files["results"])
    assert len(table) == 4 + 4 + 2 + 1
    for column in (
        "run",
        "std_order",
        "point_type",
        "plate_kind",
        "seed",
        "coded_D",
        "coded_S",
        "D",
        "S",
        "normal_force_total_mean_N",
        "contacts_mean",
        "run_folder",
        "status",
    ):
        assert column in table.columns, column
    assert "note" not in table.columns  # only numeric metrics become columns
    design = table[table.point_type != "baseline"]
    expected = 0.2 + 0.02 * (design.D - 3) ** 2 + 0.03 * design.S + 1e-4 * design.seed
    np.testing.assert_allclose(design.normal_force_total_mean_N, expected, rtol=1e-12)
    assert result.baseline_value() == pytest.approx(0.5 + 1e-4 * 1)
    assert len(set(table.run_folder)) == len(table)  # the centre replicates are distinct runs
    assert all(Path(f).is_relative_to(session.workspace.resolve()) for f in table.run_folder)
    summary = json.loads(result.files["summary"].read_text())
    assert summary["design_runs"] == 10 and summary["baseline"] == pytest.approx(0.5001)


def test_the_baseline_starts_first_and_results_keep_the_table_order(tmp_path: Path) -> None:
    """The costliest run (smooth baseline, last row) is handed to the executor first; the
    results still list the runs in the design's order, each with its own folder's metrics."""
    session = _session(tmp_path, ["design.center_points=1"])
    result = doe_flow.run_doe(session, FAKE)
    table = pd.read_csv(result.files["results"])
    (submitted,) = session.executor.calls
    baseline_folder = Path(table.loc[table.point_type == "baseline", "run_folder"].iloc[0])
    assert submitted[0] == baseline_folder and table.point_type.iloc[-1] == "baseline"
    assert [str(f) for f in submitted[1:]] == list(table.run_folder.iloc[:-1])
    assert list(table.run) == list(range(1, len(table) + 1))
    for _, row in table.iterrows():  # each row's metrics come from its own folder
        assert row.normal_force_total_mean_N == pytest.approx(
            _fake_metrics(Path(row.run_folder))["normal_force_total_mean_N"]
        )
    assert doe_flow.execution_order(pd.DataFrame({"x": [1, 2]})) == [0, 1]  # no point_type: table order


def test_run_doe_refuses_a_response_the_runs_do_not_have(tmp_path: Path) -> None:
    session = _session(tmp_path, ["design.center_points=1", "design.response=wear_depth_m"])
    with pytest.raises(DataError, match=r"design.response = 'wear_depth_m': not a metric of the runs \(metrics: "):
        doe_flow.run_doe(session, FAKE)
    assert not (session.study_dir / doe_flow.RESULTS_CSV).exists()  # nothing half-written


def test_design_point_outside_the_valid_study_names_the_point(tmp_path: Path) -> None:
    session = _session(
        tmp_path,
        [
            "plate.spacing_mode=pitch",
            "plate.bump_spacing_mm=4",
            "design.factors.1.low=2.5",
            "design.factors.1.high=5",
            "design.factors.0.high=3.5",
        ],
    )
    with pytest.raises(StudyError, match=r"design run 2 \(D = 3.5, S = 2.5\): .*bump_spacing_mm"):
        doe_flow.run_doe(session, FAKE)
    assert session.executor.calls == []  # no engine time spent on a design that cannot run


def test_factor_path_must_be_a_numeric_study_field(tmp_path: Path) -> None:
    with pytest.raises(StudyError, match=r"design.factors.0.path = 'plate.nothing': not a field of the study"):
        doe_flow.design_factors(load_study(overrides=["design.factors.0.path=plate.nothing"]))
    with pytest.raises(StudyError, match="not a numeric field"):
        doe_flow.design_factors(load_study(overrides=["design.factors.0.path=plate.kind"]))


def test_identical_runs_are_refused(tmp_path: Path) -> None:
    session = _session(tmp_path, ["design.center_points=2"])
    with pytest.raises(DataError, match="replicates must differ by seed"):
        doe_flow.run_doe(session, _FakeKind(lambda study, seed: _fake_spec(study, 0)))


def test_dry_run_writes_only_the_design(tmp_path: Path) -> None:
    session = _session(tmp_path)
    result = doe_flow.run_doe(session, dry_run=True)
    assert set(result.files) == {"design"} and result.files["design"].is_file()
    assert session.executor.calls == []


def test_design_section_validation() -> None:
    with pytest.raises(StudyError, match="design.factors: names"):
        load_study(overrides=["design.factors.1.name=D"])
    with pytest.raises(StudyError, match="Box-Behnken design needs 3 to 10 factors"):
        load_study(overrides=["design.kind=box-behnken"])
    with pytest.raises(StudyError, match="design.target: goal 'target' needs a target value"):
        load_study(overrides=["design.goal=target"])
