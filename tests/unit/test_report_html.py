"""Self-contained HTML page: embeds the files of the report folder, shows what is missing,
escapes every text, never reaches outside the folder."""

from __future__ import annotations

import base64
import re
from html.parser import HTMLParser
from pathlib import Path

import pandas as pd
import pytest

from bionic.errors import DataError
from bionic.report import figures as fg
from bionic.report import html as rh
from bionic.report.html import Item, Section, render_page, write_html
from bionic.study import load_study
from bionic.workflows.hertz import run_hertz


class _Collect(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.urls: list[str] = []
        self.images: list[str] = []
        self.sections: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        values = dict(attrs)
        for key in ("src", "href"):
            if values.get(key) is not None:
                self.urls.append(values[key] or "")
        if tag == "img":
            self.images.append(values.get("src") or "")
        if tag == "section":
            self.sections.append(values.get("id") or "")


def _parse(text: str) -> _Collect:
    parser = _Collect()
    parser.feed(text)
    return parser


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    """A report folder with the real Hertz outputs (PNG, CSV, JSON) and a text file."""
    out = tmp_path / "report"
    run_hertz(load_study(None, overrides=["hertz.bump_radius_points=10"]), out)
    (out / "notes.md").write_text("# Reconcile\n<b>not bold</b> & more\n")
    return out


def test_sections_embed_png_csv_json_and_text(folder: Path) -> None:
    sections = [
        Section(
            "hertz",
            "Hertz",
            "bionic hertz",
            "done",
            [
                Item("hertz.png", "Fig. 7"),
                Item("hertz.csv", "the curves"),
                Item("hertz.json", "numbers", False),
                Item("notes.md", "a text"),
            ],
        )
    ]
    page, embedded = render_page(folder, sections, title="t", meta="m")
    parsed = _parse(page)
    assert embedded == ["hertz.png", "hertz.csv", "hertz.json", "notes.md"]
    prefix = "data:image/png;base64,"
    assert len(parsed.images) == 1 and parsed.images[0].startswith(prefix)
    assert base64.b64decode(parsed.images[0][len(prefix) :]) == (folder / "hertz.png").read_bytes()
    csv_links = [u for u in parsed.urls if u.startswith("data:text/csv;base64,")]
    assert base64.b64decode(csv_links[0].split(",", 1)[1]) == (folder / "hertz.csv").read_bytes()
    # the page shows human labels with units, the embedded CSV keeps the variable names
    assert "<th>Stalk bump area (mm²)</th>" in page and "<th>stalk_bump_area_mm2</th>" not in page
    assert "10 rows" in page and b"stalk_bump_area_mm2" in (folder / "hertz.csv").read_bytes()
    json_links = [u for u in parsed.urls if u.startswith("data:application/json;base64,")]
    assert base64.b64decode(json_links[0].split(",", 1)[1]) == (folder / "hertz.json").read_bytes()
    assert "bump_area_trend_with_radius" not in page.split("<pre>")[0]  # JSON not inline (inline=False)
    assert "&lt;b&gt;not bold&lt;/b&gt; &amp; more" in page  # text is escaped, not markup
    assert all(u.startswith(("data:", "#")) for u in parsed.urls)


def test_missing_files_todo_notes_and_problems_are_shown(folder: Path) -> None:
    sections = [
        Section(
            "a",
            "A <part>",
            "",
            "missing",
            [Item("absent.png")],
            notes=["n < 1"],
            todo=["Not run yet: x. Produce with bionic doe my.yaml."],
        ),
        Section("b", "B", "", "problem", problems=["file <x>: broken"]),
    ]
    page, embedded = render_page(folder, sections, title="T & t", meta="meta")
    assert embedded == [] and _parse(page).sections == ["a", "b"]
    assert "A &lt;part&gt;" in page and "n &lt; 1" in page and "Problem: file &lt;x&gt;: broken" in page
    assert "Not run yet: x. Produce with bionic doe my.yaml." in page
    assert page.count('class="status missing"') == 2  # toc + heading
    assert "1 not run yet, 1 problem" in page


def test_csv_cells_are_escaped_and_long_tables_cut(tmp_path: Path) -> None:
    pd.DataFrame({"name": ["<script>alert(1)</script>"] * 50, "v": range(50)}).to_csv(tmp_path / "t.csv", index=False)
    page, _ = render_page(tmp_path, [Section("s", "S", "", "done", [Item("t.csv")])], title="t", meta="m")
    assert "<script>" not in page and "&lt;script&gt;" in page
    assert f"first {rh.MAX_TABLE_ROWS} shown" in page and page.count("<tr") == rh.MAX_TABLE_ROWS + 1


def test_files_outside_the_folder_and_fake_pngs_are_not_embedded(tmp_path: Path) -> None:
    root = tmp_path / "report"
    root.mkdir()
    secret = tmp_path / "secret.csv"
    secret.write_text("password\nhunter2\n")
    (root / "fake.png").write_bytes(b"GIF89a")
    (root / "link.csv").symlink_to(secret)
    sections = [Section("s", "S", "", "done", [Item("../secret.csv"), Item("link.csv"), Item("fake.png")])]
    page, embedded = render_page(root, sections, title="t", meta="m")
    assert "hunter2" not in page and base64.b64encode(b"hunter2").decode() not in page
    assert embedded == ["fake.png"] and "fake.png: not a PNG file; not shown." in page


def test_large_and_binary_files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "plate.vtk").write_text("# vtk DataFile Version 3.0\n")
    (tmp_path / "big.csv").write_text("a\n" + "1\n" * 100)
    monkeypatch.setattr(rh, "MAX_EMBED_BYTES", 100)
    page, embedded = render_page(
        tmp_path, [Section("s", "S", "", "done", [Item("plate.vtk", "VTK"), Item("big.csv")])], title="t", meta="m"
    )
    assert 'download="plate.vtk"' in page and "too large to embed" in page
    assert embedded == ["plate.vtk", "big.csv"]


def test_unknown_status_is_refused(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="status 'finished'"):
        render_page(tmp_path, [Section("s", "S", "", "finished")], title="t", meta="m")


def test_write_html_is_atomic_and_leaves_no_temp_files(tmp_path: Path) -> None:
    fg.plot_force_deflection(
        pd.DataFrame({"run": ["a", "a"], "deflection_mm": [0, 1], "force_N": [0, 2]}), tmp_path / "fd.png"
    )
    target = tmp_path / "out" / "report.html"
    embedded = write_html(tmp_path, [Section("c", "C", "", "done", [Item("fd.png")])], target, title="t", source="s")
    assert embedded == ["fd.png"] and target.read_text().startswith("<!DOCTYPE html>")
    assert not list(target.parent.glob(".*.tmp")) and not list(tmp_path.glob(".*.tmp"))


def test_numbers_in_text_columns_are_shortened(tmp_path: Path) -> None:
    pd.DataFrame({"quantity": ["modulus", "within", "runs"], "value": ["1813880754.2856", "True", "11"]}).to_csv(
        tmp_path / "m.csv", index=False
    )
    page, _ = render_page(tmp_path, [Section("s", "S", "", "done", [Item("m.csv")])], title="t", meta="m")
    assert '<td class="num">1.814 × 10⁹</td>' in page and "<td>True</td>" in page and '<td class="num">11</td>' in page
    visible = re.sub(r'href="data:[^"]*"', "", page)
    assert "1813880754.2856" not in visible  # shown with 4 significant digits; the embedded download keeps all
