"""Engine settings a study may choose.  The binary and launcher are NOT here: a study file is
untrusted, so which program runs comes only from the command line or the environment."""

from __future__ import annotations

from bionic.study.base import Section, field
from bionic.study.limits import LimitsSection


class EngineSection(Section):
    """How runs are executed (not which binary)."""

    np: int = field(1, "MPI processes per run (1: no mpirun)", source="setting", ge=1, le=256)
    workers: int = field(0, "runs at once; 0 = number of cores / np", source="setting", ge=0, le=1024)
    timeout_s: float = field(3600.0, "per-run wall-clock limit [s]", source="setting", gt=0)
    timestep_safety: float = field(0.5, "timestep as a fraction of the bonds' stable limit sqrt(m / k)", gt=0, le=0.7)
    timestep_s: float | None = field(
        None,
        "explicit timestep [s]; unset: timestep_safety times the bonds' stable limit (refused above that limit)",
        gt=0,
    )
    limits: LimitsSection = LimitsSection()
