"""Unit factors shared by every module (one definition): study files give lengths in mm,
decks and metrics work in SI."""

from __future__ import annotations

#: metres per millimetre
MM = 1.0e-3
#: metres per micrometre
UM = 1.0e-6
