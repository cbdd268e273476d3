"""The wear_stage kind: one stage of an evolving-wear test, a sliding run on a worn plate
(`geometry.worn.PlateState`: the height left of every bump).  Its deck is the sliding deck; what
differs is the plate: worn bumps are flat-topped caps in the plate mesh (the mesh path), and the
state is an input file (part of the run's identity, so a stage is cached and resumed like every
run).  An unworn state is the study's ordinary sliding run itself (`stage_spec` returns its spec:
same deck, same files, same run folder), so K = 0 changes nothing.  docs/wear-evolving.md."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bionic.engine.run import PARAMS, RunSpec
from bionic.errors import StudyError
from bionic.geometry.plate import PlateGeometry, plate_mesh, stl_bytes, triangle_csv
from bionic.geometry.worn import PlateState
from bionic.kinds import sliding
from bionic.kinds.sliding import FILES, Addition, PlateFiles, SlidingKind, SlidingSetup, sliding_run_spec
from bionic.units import MM

if TYPE_CHECKING:  # pragma: no cover
    from bionic.metrics.mechanisms.contacts import RunContacts
    from bionic.metrics.mechanisms.per_bump import MassLoss
    from bionic.study import Study

#: the stage's plate state (input file)
PLATE_STATE = "plate_state.json"


class WearStageKind(SlidingKind):
    name = "wear_stage"
    files = {**FILES, "plate_state": PLATE_STATE}
    experiment = ""  # a step of the loop, not an experiment a command offers on its own
    #: 2: the run-in's curve and height-left columns (the sliding kind's version 5); 3: its level
    #: curves (version 6)
    version = 3

    def check(self, study: Study) -> None:
        if study.plate.representation != "mesh":
            raise StudyError(
                f"plate.representation = {study.plate.representation!r}: a worn plate's flat-topped caps are "
                "mesh triangles; use plate.representation=mesh for wear stages"
            )

    def stage_setup(self, study: Study, state: PlateState, seed: int = 0) -> SlidingSetup:
        """The sliding set-up with the worn plate's mesh in place of the unworn one."""
        setup = self.set_up(study, seed)
        state.check(setup.plate)
        return replace(setup, plate_files=worn_plate_files(study, setup.plate, state))


KIND = WearStageKind()


def worn_plate_files(study: Study, plate: PlateGeometry, state: PlateState) -> PlateFiles:
    """The plate mesh files of a worn state (as `sliding.plate_and_files` builds the unworn ones)."""
    pl = study.plate
    mesh = plate_mesh(
        plate,
        pl.mesh_segments,
        flat_cell_m=pl.mesh_flat_cell_mm * MM,
        max_triangles=study.engine.limits.max_triangles,
        heights_left_m=state.height_left_m,
    )
    return PlateFiles(stl_bytes(mesh, "bionic_plate"), triangle_csv(mesh), mesh.n_triangles)


def stage_spec(study: Study, state: PlateState, seed: int = 0) -> RunSpec:
    """The run of one stage on ``state``: the ordinary sliding run while nothing is worn."""
    plate = sliding.build_plate(study)
    state.check(plate)
    if state.is_unworn(plate):
        return sliding.KIND.spec(study, seed)
    setup = KIND.stage_setup(study, state, seed)
    extra = (
        KIND.drive(setup)
        + KIND.additions(setup)
        + Addition(
            setup={"plate_state_time_s": state.time_s, "plate_state_height_left_m": list(state.height_left_m)},
            inputs={PLATE_STATE: state.to_json()},
        )
    )
    return sliding_run_spec(KIND, setup, extra)


def run_contacts(folder: Path, metrics: Mapping[str, Any] | None = None) -> RunContacts:
    """The contact data of a done sliding or stage run, as the wear laws read it (``metrics``: the
    run's metrics if already read, e.g. by the Runner through the run's own kind)."""
    import pandas as pd

    from bionic.metrics import sliding as sm
    from bionic.metrics.mechanisms.contacts import ContactGeometry, RunContacts

    folder = Path(folder)
    setup = sliding.read_setup(folder)
    schedule = sm.Schedule.from_setup(setup)
    triangles = pd.read_csv(folder / FILES["plate_triangles"])
    contacts = sm.read_contacts(
        folder,
        setup,
        triangles["body"].to_numpy(),
        {"atoms": FILES["contacts_atoms"], "pair": FILES["contacts_pair"], "wall": FILES["contacts_wall"]},
    )
    steady_time = float((metrics if metrics is not None else sliding.read_sliding_metrics(folder))["steady_time_s"])
    params = json.loads((folder / PARAMS).read_text(encoding="utf-8"))["params"]
    geometry = ContactGeometry.from_run(setup, params, float(setup["stalk_contact_radius_m"]))
    return RunContacts.build(contacts, schedule.contact_steps(), setup, geometry, steady_time)


def stage_volumes_m3(run: RunContacts, mass_loss: MassLoss, n_bumps: int, duration_s: float) -> np.ndarray:
    """Volume each body loses over a stage of ``duration_s`` (index 0 flat plate, k bump k-1):
    the law's rate on the stage's contact data x the stage's real duration."""
    from bionic.metrics.mechanisms.per_bump import body_rates_m3_per_s

    return body_rates_m3_per_s(run, mass_loss, n_bumps) * float(duration_s)


def next_state(plate: PlateGeometry, state: PlateState, volumes_m3: np.ndarray, duration_s: float) -> PlateState:
    """The state after a stage (bumps take ``volumes_m3[1:]``; a bump worn flat keeps h = 0)."""
    return state.after(plate, np.asarray(volumes_m3, float)[1:], duration_s)
