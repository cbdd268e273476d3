"""After an optimum on the edge of the design region: the next region as a study file the user
can run (`bionic study <folder>/next_region.yaml`), beside the optimum.json it follows from.

The region comes from `rsm.next_region` (each edge factor shifted by half its range towards the
edge, less where a corner would not be a valid study); every corner is checked by the study's
own validators, so the file `bionic study` reads is one it accepts. The new study is named
`<name>-next`, so its runs and outputs go to their own folder and never mix with this one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bionic.errors import StudyError
from bionic.files import atomic_write_text
from bionic.rsm.next_region import FactorRange, NextRegion, next_region
from bionic.study import Study, study_to_yaml

NEXT_REGION_YAML = "next_region.yaml"
#: the study name suffix of the next region's study (its own folder)
NEXT_SUFFIX = "-next"


@dataclass(frozen=True)
class NextRegionFile:
    """The next region and the study file that runs it."""

    region: NextRegion
    path: Path
    study_name: str

    def payload(self) -> dict[str, object]:
        return {
            "file": str(self.path),
            "study": self.study_name,
            "moves": [m.describe() for m in self.region.moves],
            "factors": {f.name: [f.low, f.high] for f in self.region.factors},
        }


def corner_problem(study: Study, corners: Sequence[Mapping[str, float]]) -> str:
    """ "" if the study accepts every corner of a region (the bumped plate at each), else the
    validator's one line for the first corner it refuses."""
    for corner in corners:
        try:
            study.with_values({**corner, "plate.kind": "bumped"})
        except StudyError as exc:
            return str(exc)
    return ""


def plan_next_region(study: Study, edge: Mapping[str, str]) -> NextRegion:
    """The shifted region for an optimum whose `edge` ({factor: "low" | "high"}) optimum.json names."""
    factors = [FactorRange(f.name, f.path, f.low, f.high) for f in study.design.factors]
    return next_region(factors, edge, lambda corners: corner_problem(study, corners))


def write_next_region(study: Study, optimum: Mapping[str, Any], out_dir: Path) -> NextRegionFile | None:
    """Write `out_dir/next_region.yaml` when the optimum is on the edge and some factor can move;
    None otherwise (an interior optimum, or every edge factor at its physical limit)."""
    edge = optimum.get("edge") or {}
    if not optimum.get("on_edge") or not isinstance(edge, Mapping) or not edge:
        return None
    region = plan_next_region(study, {str(k): str(v) for k, v in edge.items()})
    if not region.moved:
        return None
    name = (study.name + NEXT_SUFFIX)[:64]
    factors = [{"name": f.name, "path": f.path, "low": f.low, "high": f.high} for f in region.factors]
    follow_up = study.with_values({"design.factors": factors, "name": name})
    header = (
        f"# The next design region after {study.name}'s optimum on the edge of its region:\n"
        + "".join(f"#   {m.describe()}\n" for m in region.moves)
        + f"# Run it with: bionic study {out_dir / NEXT_REGION_YAML}\n"
    )
    path = Path(out_dir) / NEXT_REGION_YAML
    atomic_write_text(path, header + study_to_yaml(follow_up, comments=True))
    return NextRegionFile(region, path, name)
