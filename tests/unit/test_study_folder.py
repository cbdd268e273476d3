"""One study folder = one resolved study (bionic.study.folder): the sequence of issue 23 through
the real CLI without the engine (hertz and the report need none), the folder choice itself, the
step stamps' digests, and legacy folders from before study.json."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bionic.app import main
from bionic.commands.envelope import flatten
from bionic.errors import DataError
from bionic.study import load_study
from bionic.study.folder import (
    StoredStudy,
    choose_folder,
    find_folder,
    read_stored,
    runs_dir,
    study_key,
    variant_name,
)
from bionic.study_files import HERTZ_CSV, HERTZ_DIR, HERTZ_JSON, RESULTS_CSV, STUDY_JSON
from bionic.workflows import study as study_flow


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, (flatten(json.loads(out)) if out.strip().startswith("{") else {}), err


def _load_N(folder: Path) -> float:
    return float(json.loads((folder / HERTZ_DIR / HERTZ_JSON).read_text())["inputs"]["load_N"])


def _stored(folder: Path) -> StoredStudy:
    stored = read_stored(folder)
    if stored is None:
        raise AssertionError(f"{folder}: no study.json")
    return stored


def test_the_key_ignores_only_what_cannot_change_a_result() -> None:
    quick = load_study(None, profile="quick")
    assert study_key(quick) == study_key(load_study(None, profile="quick", overrides=["description=x"]))
    assert study_key(quick) == study_key(load_study(None, profile="quick", overrides=["engine.workers=3"]))
    assert study_key(quick) != study_key(load_study(None, profile="quick", overrides=["hertz.load_N=1.0"]))
    assert study_key(quick) != study_key(load_study(None))  # another profile
    assert variant_name(quick) == f"paper-default-{study_key(quick)[:8]}"


def test_a_study_with_other_inputs_writes_to_its_own_folder(tmp_path: Path) -> None:
    ws = tmp_path / "ws"
    quick = load_study(None, profile="quick")
    first = choose_folder(ws, quick)
    assert first.folder == (ws / "paper-default").resolve() and first.note is None
    assert _stored(first.folder).key == study_key(quick)
    assert choose_folder(ws, quick).folder == first.folder  # the same inputs: the same folder, no note
    other = load_study(None, profile="quick", overrides=["hertz.load_N=1.0"])
    second = choose_folder(ws, other)
    assert second.folder == (ws / variant_name(other)).resolve()
    assert second.note is not None and "hertz.load_N 0.5 -> 1.0" in second.note and str(second.folder) in second.note
    found = find_folder(ws, other)
    assert found is not None and found.folder == second.folder
    # the variant's report finds the runs where every folder of this name keeps them
    (ws / "paper-default" / "sliding").mkdir()
    assert runs_dir(second.folder) == (ws / "paper-default").resolve()
    assert runs_dir(first.folder) == first.folder


def test_a_legacy_folder_is_never_written_into_but_still_read(tmp_path: Path) -> None:
    """A folder from before study.json (inputs unknown): every writer, even one of the profile it
    records, goes to its own folder (runs shared); `bionic report` still finds and reads it at the
    profile its doe.json records."""
    from bionic.study.folder import StudyOrigin
    from bionic.workflows.report import report_folder

    ws = tmp_path / "ws"
    legacy = ws / "paper-default"
    legacy.mkdir(parents=True)
    (legacy / RESULTS_CSV).write_text("run\n1\n")
    (legacy / "doe.json").write_text(json.dumps({"profile": "quick"}))
    (legacy / "sliding").mkdir()
    assert _stored(legacy).legacy and _stored(legacy).profile == "quick"
    reading = report_folder(ws, load_study(None), StudyOrigin())  # a plain `bionic report`
    assert reading.study_dir == legacy.resolve() and reading.study.profile == "quick"
    assert reading.study.sliding.strokes == 2 and "predates study.json" in reading.notes[0]
    assert report_folder(ws, quick := load_study(None, profile="quick"), StudyOrigin(None, "quick")).study == quick
    with pytest.raises(DataError, match="no study folder was made from these inputs"):  # its settings are unknown
        report_folder(
            ws,
            load_study(None, profile="quick", overrides=["hertz.load_N=2.0"]),
            StudyOrigin(None, "quick", ("hertz.load_N=2.0",)),
        )
    with pytest.raises(DataError):  # another profile than its records name
        report_folder(ws, load_study(None, profile="paper"), StudyOrigin(None, "paper"))
    written = choose_folder(ws, quick)
    assert written.folder == (ws / variant_name(quick)).resolve() and not (legacy / STUDY_JSON).exists()
    assert written.note is not None and "predates study.json" in written.note
    assert runs_dir(written.folder) == legacy.resolve()  # its runs are the legacy folder's
    # the plain report now reads the described folder, with its stored (quick) study
    again = report_folder(ws, load_study(None), StudyOrigin())
    assert again.study_dir == written.folder and again.study == quick


@pytest.mark.slow  # three reports (~10-20 s)
def test_the_mixed_parameter_sequence_of_issue_23_cannot_mix_a_folder(capsys, tmp_path: Path) -> None:
    """quick study -> plain report -> hertz with --set -> study: before, the --set hertz overwrote
    the quick folder's hertz.csv, `bionic study` then skipped hertz and report as up to date and a
    plain report said "standard". Now the --set goes to its own folder (one line on stderr), the
    quick folder keeps its 0.5 N, and a plain report states the quick profile and its caveat."""
    ws = str(tmp_path / "ws")
    base = tmp_path / "ws" / "paper-default"
    code, _, err = cli(capsys, "study", "--profile", "quick", "--workspace", ws, "--only", "hertz", "--json")
    assert code == 0, err
    assert json.loads((base / STUDY_JSON).read_text())["profile"] == "quick" and _load_N(base) == 0.5
    before = (base / HERTZ_DIR / HERTZ_CSV).read_bytes()

    code, report, err = cli(capsys, "report", "--workspace", ws, "--json")  # plain: no --profile
    assert code == 0, err
    assert report["profile"] == "quick"
    assert any("not converged" in w for w in report["warnings"])
    assert any("study.json" in w and "profile quick" in w for w in report["warnings"])
    html = (base / "report" / "report.html").read_text()
    assert "quick: " in html and "not converged" in html and "Profile standard" not in html

    code, out, err = cli(
        capsys, "hertz", "--profile", "quick", "--set", "hertz.load_N=1.0", "--workspace", ws, "--json"
    )
    assert code == 0, err
    variant = Path(out["files"]["csv"]).parent.parent
    assert variant != base and variant.name.startswith("paper-default-") and _load_N(variant) == 1.0
    assert f"writes to {variant}" in err and err.count("\n") == 1  # one line, on stderr
    assert out["warnings"] and "hertz.load_N 0.5 -> 1.0" in out["warnings"][0]
    assert (base / HERTZ_DIR / HERTZ_CSV).read_bytes() == before and _load_N(base) == 0.5

    code, again, err = cli(capsys, "study", "--profile", "quick", "--workspace", ws, "--only", "hertz", "--json")
    assert code == 0 and again["steps"]["hertz"]["status"] == "skipped"  # truly up to date: 0.5 N, untouched
    code, rep, err = cli(
        capsys, "report", "--profile", "quick", "--set", "hertz.load_N=1.0", "--workspace", ws, "--json"
    )
    assert code == 0 and Path(rep["report_dir"]).parent == variant.resolve()  # that study's own folder
    code, _, err = cli(capsys, "report", "--set", "hertz.load_N=2.0", "--workspace", ws)
    assert code != 0 and "no study folder was made from these inputs" in err and str(variant) in err


@pytest.mark.slow  # four hertz steps (~5-20 s)
def test_up_to_date_means_the_files_are_as_the_step_wrote_them(capsys, tmp_path: Path) -> None:
    """A step's file rewritten after its stamp (e.g. by a standalone command of an older bionic)
    makes the step run again; a stamp without digests (older bionic) is not trusted."""
    ws = str(tmp_path / "ws")
    base = tmp_path / "ws" / "paper-default"
    args = ("study", "--profile", "quick", "--workspace", ws, "--only", "hertz", "--json")
    assert cli(capsys, *args)[0] == 0
    csv = base / HERTZ_DIR / HERTZ_CSV
    csv.write_text(csv.read_text() + "\n")
    code, rerun, _ = cli(capsys, *args)
    assert code == 0 and rerun["steps"]["hertz"]["status"] == "ran"
    stamp_path = base / study_flow.STEPS_DIR / "hertz.json"
    stamp = json.loads(stamp_path.read_text())
    del stamp["digests"]
    stamp_path.write_text(json.dumps(stamp))
    assert flatten(json.loads(_run(capsys, args)))["steps"]["hertz"]["status"] == "ran"
    assert flatten(json.loads(_run(capsys, args)))["steps"]["hertz"]["status"] == "skipped"


def _run(capsys: pytest.CaptureFixture[str], args: tuple[str, ...]) -> str:
    assert main(list(args)) == 0
    return capsys.readouterr().out
