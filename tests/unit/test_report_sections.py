"""The report's sections as modules: a new section is one `SectionSpec` (here built in the test,
no other module edited) that shows in the page, writes its files and hands its facts to the front
page and `--json`; the built-in sections read no state of each other (any build order gives the
same sections)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from matplotlib.figure import Figure
from test_report_workflow import fake_run, study_of

from bionic.errors import DataError
from bionic.files import write_csv
from bionic.report import sources as src
from bionic.report.context import Context, Facts, Finding, SectionSpec
from bionic.report.html import Item, Section
from bionic.report.sections import SECTIONS
from bionic.workflows.report import build_report

EXTRA_CSV = "extra/loads.csv"


def _loads_figure(table: pd.DataFrame) -> Figure:
    fig = Figure(figsize=(3, 2))
    fig.add_subplot().plot(table["x_mm"], table["load_N"])
    return fig


def _build_extra(ctx: Context) -> tuple[Section, Facts]:
    s = Section("extra", "Extra: loads along the plate", ctx.cmd("bionic extra"))
    table = src.read_csv_file(ctx.study_dir / EXTRA_CSV)
    if table is None:
        s.todo.append(f"Not run yet: the loads. Produce with {ctx.cmd('bionic extra')}.")
        return s, Facts()
    s.items.append(Item(ctx.figure(_loads_figure, "extra_loads.png", table), "load along the plate"))
    s.items.append(Item(ctx.csv(table, "extra_loads.csv"), "the loads"))
    s.status = "done"
    peak = float(table["load_N"].max())
    return s, Facts(
        {"extra_peak_load_N": peak},
        (Finding("Extra loads", f"peak load {peak:g} N (extra section)", "a made-up caveat"),),
    )


EXTRA = SectionSpec("extra", "Extra", reads=(EXTRA_CSV,), uses=("optimum",), build=_build_extra)


def test_a_new_section_is_one_section_module(tmp_path: Path) -> None:
    study = study_of()
    study_dir = tmp_path / study.name
    (study_dir / "extra").mkdir(parents=True)
    write_csv(pd.DataFrame({"x_mm": [0.0, 1.0, 2.0], "load_N": [0.5, 2.5, 1.0]}), study_dir / EXTRA_CSV)
    result = build_report(study, study_dir, command_args="--workspace ws", sections=(*SECTIONS, EXTRA))
    assert [s.key for s in result.sections] == [*(spec.key for spec in SECTIONS), "extra"]
    extra = result.sections[-1]
    assert extra.status == "done" and [i.name for i in extra.items] == ["extra_loads.png", "extra_loads.csv"]
    assert (result.report_dir / "extra_loads.png").read_bytes().startswith(b"\x89PNG")
    assert pd.read_csv(result.report_dir / "extra_loads.csv")["load_N"].tolist() == [0.5, 2.5, 1.0]
    assert {"extra_loads.png", "extra_loads.csv"} <= set(result.files)
    assert result.headline["extra_peak_load_N"] == 2.5
    page = result.html.read_text()
    front = page[: page.index('id="paper"')]  # the front page comes before the first section
    assert "peak load 2.5 N (extra section)" in front and "a made-up caveat" in front
    assert 'id="extra"' in page and "Extra: loads along the plate" in page[page.index('id="paper"') :]
    # without its file the section says what makes it, with the report call's arguments
    (study_dir / EXTRA_CSV).unlink()
    missing = build_report(study, study_dir, command_args="--workspace ws", sections=(*SECTIONS, EXTRA)).sections[-1]
    assert missing.status == "missing" and missing.todo == [
        "Not run yet: the loads. Produce with bionic extra --workspace ws."
    ]


def test_a_failing_or_unreadable_extra_section_is_only_its_own_problem(tmp_path: Path) -> None:
    study = study_of()
    study_dir = tmp_path / study.name
    study_dir.mkdir()
    (study_dir / "optimum.json").write_text("{not json")

    def broken(ctx: Context) -> tuple[Section, Facts]:
        ctx.csv(pd.DataFrame({"a": [1]}), "half_written.csv")
        raise DataError("synthetic failure")

    result = build_report(
        study, study_dir, sections=(*SECTIONS, SectionSpec("broken", "Broken", (), (), broken), EXTRA)
    )
    by_key = {s.key: s for s in result.sections}
    assert by_key["broken"].status == "problem" and by_key["broken"].title == "Broken"
    assert by_key["broken"].problems == ["DataError: synthetic failure"]
    assert not (result.report_dir / "half_written.csv").exists() and "half_written.csv" not in result.files
    # EXTRA uses optimum.json: its read problem is the section's (as for optimum and response_surface)
    assert by_key["extra"].status == "problem" and "not readable JSON" in by_key["extra"].problems[0]
    assert by_key["calibration"].status == "missing" and not by_key["calibration"].problems


@pytest.mark.slow
def test_the_sections_read_no_state_of_each_other(tmp_path: Path) -> None:
    """Built in reverse order, every section (and the front page's findings) is the same."""
    study_dir = tmp_path / "paper-default"
    fake_run(study_of("plate.kind=smooth"), study_dir / "sliding" / "sliding-aaaaaaaaaaaa", 0, None)
    fake_run(study_of("plate.bump_diameter_mm=3.0"), study_dir / "sliding" / "sliding-bbbbbbbbbbbb", 0, None)
    forward = build_report(study_of(), study_dir)
    page = forward.html.read_text()
    backward = build_report(study_of(), study_dir, sections=tuple(reversed(SECTIONS)))
    assert [s.key for s in backward.sections] == [s.key for s in reversed(forward.sections)]
    for a, b in zip(forward.sections, reversed(backward.sections)):
        assert (a.key, a.status, a.items, a.notes, a.todo, a.problems) == (
            b.key,
            b.status,
            b.items,
            b.notes,
            b.todo,
            b.problems,
        )
    assert forward.headline == backward.headline and forward.headline["bumped_run"].endswith("bbbbbbbbbbbb")
    assert "Sliding, smooth vs bumped" in page[: page.index('id="paper"')]
