"""`bionic wear-stages` (workflows/wear_stages.py) without an engine: a stand-in executor marks
folders done and the hand-made bumped run (tests/unit/synthetic_contacts.py) stands for every
stage's contact data, read with the stage folder's own set-up (so a worn stage's pressure law
reads the heights the loop wrote).  What can fail: the stage folders and their states, the
bookkeeping of the driving law's volumes, the CSV columns, resuming a stopped loop."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from engine_stand_in import version_only_binary
from synthetic_contacts import small_bumped_run

from bionic.engine.profile import EngineProfile
from bionic.engine.run import DONE, PARAMS, RunOutcome
from bionic.errors import EngineError
from bionic.kinds.base import CACHE_KEY, METRICS_FILE
from bionic.kinds.registry import get as kind_of
from bionic.metrics.mechanisms.contacts import ContactGeometry, RunContacts
from bionic.session import Session
from bionic.study import load_study
from bionic.study_files import BUMP_HEIGHTS_CSV, WEAR_STAGES_CSV
from bionic.workflows.wear_stages import STAGE_COLUMNS, WearStagesResult, run_wear_stages

STEADY_S = 6e-3


class _Executor:
    """Marks each new folder done with a current metrics.json (steady time only); a done folder is
    'cached'.  ``fail_at``: the n-th new folder fails once (a killed run)."""

    def __init__(self, fail_at: int | None = None) -> None:
        self.ran: list[Path] = []
        self.fail_at = fail_at

    def run(self, folders, *, force=False, label="runs", accept=None):
        out = []
        for folder in folders:
            if (folder / DONE).exists():
                out.append(RunOutcome(folder, "x", "cached"))
                continue
            if self.fail_at is not None and len(self.ran) + 1 == self.fail_at:
                self.fail_at = None
                out.append(RunOutcome(folder, "x", "failed", message="interrupted"))
                continue
            params = json.loads((folder / PARAMS).read_text())
            (folder / DONE).write_text(json.dumps({"hash": params["hash"], "outputs": {}, "wall_time_s": 1.0}))
            kind = kind_of(params["kind"])
            stamp = {
                "kind": kind.name,
                "version": kind.version,
                "done_sha256": hashlib.sha256((folder / DONE).read_bytes()).hexdigest(),
            }
            (folder / METRICS_FILE).write_text(json.dumps({"steady_time_s": STEADY_S, CACHE_KEY: stamp}))
            self.ran.append(folder)
            out.append(RunOutcome(folder, "x", "done"))
        return out


def _synthetic_contacts(folder: Path, metrics) -> RunContacts:
    """The hand-made run with the folder's plate state (none on an unworn plate); only its flat
    contacts on a smooth plate."""
    contacts, steps, setup, params = small_bumped_run()
    real = json.loads((folder / "sliding_setup.json").read_text())
    if "plate_state_height_left_m" in real:
        setup = {**setup, "plate_state_height_left_m": real["plate_state_height_left_m"]}
    if real["plate"]["plate_kind"] == "smooth":
        contacts = contacts[contacts["body"] == 0]
    geometry = ContactGeometry.from_run(setup, params, 2.5e-3)
    return RunContacts.build(contacts, steps, setup, geometry, float(metrics["steady_time_s"]))


def _session(tmp_path: Path, executor: _Executor, stages: int) -> Session:
    study = load_study(
        None,
        profile="quick",
        overrides=[
            "plate.bump_diameter_mm=2.975",
            "plate.bump_spacing_mm=1.0",
            "plate.representation=mesh",
            "plate.mesh_chord_tolerance_um=0",
            "plate.mesh_segments=8",
            f"wear.stages={stages}",
            "wear.stage_law=pressure_power",
            "wear.pressure_exponent=0.586",
            "wear.engagement_length_mm=0.1",
        ],
    )
    tmp_path.mkdir(parents=True, exist_ok=True)
    profile = EngineProfile(binary=version_only_binary(tmp_path))
    return Session(study, tmp_path / "ws", profile, executor, progress=False)


def test_three_stages_wear_the_touched_caps_and_book_every_volume(tmp_path: Path) -> None:
    """3 stages under the pressure law (m = 0.586): a smooth run + the ordinary bumped run + two
    wear_stage runs whose set-ups hold the state the previous stage left; only the touched bumps
    (2, 3) are worn; the driving law's summed stage volumes equal the worn volume (1e-9: the CSV
    keeps 10 digits) and its mass loss (1e-12); Archard (not pressure dependent) ends where one
    stage ends (1e-12) while the pressure law, on the flatter caps, ends higher; both CSVs have
    their columns and one row per bump."""
    from bionic.geometry.worn import PlateState

    executor = _Executor()
    result = run_wear_stages(_session(tmp_path, executor, 3), read_contacts=_synthetic_contacts)
    kinds = [json.loads((f / PARAMS).read_text())["kind"] for f in executor.ran]
    assert kinds == ["sliding", "sliding", "wear_stage", "wear_stage"]
    states = [PlateState.from_json((f / "plate_state.json").read_text()) for f in executor.ran[2:]]
    assert states[0].time_s == 600.0 and states[1].time_s > states[0].time_s
    assert all(h < states[0].height_left_m[2] for h in states[1].height_left_m[2:4])

    written = pd.read_csv(result.stages_csv)
    assert tuple(written.columns) == STAGE_COLUMNS and len(written) == 3 * 2 * 3
    assert np.allclose(written["mass_loss_mg"], result.table["mass_loss_mg"], rtol=1e-9, atol=0)
    table = result.table
    assert result.stages_csv.name == WEAR_STAGES_CSV and result.heights_csv.name == BUMP_HEIGHTS_CSV
    heights = pd.read_csv(result.heights_csv)
    assert len(heights) == 59 and heights.loc[heights["worn_depth_mm"] > 0, "bump"].tolist() == [2, 3]
    assert result.volume_gap < 1e-12

    bumped = table[(table["plate"] == "bumped") & (table["mechanism"] == "pressure_power")]
    assert bumped["drives_geometry"].all()
    worn_mm3 = float(np.pi / 3 * np.sum(heights["worn_depth_mm"] ** 2 * (3 * 1.4875 - heights["worn_depth_mm"])))
    assert bumped["bump_volume_mm3"].iloc[-1] == pytest.approx(worn_mm3, rel=1e-9)
    assert bumped["stage_volume_mm3"].sum() * 7850 * 1e-3 == pytest.approx(bumped["mass_loss_mg"].iloc[-1], rel=1e-12)

    single = run_wear_stages(_session(tmp_path / "one", _Executor(), 0), read_contacts=_synthetic_contacts).table
    assert single["stage"].max() == 1

    def end(t: pd.DataFrame, plate: str, mechanism: str) -> float:
        last = t[(t["plate"] == plate) & (t["mechanism"] == mechanism)]
        return float(last["mass_loss_mg"].iloc[-1])

    assert end(table, "bumped", "archard") == pytest.approx(end(single, "bumped", "archard"), rel=1e-12)
    assert end(table, "smooth", "pressure_power") == pytest.approx(end(single, "smooth", "pressure_power"), rel=1e-12)
    assert end(table, "bumped", "pressure_power") > 1.01 * end(single, "bumped", "pressure_power")


def test_a_stopped_loop_resumes_at_the_stage_it_stopped_in(tmp_path: Path) -> None:
    """The third new run (stage 2) fails: the loop stops, no CSV is written; the next invocation
    runs only stages 2 and 3 (the smooth run and stage 1 are cached) and writes the same table as
    an uninterrupted loop."""
    executor = _Executor(fail_at=3)
    with pytest.raises(EngineError):
        run_wear_stages(_session(tmp_path, executor, 3), read_contacts=_synthetic_contacts)
    assert len(executor.ran) == 2 and not list((tmp_path / "ws").rglob(WEAR_STAGES_CSV))
    again = _Executor()
    resumed = run_wear_stages(_session(tmp_path, again, 3), read_contacts=_synthetic_contacts)
    assert [json.loads((f / PARAMS).read_text())["kind"] for f in again.ran] == ["wear_stage", "wear_stage"]
    clean = run_wear_stages(_session(tmp_path / "clean", _Executor(), 3), read_contacts=_synthetic_contacts)
    assert resumed.table.drop(columns="run_folder").equals(clean.table.drop(columns="run_folder"))
    assert resumed.table["run_folder"].tolist() == clean.table["run_folder"].tolist()


def test_the_report_section_draws_mass_loss_against_time_from_the_csvs(tmp_path: Path) -> None:
    """The wear_stages section (report/sections/wear_stages.py) on the loop's two CSVs: done, the
    three figures are PNGs (mass loss, contact, bump map), both tables are copied and the
    end-of-test bumped/smooth ratio of every mechanism is its headline (the table's numbers,
    1e-12); without the CSVs it is 'missing' and names the command."""
    from test_report_workflow import study_of

    from bionic.report.sections import wear_stages as section
    from bionic.workflows.report import build_report

    result = run_wear_stages(_session(tmp_path, _Executor(), 3), read_contacts=_synthetic_contacts)
    study = study_of()
    study_dir = tmp_path / study.name
    study_dir.mkdir()
    for path in (result.stages_csv, result.heights_csv):
        (study_dir / path.name).write_bytes(path.read_bytes())
    report = build_report(study, study_dir, command_args="s.yaml", sections=(section.SECTION,))
    (built,) = report.sections
    assert built.status == "done"
    assert [i.name for i in built.items] == [
        section.PLOT,
        section.CONTACT_PLOT,
        WEAR_STAGES_CSV,
        section.MAP_PLOT,
        BUMP_HEIGHTS_CSV,
    ]
    for plot in (section.PLOT, section.CONTACT_PLOT, section.MAP_PLOT):
        assert (report.report_dir / plot).read_bytes().startswith(b"\x89PNG")
    end = result.table[result.table["stage"] == 3].set_index(["mechanism", "plate"])["mass_loss_mg"]
    for mechanism in ("archard", "pressure_power", "track_engagement"):
        expected = end[(mechanism, "bumped")] / end[(mechanism, "smooth")]
        assert report.headline[f"wear_stages_{mechanism}_ratio"] == pytest.approx(expected, rel=1e-9)
    empty = tmp_path / "empty" / study.name
    empty.mkdir(parents=True)
    (missing,) = build_report(study, empty, command_args="s.yaml", sections=(section.SECTION,)).sections
    assert missing.status == "missing" and "bionic wear-stages s.yaml" in missing.todo[0]


def test_the_stage_settings_are_off_by_default_and_out_of_the_study_key():
    """wear.stages 0 (one stage), first stage 600 s, Archard: the three fields are not in the
    study's identity at these values (the key of every earlier study stands); 4 stages change it."""
    from bionic.study.folder import _identity, study_key

    plain = load_study(None, profile="quick")
    assert (plain.wear.stages, plain.wear.stage_first_s, plain.wear.stage_law) == (0, 600.0, "archard")
    assert not {"stages", "stage_first_s", "stage_law"} & set(_identity(plain)["wear"])
    assert study_key(load_study(None, profile="quick", overrides=["wear.stages=4"])) != study_key(plain)
    assert study_key(load_study(None, profile="quick", overrides=["wear.stage_law=pressure_power"])) != study_key(plain)


def _end_mass_mg(tmp_path: Path, rule: str, stages: int, executor: _Executor | None = None) -> float:
    session = _session(tmp_path / f"{rule}-{stages}", executor or _Executor(), stages)
    session.study = session.study.with_values({"wear.stage_rule": rule})
    table = run_wear_stages(session, read_contacts=_synthetic_contacts).table
    rows = table[(table["plate"] == "bumped") & (table["mechanism"] == "pressure_power")]
    return float(rows["mass_loss_mg"].iloc[-1])


@pytest.mark.slow
def test_the_trapezoid_rule_converges_at_second_order_and_beats_the_start_rule(tmp_path: Path) -> None:
    """Under the pressure law (m = 0.586), whose rate grows as the caps flatten, the stage rule is an
    ODE integrator.  Against the 16-stage trapezoid as reference (measured: start 91.15 / 93.50,
    trapezoid 93.65 / 94.55, reference 94.74 mg at 4 / 8 stages): the trapezoid's error falls at
    least 3x per doubling (second order; ~5.8x measured), and at 4 and 8 stages it is under 40 % /
    30 % of the start rule's.  The trapezoid costs one run more: N stages = the unworn run + N
    end-plate runs (the next stage starts from the predicted plate's run)."""
    executor = _Executor()
    reference = _end_mass_mg(tmp_path, "trapezoid", 16)
    start4, start8 = (_end_mass_mg(tmp_path, "start", n) for n in (4, 8))
    trap4 = _end_mass_mg(tmp_path, "trapezoid", 4, executor)
    trap8 = _end_mass_mg(tmp_path, "trapezoid", 8)
    kinds = [json.loads((f / PARAMS).read_text())["kind"] for f in executor.ran]
    assert kinds == ["sliding", "sliding"] + ["wear_stage"] * 4  # smooth, unworn, 4 end plates
    error = {n: (abs(t - reference), abs(s - reference)) for n, t, s in ((4, trap4, start4), (8, trap8, start8))}
    assert error[4][0] >= 3 * error[8][0] > 0
    assert error[4][0] < 0.4 * error[4][1] and error[8][0] < 0.3 * error[8][1]
    assert start4 < start8 < reference and trap4 < trap8 < reference  # both approach from below


def test_the_stage_rule_stays_out_of_the_study_key() -> None:
    """`wear.stage_rule` at its default (start) changes no study key; trapezoid does."""
    from bionic.study.folder import study_key

    base = load_study(None, profile="quick")
    assert study_key(base.with_values({"wear.stage_rule": "start"})) == study_key(base)
    assert study_key(base.with_values({"wear.stage_rule": "trapezoid"})) != study_key(base)


def test_a_loop_at_another_seed_keeps_the_seed_0_tables(tmp_path: Path) -> None:
    """The seed is a run option, not part of the study's key, so both loops share a study folder:
    the seed-1 loop writes wear_stages_seed1.csv / bump_heights_seed1.csv beside the seed-0
    tables and leaves those byte for byte (before, it overwrote them without a word)."""
    first = run_wear_stages(_session(tmp_path, _Executor(), 2), read_contacts=_synthetic_contacts)
    before = first.stages_csv.read_bytes(), first.heights_csv.read_bytes()
    other = run_wear_stages(_session(tmp_path, _Executor(), 2), seed=1, read_contacts=_synthetic_contacts)
    assert other.stages_csv.parent == first.stages_csv.parent
    assert (other.stages_csv.name, other.heights_csv.name) == ("wear_stages_seed1.csv", "bump_heights_seed1.csv")
    assert (first.stages_csv.read_bytes(), first.heights_csv.read_bytes()) == before


@pytest.fixture(scope="module")
def checked_loop(tmp_path_factory: pytest.TempPathFactory) -> WearStagesResult:
    """A 4-stage loop with the stage-count check (it runs the 2-stage loop too), shared by the
    tests of the check and of its report."""
    folder = tmp_path_factory.mktemp("checked")
    return run_wear_stages(_session(folder, _Executor(), 4), read_contacts=_synthetic_contacts, check_stage_count=True)


def test_the_stage_count_check_compares_n_with_half_the_stages(tmp_path: Path, checked_loop: WearStagesResult) -> None:
    """`check_stage_count`: the loop runs at N = 4 and at N / 2 = 2 stages; per mechanism the
    convergence table holds both end-of-test bumped masses (equal to separate 2- and 4-stage loops,
    1e-12), their change, and converged = |change| <= 2 %; the CSV is written beside the stage
    table, and every mechanism outside the tolerance gets one warning naming it and wear.stages.
    A one-stage study cannot be checked: refused in one line naming wear.stages."""
    from bionic.errors import StudyError
    from bionic.study_files import WEAR_STAGES_CONVERGENCE_CSV
    from bionic.workflows.wear_stages import CONVERGENCE_COLUMNS, STAGE_COUNT_TOLERANCE

    checked = run_wear_stages(
        _session(tmp_path / "c", _Executor(), 4), read_contacts=_synthetic_contacts, check_stage_count=True
    )
    alone = {
        n: run_wear_stages(_session(tmp_path / f"n{n}", _Executor(), n), read_contacts=_synthetic_contacts).table
        for n in (2, 4)
    }
    table = checked.convergence
    assert table is not None and tuple(table.columns) == CONVERGENCE_COLUMNS
    assert set(table["mechanism"]) == {"archard", "pressure_power", "track_engagement"}
    for row in table.itertuples(index=False):
        for n, column in ((2, row.mass_loss_half_mg), (4, row.mass_loss_mg)):
            end = alone[n][(alone[n]["plate"] == "bumped") & (alone[n]["mechanism"] == row.mechanism)]
            assert column == pytest.approx(float(end["mass_loss_mg"].iloc[-1]), rel=1e-12)
        assert row.change == pytest.approx(row.mass_loss_mg / row.mass_loss_half_mg - 1, rel=1e-12)
        assert row.converged == (abs(row.change) <= STAGE_COUNT_TOLERANCE)
    assert checked.convergence_csv is not None and checked.convergence_csv.name == WEAR_STAGES_CONVERGENCE_CSV
    assert checked.convergence_csv.parent == checked.stages_csv.parent
    assert len(pd.read_csv(checked.convergence_csv)) == 3
    off = table[~table["converged"]]
    # the synthetic pressure law moves +5 % from 2 to 4 trapezoid stages (docs/wear-evolving.md)
    assert "pressure_power" in set(off["mechanism"]) and "archard" not in set(off["mechanism"])
    warnings = checked.stage_count_warnings()
    assert len(warnings) == len(off) and all("wear.stages" in w for w in warnings)
    assert [w.split(": ")[1].split(" moves")[0] for w in warnings] == off["mechanism"].tolist()
    assert checked.stage_count_converged == off.empty
    with pytest.raises(StudyError, match=r"wear.stages = 1: .*>= 2"):
        run_wear_stages(
            _session(tmp_path / "one", _Executor(), 1), read_contacts=_synthetic_contacts, check_stage_count=True
        )


def test_the_report_says_whether_the_stage_count_was_checked_and_converged(
    tmp_path: Path, checked_loop: WearStagesResult
) -> None:
    """Without wear_stages_convergence.csv the section says the stage count was not checked; with
    it the table is copied, `wear_stages_count_converged` is in the headline, and a mechanism
    outside 2 % is a to-do line naming it and wear.stages, not a note."""
    from test_report_workflow import study_of

    from bionic.report.sections import wear_stages as section
    from bionic.study_files import WEAR_STAGES_CONVERGENCE_CSV
    from bionic.workflows.report import build_report

    result = run_wear_stages(
        _session(tmp_path, _Executor(), 4), read_contacts=_synthetic_contacts, check_stage_count=True
    )
    study = study_of()
    study_dir = tmp_path / study.name
    study_dir.mkdir()
    for path in (result.stages_csv, result.heights_csv):
        (study_dir / path.name).write_bytes(path.read_bytes())
    (unchecked,) = build_report(study, study_dir, command_args="s.yaml", sections=(section.SECTION,)).sections
    assert any("not checked" in note for note in unchecked.notes)
    assert result.convergence_csv is not None
    (study_dir / WEAR_STAGES_CONVERGENCE_CSV).write_bytes(result.convergence_csv.read_bytes())
    report = build_report(study, study_dir, command_args="s.yaml", sections=(section.SECTION,))
    (built,) = report.sections
    assert WEAR_STAGES_CONVERGENCE_CSV in [i.name for i in built.items]
    assert report.headline["wear_stages_count_converged"] is False
    (todo,) = [t for t in built.todo if t.startswith("Stage count not converged")]
    assert "pressure_power" in todo and "wear.stages" in todo
    assert any(note.startswith("archard:") and "stages" in note for note in built.notes)
