"""What every run kind declares, and the one caching rule for parsed metrics.

A kind (ASE's "template" half; the launch half is `engine.profile`) names its deck template and
the files its run folders hold (role -> file name, passed into the template context as `files`,
so each name is written once), builds a RunSpec from a study and a seed, and parses a folder's
outputs into metrics plus derived tables.

Caching: `metrics.json` in the run folder holds the metrics and a `cache` stamp (kind, kind
version, SHA-256 of done.json).  It is current only if the stamp matches: a rerun (new done.json)
or a changed metric definition (bump `version`) recomputes it.  It is written atomically, after
the derived tables, and only when asked (`read(folder, write=False)` never writes: reports).
"""

from __future__ import annotations

import hashlib
import json
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from bionic.engine.run import DONE, PARAMS, RunSpec, read_done
from bionic.errors import EngineError

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from bionic.study import Study

METRICS_FILE = "metrics.json"
#: key of the cache stamp inside metrics.json (never part of the metrics returned)
CACHE_KEY = "cache"
#: parsed results kept between the post-condition check and the first read (per process)
_MEMO_SIZE = 8


@dataclass
class Parsed:
    """A run folder's outputs parsed: the metrics and derived tables (file name -> frame)."""

    metrics: dict[str, Any]
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)


class RunKind:
    """Base class of a run kind; subclasses set the class attributes and implement spec/parse."""

    name: ClassVar[str] = ""
    template: ClassVar[str] = ""
    #: role -> file name of every file a run folder of this kind holds (inputs, outputs, derived)
    files: ClassVar[Mapping[str, str]] = {}
    #: bump when the metric definitions change: older metrics.json files are recomputed
    version: ClassVar[int] = 1
    #: folder of the template ("" = the package's templates/)
    template_dir: ClassVar[str] = ""
    #: the experiment this kind simulates ("bending", "sliding"; "" = internal, e.g. the probe):
    #: a command that runs one experiment offers every registered kind of it
    experiment: ClassVar[str] = ""
    #: metrics a command prints for this kind beside the experiment's common ones
    headline: ClassVar[tuple[str, ...]] = ()

    def __init__(self) -> None:
        self._memo: dict[Path, tuple[tuple, Parsed]] = {}
        self._lock = threading.Lock()

    # -------------------------------------------------------------- what a kind implements
    def spec(self, study: Study | None, seed: int = 0) -> RunSpec:
        """The RunSpec of one run; `study` None only for a kind that needs none (the probe)."""
        raise NotImplementedError

    def parse(self, folder: Path) -> Parsed:
        """Parse the outputs of a folder (done or just finished); no writing, no done check."""
        raise NotImplementedError

    def decode(self, stored: dict[str, Any]) -> dict[str, Any]:
        """Metrics as read back from metrics.json (JSON null -> what the kind uses)."""
        return stored

    # ------------------------------------------------------------------ shared machinery
    def run_spec(
        self,
        params: dict[str, Any],
        inputs: Mapping[str, str | bytes] | None = None,
        outputs: tuple[str, ...] = (),
        mesh_triangles: Mapping[str, int] | None = None,
    ) -> RunSpec:
        """A RunSpec of this kind: the file names reach the template as `files` (not params)."""
        return RunSpec(
            kind=self.name,
            template=self.template,
            params=params,
            inputs=dict(inputs or {}),
            outputs=tuple(outputs),
            mesh_triangles=dict(mesh_triangles or {}),
            files=dict(self.files),
            template_dir=self.template_dir,
        )

    def accept(self, folder: Path) -> None:
        """Post-condition hook of the engine layer: a run is done only if its outputs parse."""
        parsed = self.parse(Path(folder))
        key = _outputs_key(Path(folder))
        with self._lock:
            self._memo[Path(folder)] = (key, parsed)
            while len(self._memo) > _MEMO_SIZE:
                self._memo.pop(next(iter(self._memo)))

    def cache_stamp(self, folder: Path) -> dict[str, Any]:
        """The stamp that makes a metrics.json current for this done run."""
        digest = hashlib.sha256((Path(folder) / DONE).read_bytes()).hexdigest()
        return {"kind": self.name, "version": self.version, "done_sha256": digest}

    def store(self, folder: Path, metrics: Mapping[str, Any]) -> Path:
        """Write metrics.json (atomically) with the cache stamp of the done run."""
        from bionic.files import write_json

        return write_json({**metrics, CACHE_KEY: self.cache_stamp(folder)}, Path(folder) / METRICS_FILE)

    def cached(self, folder: Path) -> dict[str, Any] | None:
        """The metrics of metrics.json if it is current for this done run, else None."""
        try:
            stored = json.loads((Path(folder) / METRICS_FILE).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if not isinstance(stored, dict) or stored.pop(CACHE_KEY, None) != self.cache_stamp(folder):
            return None
        return self.decode(stored)

    def read(self, folder: Path, *, write: bool = True) -> dict[str, Any]:
        """The metrics of a done run: metrics.json if current, else parsed from the outputs
        (and, with `write`, stored with the derived tables)."""
        folder = Path(folder)
        if read_done(folder) is None:
            raise EngineError(
                f"run {folder.name} is not done: its outputs are not a result (run it first)", str(folder)
            )
        cached = self.cached(folder)
        if cached is not None:
            return cached
        parsed = self._parsed(folder)
        if write:
            from bionic.files import write_csv

            for name, table in parsed.tables.items():
                write_csv(table, folder / name)
            self.store(folder, parsed.metrics)
        return dict(parsed.metrics)

    def _parsed(self, folder: Path) -> Parsed:
        with self._lock:
            memo = self._memo.pop(folder, None)
        if memo is not None and memo[0] == _outputs_key(folder):
            return memo[1]
        return self.parse(folder)

    def output_files(self, folder: Path) -> dict[str, Path]:
        """Every file of this kind that exists in the folder (role -> path)."""
        return {role: Path(folder) / name for role, name in self.files.items() if (Path(folder) / name).exists()}

    def __reduce__(self):  # noqa: ANN204 - a kind travels to Dask workers as its class
        return (type(self), ())


def _outputs_key(folder: Path) -> tuple:
    """Sizes and modification times of the run's outputs: a parse is reused only for these."""
    try:
        outputs = json.loads((folder / PARAMS).read_text(encoding="utf-8")).get("outputs", [])
    except (OSError, ValueError):
        return ()
    key = []
    for name in outputs:
        try:
            stat = (folder / name).stat()
        except OSError:
            return ()
        key.append((name, stat.st_size, stat.st_mtime_ns))
    return tuple(key)
