"""The small Markdown the pipeline writes (bionic reconcile's reconcile.md) as HTML: headings,
paragraphs, bullet lists, pipe tables, **bold** and `code`. Everything is escaped first; no
raw HTML, links or images pass through (the page fetches nothing and runs nothing)."""

from __future__ import annotations

import html
import re

_BOLD = re.compile(r"\*\*(.+?)\*\*")
_CODE = re.compile(r"`([^`]+)`")
_RULE = re.compile(r"^\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?$")


def inline(text: str) -> str:
    """Escaped text with **bold** as <b> and `code` as <code>."""
    escaped = html.escape(text, quote=False)
    return _BOLD.sub(r"<b>\1</b>", _CODE.sub(r"<code>\1</code>", escaped))


def plain(text: str) -> str:
    """Text with Markdown's inline marks removed (`x` -> x, **x** -> x), for a table cell or note."""
    return _BOLD.sub(r"\1", _CODE.sub(r"\1", text))


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def to_html(text: str, heading_offset: int = 2) -> str:
    """HTML of `text`; '# x' becomes <h{1 + heading_offset}> so a file's headings sit under the
    section's own."""
    out: list[str] = []
    lines = text.splitlines()
    i = 0
    paragraph: list[str] = []

    def flush() -> None:
        if paragraph:
            out.append(f"<p>{inline(' '.join(paragraph))}</p>")
            paragraph.clear()

    while i < len(lines):
        line = lines[i].rstrip()
        stripped = line.strip()
        if not stripped:
            flush()
            i += 1
            continue
        heading = re.match(r"^(#{1,6})\s+(.*)$", stripped)
        if heading:
            flush()
            level = min(6, len(heading.group(1)) + heading_offset)
            out.append(f"<h{level}>{inline(heading.group(2))}</h{level}>")
            i += 1
            continue
        if stripped.startswith("|") and i + 1 < len(lines) and _RULE.match(lines[i + 1].strip()):
            flush()
            head = "".join(f"<th>{inline(c)}</th>" for c in _cells(stripped))
            body = []
            i += 2
            while i < len(lines) and lines[i].strip().startswith("|"):
                body.append("<tr>" + "".join(f"<td>{inline(c)}</td>" for c in _cells(lines[i])) + "</tr>")
                i += 1
            rows = "".join(body)
            out.append(
                f'<div class="tablebox"><table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table></div>'
            )
            continue
        if stripped.startswith(("- ", "* ")):
            flush()
            items = []
            while i < len(lines) and lines[i].strip().startswith(("- ", "* ")):
                items.append(f"<li>{inline(lines[i].strip()[2:])}</li>")
                i += 1
            out.append(f"<ul>{''.join(items)}</ul>")
            continue
        paragraph.append(stripped)
        i += 1
    flush()
    return "".join(out)
