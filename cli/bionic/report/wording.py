"""Wording the page says once: the meaning of "aliased" is explained at its first mention in the
report (section notes in page order) and not repeated at the later ones."""

from __future__ import annotations

from collections.abc import Iterable

from bionic.rsm.summary import ALIASING_WORDS

_MARK = "is aliased"


def explain_aliases_once(notes_by_section: Iterable[list[str]]) -> None:
    """Edit the notes in place: the first note naming an alias gets ALIASING_WORDS (whether or
    not the producer wrote them), every later one loses them."""
    explained = False
    for notes in notes_by_section:
        for i, note in enumerate(notes):
            if _MARK not in note:
                continue
            bare = note.replace(f" ({ALIASING_WORDS})", "")
            notes[i] = bare if explained else f"{bare} ({ALIASING_WORDS})"
            explained = True
