"""A self-contained HTML page from the files of a report folder.

PNGs are embedded as base64 data URIs, CSV tables are rendered (and embedded for download), text
files (Markdown, plain text) are shown as preformatted text, other files (JSON, VTK) are embedded
as download links up to `MAX_DOWNLOAD_BYTES`; nothing is loaded from outside the page. Which
files belong to which section, and what a missing part's command is, is decided by the caller
(the section modules, `bionic.report.sections`); this module only renders, escapes and writes atomically.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import json
import re
import struct
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import pandas as pd

from bionic import __version__
from bionic.errors import DataError
from bionic.files import atomic_write_text
from bionic.report import markdown, numbers, wording

#: Files larger than this are listed but not embedded (keeps the report openable).
MAX_EMBED_BYTES = 20 * 1024 * 1024
#: Non-image, non-table files (JSON, VTK, STL) are embedded for download up to this size.
MAX_DOWNLOAD_BYTES = 8 * 1024 * 1024
#: Rows shown per CSV table (the full CSV is embedded as a download link).
MAX_TABLE_ROWS = 40
#: longer tables (and those marked `folded`) are shown behind a "show the table" fold
FOLD_ROWS = 12
_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: a table cell holding one number as `numbers.sig` writes it (kept on one line, right-aligned)
_NUMBER_CELL = re.compile(r"<td>(-?[0-9][0-9.]*(?: × 10[⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+)?)</td>")
_TEXT_SUFFIXES = {".md", ".txt"}
_MIME = {
    ".csv": "text/csv",
    ".json": "application/json",
    ".md": "text/markdown",
    ".txt": "text/plain",
    ".vtk": "application/octet-stream",
    ".stl": "model/stl",
    ".png": "image/png",
}
STATUS_LABELS = {"done": "complete", "partial": "partly run", "missing": "not run yet", "problem": "problem"}

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:2rem auto;max-width:1150px;color:#222;\
padding:0 1rem}
h1{margin-bottom:.2rem} .meta{color:#666;font-size:.9rem}
section{border-top:1px solid #ddd;margin-top:1.5rem;padding-top:.5rem}
.status{display:inline-block;font-size:.8rem;padding:.1rem .5rem;border-radius:.6rem;margin-left:.5rem;\
vertical-align:middle}
.done{background:#d9f2d9;color:#185c18} .partial{background:#fff1cc;color:#7a5500} \
.missing{background:#f6d5d5;color:#7a1c1c}
.problem{background:#f3c6f0;color:#5c0f57}
figure{margin:1rem 0} img{max-width:min(100%,940px);height:auto;border:1px solid #eee}\
img.fig{width:calc(var(--w) * 1.3);max-width:100%}
figcaption,.file{color:#555;font-size:.85rem}
.tablebox{overflow:auto;margin:.5rem 0;border:1px solid #eee} .tablebox.long{max-height:24rem}
table{border-collapse:collapse;font-size:.8rem}
th,td{border:1px solid #ccc;padding:.2rem .45rem;text-align:left;vertical-align:top;max-width:40rem} \
th{background:#f3f3f3}
pre{background:#f7f7f7;padding:.6rem;overflow-x:auto;font-size:.8rem;max-height:28rem;white-space:pre-wrap}
code{background:#f3f3f3;padding:0 .25rem} .todo{color:#7a1c1c} .note{font-size:.9rem}
nav li{margin:.1rem 0}
.front{background:#f7f9fc;border:1px solid #dde3ec;padding:.6rem 1rem;margin:1rem 0}
.front table{font-size:.85rem;margin:.3rem 0} .front th{width:9rem;background:#eef2f8}
.finding{margin:.35rem 0} .caveat{color:#7a5500;font-size:.85rem;display:block}
details summary{cursor:pointer;color:#245;font-size:.85rem}
.conclusion{font-size:1.05rem;margin:.4rem 0 .8rem}
table.models td,table.models th{font-size:.8rem}
td.num{text-align:right;white-space:nowrap}
@page{size:A4;margin:14mm 13mm 16mm 13mm}
@media print{
body{margin:0;max-width:none;padding:0;font-size:9.5pt;color:#000}
nav,.noprint{display:none}
h1{font-size:15pt} h2{font-size:12pt;break-after:avoid} h3{font-size:10.5pt;break-after:avoid}
section{break-before:page;border-top:none;margin-top:0}
.tablebox,.tablebox.long{overflow:visible;max-height:none;border:none}
table{font-size:7.5pt;width:auto;max-width:100%;table-layout:auto;break-inside:auto}
th,td{padding:.05rem .25rem;max-width:none;overflow-wrap:break-word;word-break:normal;hyphens:auto}
tr{break-inside:avoid} thead{display:table-header-group}
pre{max-height:none;overflow:visible;white-space:pre-wrap;font-size:7pt;border:none}
figure{break-inside:avoid;margin:.4rem 0}
img,img.fig{max-width:100%;border:none} img.fig{width:var(--w)}
figcaption{font-size:8pt}
details{display:none}
a[download]{color:#555;text-decoration:none}
.front{break-after:page;border:none;background:none;padding:0}
}
"""


@dataclass(frozen=True)
class Item:
    """One file of a section, by its name in the report folder. `inline` False: download link only."""

    name: str
    caption: str = ""
    inline: bool = True
    full: bool = False  # a table shown whole (no scroll box), e.g. definitions
    folded: bool = False  # shown behind a "show table" fold (keeps the page short)


@dataclass
class Section:
    """One report section and what it shows; `status` is done | partial | missing | problem."""

    key: str
    title: str
    command: str
    status: str = "missing"
    items: list[Item] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    todo: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)


def _inside(root: Path, relative: str) -> Path | None:
    """The file under `root`, or None if absent or if it resolves outside the folder."""
    base = root.resolve()
    path = (base / relative).resolve()
    if not path.is_relative_to(base) or not path.is_file():
        return None
    return path


def _download_link(data: bytes, relative: str, mime: str) -> str:
    encoded = base64.b64encode(data).decode("ascii")
    name = html.escape(Path(relative).name)
    return f'<a download="{name}" href="data:{mime};base64,{encoded}">download {name}</a>'


def _caption(item: Item) -> str:
    name = html.escape(item.name)
    return f'{html.escape(item.caption)} <span class="file">({name})</span>' if item.caption else name


def png_width_in(data: bytes) -> float | None:
    """The printed width of a PNG [in]: its pixel width over the resolution in its pHYs chunk
    (matplotlib writes the dpi there); None without one."""
    if not data.startswith(_PNG_MAGIC) or len(data) < 33:
        return None
    width_px = struct.unpack(">I", data[16:20])[0]
    at = 8
    while at + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[at : at + 8])
        if kind == b"pHYs" and length == 9:
            per_metre, _, unit = struct.unpack(">IIB", data[at + 8 : at + 17])
            return width_px / (per_metre * 0.0254) if unit == 1 and per_metre > 0 else None
        if kind in (b"IDAT", b"IEND"):
            return None
        at += 12 + length
    return None


def _render_png(data: bytes, item: Item) -> str:
    if not data.startswith(_PNG_MAGIC):
        return f'<p class="todo">{html.escape(item.name)}: not a PNG file; not shown.</p>'
    encoded = base64.b64encode(data).decode("ascii")
    width = png_width_in(data)
    # shown at the size it was drawn for (fonts in points are points on paper); screen: 1.3 x
    size = f' class="fig" style="--w:{width:.2f}in"' if width and width <= 7.5 else ""
    return (
        f'<figure><img{size} alt="{html.escape(item.caption or item.name)}" src="data:image/png;base64,{encoded}">'
        f"<figcaption>{_caption(item)}</figcaption></figure>"
    )


def _render_csv(data: bytes, item: Item) -> str:
    link = _download_link(data, item.name, "text/csv")
    if not item.inline:
        return f'<p class="file">{_caption(item)} · {link}</p>'
    try:
        frame = pd.read_csv(io.BytesIO(data), keep_default_na=False, na_values=[""])
    except (ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        return (
            f'<p class="todo">{html.escape(item.name)}: cannot be read as CSV '
            f"({html.escape(exc.__class__.__name__)}).</p>"
        )
    # human labels, display units (mm, mg, MPa) and significant digits; the CSV keeps SI and the names
    shown = numbers.display_table(frame.head(MAX_TABLE_ROWS)).map(markdown.plain)  # no literal backticks
    more = f", first {MAX_TABLE_ROWS} shown" if len(frame) > MAX_TABLE_ROWS else ""
    table = _NUMBER_CELL.sub(r'<td class="num">\1</td>', shown.to_html(index=False, escape=True, border=0, na_rep=""))
    scroll = " long" if len(shown) > 20 and not item.full else ""
    box = f'<div class="tablebox{scroll}">{table}</div>'
    if item.folded or (len(frame) > FOLD_ROWS and not item.full):
        box = f"<details><summary>show the table</summary>{box}</details>"
    return f'<p class="file">{_caption(item)} — {len(frame)} rows{more} · {link}</p>{box}'


def _render_text(data: bytes, item: Item) -> str:
    link = _download_link(data, item.name, _MIME.get(Path(item.name).suffix.lower(), "text/plain"))
    if not item.inline:
        return f'<p class="file">{_caption(item)} · {link}</p>'
    text = data.decode("utf-8", errors="replace")
    if Path(item.name).suffix.lower() == ".md":  # Markdown (reconcile.md): its tables as HTML tables
        return f'<p class="file">{_caption(item)} · {link}</p><div class="markdown">{markdown.to_html(text)}</div>'
    return f'<p class="file">{_caption(item)} · {link}</p><pre>{html.escape(text)}</pre>'


def _render_json(data: bytes, item: Item) -> str:
    link = _download_link(data, item.name, "application/json")
    if not item.inline:
        return f'<p class="file">{_caption(item)} · {link}</p>'
    try:
        pretty = json.dumps(json.loads(data.decode("utf-8")), indent=2, sort_keys=True)
    except (ValueError, UnicodeDecodeError):
        return f'<p class="todo">{html.escape(item.name)}: not valid JSON; not shown.</p>'
    return f'<p class="file">{_caption(item)} · {link}</p><pre>{html.escape(pretty)}</pre>'


def _render_item(root: Path, item: Item) -> str | None:
    path = _inside(root, item.name)
    if path is None:
        return None
    size = path.stat().st_size
    if size > MAX_EMBED_BYTES:
        return (
            f'<p class="file">{_caption(item)}: {size / 2**20:.1f} MiB, too large to embed; see the report folder.</p>'
        )
    suffix = path.suffix.lower()
    data = path.read_bytes()
    if suffix == ".png":
        return _render_png(data, item)
    if suffix == ".csv":
        return _render_csv(data, item)
    if suffix == ".json":
        return _render_json(data, item)
    if suffix in _TEXT_SUFFIXES:
        return _render_text(data, item)
    if size <= MAX_DOWNLOAD_BYTES:
        link = _download_link(data, item.name, _MIME.get(suffix, "application/octet-stream"))
        return f'<p class="file">{_caption(item)} ({size / 1024:.0f} KiB) · {link}</p>'
    return f'<p class="file">{_caption(item)} ({size / 2**20:.1f} MiB) — in the report folder</p>'


def _badge(status: str) -> str:
    return f'<span class="status {status}">{STATUS_LABELS[status]}</span>'


class FrontBlock(Protocol):
    """What the page reads of a `bionic.report.front.FrontPage` (a protocol: front imports
    context, which imports this module)."""

    @property
    def settings(self) -> Sequence[tuple[str, str]]: ...

    @property
    def findings(self) -> Sequence[tuple[str, str, str]]: ...

    @property
    def conclusion(self) -> str: ...


def render_front(front: FrontBlock | None) -> str:
    """The front page block (a `bionic.report.front.FrontPage`): settings table and findings."""
    if front is None:
        return ""
    rows = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in front.settings)
    findings = "".join(
        f'<li class="finding"><b>{html.escape(topic)}:</b> {html.escape(result)}'
        + (f'<span class="caveat">caveat: {html.escape(caveat)}</span>' if caveat else "")
        + "</li>"
        for topic, result, caveat in front.findings
    )
    conclusion = f'<p class="conclusion">{html.escape(front.conclusion)}</p>' if front.conclusion else ""
    return (
        f'<div class="front">{conclusion}<h2>What was studied</h2><table>{rows}</table>'
        f"<h2>Headline results</h2><ul>{findings or '<li>nothing run yet</li>'}</ul></div>"
    )


def render_page(
    root: Path, sections: list[Section], *, title: str, meta: str, front: FrontBlock | None = None
) -> tuple[str, list[str]]:
    """The HTML text and the names of the files it embeds (files missing from `root` are skipped)."""
    embedded: list[str] = []
    toc: list[str] = []
    blocks: list[str] = []
    wording.explain_aliases_once(section.notes for section in sections)
    for section in sections:
        if section.status not in STATUS_LABELS:
            raise DataError(
                f"report section {section.key}: status {section.status!r} is not one of {', '.join(STATUS_LABELS)}"
            )
        body: list[str] = []
        for problem in section.problems:
            body.append(f'<p class="todo">Problem: {html.escape(problem)}</p>')
        for todo in section.todo:
            body.append(f'<p class="todo">{html.escape(todo)}</p>')
        for note in section.notes:
            body.append(f'<p class="note">{markdown.inline(note)}</p>')
        for item in section.items:
            rendered = _render_item(root, item)
            if rendered is not None:
                body.append(rendered)
                embedded.append(item.name)
        anchor = html.escape(section.key)
        heading = html.escape(section.title)
        toc.append(f'<li><a href="#{anchor}">{heading}</a>{_badge(section.status)}</li>')
        blocks.append(f'<section id="{anchor}"><h2>{heading}{_badge(section.status)}</h2>{"".join(body)}</section>')
    counts = ", ".join(
        f"{sum(s.status == k for s in sections)} {label}"
        for k, label in STATUS_LABELS.items()
        if any(s.status == k for s in sections)
    )
    page = (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
        f'<h1>{html.escape(title)}</h1><p class="meta">{html.escape(meta)} · {counts}</p>'
        f'{render_front(front)}<h2 class="noprint">Sections</h2>'
        f"<nav><ul>{''.join(toc)}</ul></nav>{''.join(blocks)}</body></html>\n"
    )
    return page, embedded


def write_html(
    root: Path, sections: list[Section], path: Path, *, title: str, source: str, front: FrontBlock | None = None
) -> list[str]:
    """Render the sections from the files in `root` and write the page to `path` atomically;
    returns the embedded file names."""
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    meta = f"study folder {source} · generated {stamp} by bionic {__version__}"
    page, embedded = render_page(Path(root), sections, title=title, meta=meta, front=front)
    atomic_write_text(Path(path), page)
    return embedded
