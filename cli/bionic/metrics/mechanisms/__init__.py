"""Wear mechanisms beyond linear Archard, computed from the contact data of a sliding run.

Why: under a constant load and the same sliding distance linear Archard (dV = K/H Fn ds) gives
the same volume on a smooth and on a bumped plate (+2 % measured), so it can never say why the
bumped plate of the paper lost 64 % less.  Each mechanism is a model extension with a physical
argument; all reduce to Archard at a neutral parameter value, so a calibrated K keeps its meaning
(docs/wear-mechanisms.md has the arguments, references and the measurements).

Layout: `registry` (what a law declares, stdlib only: the study schema reads it at start-up),
`laws/` (one module per law: its declaration and its arithmetic), `contacts` (the run's patches
and tracks every law reads), `evaluate` (every law on a run).  This package imports only the
registry; the numeric names below are loaded on first use so `import bionic.study` stays light.
"""

from __future__ import annotations

import importlib
from typing import Any

# (the registry's `laws()` is not re-exported: `mechanisms.laws` is the package of law modules)
from bionic.metrics.mechanisms.registry import (
    ARCHARD_COLUMN,
    PAPER_BUMPED_MG,
    PAPER_SMOOTH_MG,
    Parameter,
    WearLaw,
    curve_column,
    curve_columns,
    curve_laws,
    law,
    register,
    study_columns,
    unregister,
    wear_responses,
)

#: numeric names of this package -> the module that defines them (imported on first use)
_LAZY = {
    **dict.fromkeys(
        (
            "ContactGeometry",
            "RunContacts",
            "cap_height_m",
            "cap_volume_m3",
            "contact_patches",
            "track_lengths",
            "track_statistics",
        ),
        "contacts",
    ),
    **dict.fromkeys(
        (
            "MechanismParameters",
            "calibrated_ratio",
            "mass_loss_from_curves",
            "mechanism_curves",
            "mechanism_metrics",
            "run_mechanism_metrics",
            "study_mechanism_mass_loss_mg",
            "test_hours",
        ),
        "evaluate",
    ),
    **dict.fromkeys(("PAPER_SEARCH", "paper_parameter"), "paper"),
}
__all__ = [
    "ARCHARD_COLUMN",
    "PAPER_BUMPED_MG",
    "PAPER_SMOOTH_MG",
    "Parameter",
    "WearLaw",
    "curve_column",
    "curve_columns",
    "curve_laws",
    "law",
    "register",
    "study_columns",
    "unregister",
    "wear_responses",
]


def __getattr__(name: str) -> Any:
    """The numeric names (`_LAZY`), imported from their module on first use."""
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
