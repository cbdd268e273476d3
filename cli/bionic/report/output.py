"""How the report's figures are written: formats (PNG, SVG, PDF) and resolution.

`bionic report --format png,svg,pdf --dpi 300`: every figure the report draws is saved in each
format (PNG always, the page embeds it); vector formats keep text as text (SVG fonttype none,
PDF Type 42 fonts) so a journal's typesetter can edit labels. Files are written atomically.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from bionic.errors import StudyError
from bionic.files import atomic_write_bytes

if TYPE_CHECKING:  # matplotlib is imported where a figure is saved; its rc key names, for the type only
    from matplotlib.typing import RcKeyType

FORMATS = ("png", "svg", "pdf")
DPI_RANGE = (50, 1200)
DEFAULT_DPI = 200


@dataclass(frozen=True)
class FigureOptions:
    """Formats and resolution of the report's figures (PNG is always written)."""

    formats: tuple[str, ...] = ("png",)
    dpi: int = DEFAULT_DPI

    @classmethod
    def parse(cls, formats: str | None, dpi: int | None) -> FigureOptions:
        """From the command line: "png,svg,pdf" and a dpi; one-line StudyError on bad values."""
        chosen = [f.strip().lower() for f in (formats or "png").split(",") if f.strip()]
        bad = [f for f in chosen if f not in FORMATS]
        if bad or not chosen:
            raise StudyError(
                f"--format {formats!r}: each of {', '.join(FORMATS)} (comma-separated), "
                f"got {', '.join(bad) or 'nothing'}"
            )
        value = DEFAULT_DPI if dpi is None else dpi
        if not (isinstance(value, int) and DPI_RANGE[0] <= value <= DPI_RANGE[1]):
            raise StudyError(f"--dpi {dpi!r}: an integer in [{DPI_RANGE[0]}, {DPI_RANGE[1]}]")
        return cls(tuple(dict.fromkeys(["png", *chosen])), value)

    def save(self, fig: Any, png_path: Path) -> list[Path]:
        """Save `fig` as `png_path` and next to it in the other formats; returns the paths."""
        from matplotlib import rc_context

        written = []
        for fmt in self.formats:
            buffer = io.BytesIO()
            extra: dict[str, Any] = {}
            if fmt == "svg":
                extra["metadata"] = {"Date": None}  # reproducible bytes
            with rc_context(VECTOR_RC):
                fig.savefig(buffer, format=fmt, dpi=self.dpi, **extra)
            written.append(atomic_write_bytes(Path(png_path).with_suffix(f".{fmt}"), buffer.getvalue()))
        return written


#: vector text stays text (editable in Illustrator/Inkscape, searchable in a PDF)
VECTOR_RC: dict[RcKeyType, Any] = {"svg.fonttype": "none", "pdf.fonttype": 42}
