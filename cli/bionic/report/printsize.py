"""The report's figure sizes and type scale, in one place: two widths (a journal's single column,
3.5 in, and double column, 7 in) and fonts of at least `MIN_FONT_PT` at that size.

A figure is drawn at the size it is printed (the page shows it at that width), so a font size in
points is the size on paper. Builders make their Figure with `new_figure` inside a function
decorated with `@printable`, which applies `PRINT_RC` while the figure's artists are created
(matplotlib reads the rc font sizes when an artist is made, not when it is drawn).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from typing import Any, Literal, ParamSpec

from matplotlib import rc_context
from matplotlib.figure import Figure
from matplotlib.text import Text
from matplotlib.typing import RcKeyType

#: journal column widths [in]
SINGLE_COLUMN_IN = 3.5
DOUBLE_COLUMN_IN = 7.0
WIDTHS_IN = {"single": SINGLE_COLUMN_IN, "double": DOUBLE_COLUMN_IN}
#: the smallest text allowed at print size [pt] (journals ask 6-8 pt; 7 reads on paper)
MIN_FONT_PT = 7.0
#: the tallest figure: a US letter / A4 page less margins and a caption [in]
MAX_HEIGHT_IN = 8.5

Width = Literal["single", "double"]

#: the type scale at print size: body 8 pt, ticks and legends 7 pt, titles 8.5 pt
PRINT_RC: dict[RcKeyType, Any] = {
    "font.size": 8.0,
    "axes.titlesize": 8.5,
    "axes.labelsize": 8.0,
    "xtick.labelsize": 7.0,
    "ytick.labelsize": 7.0,
    "legend.fontsize": 7.0,
    "legend.title_fontsize": 7.0,
    "figure.titlesize": 9.0,
    "axes.linewidth": 0.6,
    "lines.linewidth": 1.0,
    "lines.markersize": 4.0,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "xtick.major.size": 2.5,
    "ytick.major.size": 2.5,
    "grid.linewidth": 0.5,
    "patch.linewidth": 0.6,
    "legend.handlelength": 1.6,
    "legend.borderaxespad": 0.3,
}

P = ParamSpec("P")


def new_figure(width: Width, height_in: float) -> Figure:
    """A Figure one or two columns wide, `height_in` high (clamped to 1.2 .. MAX_HEIGHT_IN)."""
    if width not in WIDTHS_IN:
        raise ValueError(f"figure width {width!r}: one of {', '.join(WIDTHS_IN)}")
    height = float(min(MAX_HEIGHT_IN, max(1.2, height_in)))
    return Figure(figsize=(WIDTHS_IN[width], height), layout="constrained")


def printable(build: Callable[P, Figure]) -> Callable[P, Figure]:
    """Run a figure builder under the print type scale (`PRINT_RC`)."""

    @functools.wraps(build)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> Figure:
        with rc_context(PRINT_RC):
            fig = build(*args, **kwargs)
            make_first_ticks(fig)  # every later tick copies these: made under the same scale
        return fig

    return wrapper


def make_first_ticks(fig: Figure) -> None:
    """Make sure every axis of `fig` has its first major and minor tick now, under `PRINT_RC`:
    matplotlib makes further ticks when the figure is drawn and each copies the first one's
    label size, length and width. (An Axes usually makes its first tick when created; an axis
    whose ticks were reset would otherwise get them at save time, at the default rc.) This
    replaces a full draw of the figure here, which `savefig` repeats anyway: with constrained
    layout a draw costs about as much as the save itself."""
    for ax in fig.get_axes():
        for name in ("xaxis", "yaxis", "zaxis"):  # zaxis: 3-D axes only
            axis = getattr(ax, name, None)
            if axis is not None:
                axis.get_major_ticks(1)
                axis.get_minor_ticks(1)


def texts(fig: Figure) -> Iterator[Text]:
    """Every visible, non-empty text of a figure (titles, labels, tick labels, legends, notes)."""
    for artist in fig.findobj(Text):
        if artist.get_visible() and artist.get_text().strip():
            yield artist


def smallest_font_pt(fig: Figure) -> float:
    """The smallest font size among the figure's visible texts [pt]; inf if it has none."""
    return min((float(t.get_fontsize()) for t in texts(fig)), default=float("inf"))


def fit_line(text: str, width_in: float, size_pt: float = 8.5) -> str:
    """`text` broken into lines that fit `width_in` at `size_pt` (an average glyph is ~0.55 em
    wide), so a title never runs past a single-column figure's edge."""
    import textwrap

    chars = max(20, int(0.92 * width_in * 72 / (0.55 * size_pt)))
    return textwrap.fill(text, width=chars, break_on_hyphens=False)
