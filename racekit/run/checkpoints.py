"""Atomic checkpoints and the run's progress record.

A run directory can be killed at any instant (Ctrl-C, ``kill -9``, a full disk) and still resume: every file is
written to a temporary name and renamed into place, and ``models/progress.json``, renamed last, is the only
record that names the current checkpoint. A crash between two renames leaves the previous, consistent record.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from racekit.core import trust
from racekit.core.errors import CheckpointError
from racekit.run.rundir import CHECKPOINT_PREFIX, RunDir


def atomic_write(path: Path, write: Callable[[Path], object], suffix: str = "", record_in: Path | None = None) -> None:
    """Call ``write(tmp)`` on a temporary file beside ``path``, fsync it and rename it onto ``path``.

    Args:
        path: the file to write.
        write: writes the content to the path it is given.
        suffix: the temporary file's suffix (SB3 appends ``.zip`` to a name without it).
        record_in: a run directory whose trust record gets the file's hash, before the rename, so a model or buffer
            racekit wrote loads again without ``trust=true`` whenever the process is killed (racekit.core.trust).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{suffix}", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        with open(tmp, "rb+") as handle:
            os.fsync(handle.fileno())
        if record_in is not None:
            trust.record(record_in, [tmp], {tmp: path.name})
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`atomic_write`)."""
    atomic_write(path, lambda tmp: tmp.write_text(text))


@dataclass
class Progress:
    """Where a run is.

    Args:
        completed_stages: indices of stages whose final model is saved.
        stage: the stage in progress (or the next to start).
        stage_steps: env steps done in that stage, as of the checkpoint.
        total_steps: env steps done in the whole run, as of the checkpoint.
        fraction: the current lap fraction (grows in progressive stages).
        checkpoint: model file of the in-progress checkpoint, relative to ``models/`` (None: none yet).
        replay_buffer: its replay buffer file, if the algorithm has one.
        finished: training is done (evaluation may still be missing).
        resumed: how many times the run was resumed.
        best: the best selection lap so far, ``{"completion", "lap_time_s", "step"}`` (``models/best.zip``).
        selected_at: env steps at the last selection lap (the selection clock a resume continues).
        wall_s: training seconds as of this record, over every session (a session's redone steps not counted).
    """

    completed_stages: list[int] = field(default_factory=list)
    stage: int = 0
    stage_steps: int = 0
    total_steps: int = 0
    fraction: float | None = None
    checkpoint: str | None = None
    replay_buffer: str | None = None
    finished: bool = False
    resumed: int = 0
    best: dict[str, Any] | None = None
    selected_at: int | None = None
    wall_s: float = 0.0

    @staticmethod
    def load(path: Path) -> Progress:
        """Read the record at ``path`` (:attr:`RunDir.progress`); a fresh record where there is none yet."""
        if not path.exists():
            return Progress()
        try:
            data: dict[str, Any] = json.loads(path.read_bytes().decode())
            return Progress(**data)
        except (UnicodeDecodeError, json.JSONDecodeError, TypeError) as exc:
            raise CheckpointError(f"{path}: unreadable progress record ({exc}); the run cannot be resumed") from None

    def check(self, path: Path, stage_steps: list[int]) -> None:
        """Refuse a record this run's curriculum cannot have written (a hand-edited or foreign ``progress.json``).

        Args:
            path: the record's file (for the message).
            stage_steps: each stage's env steps in this run's config.

        Raises:
            CheckpointError: naming the field, its value and the bound.
        """
        n = len(stage_steps)

        def whole(name: str, value: object, low: int, high: int) -> None:
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise CheckpointError(
                    f"{path}: {name}={value!r}: expected a whole number from {low} to {high} for this run's "
                    f"curriculum ({n} stages, {sum(stage_steps)} steps); the record does not belong to this config"
                )

        whole("stage", self.stage, 0, n)
        if not isinstance(self.completed_stages, list):
            raise CheckpointError(f"{path}: completed_stages={self.completed_stages!r}: expected a list of stages")
        for i in self.completed_stages:
            whole("completed_stages", i, 0, n - 1)
        whole("total_steps", self.total_steps, 0, sum(stage_steps))
        whole("stage_steps", self.stage_steps, 0, stage_steps[self.stage] if self.stage < n else 0)
        for name in ("checkpoint", "replay_buffer"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, str) or Path(value).name != value or value[:1] == "."):
                raise CheckpointError(f"{path}: {name}={value!r}: expected a file name in models/, not a path")

    def save(self, path: Path) -> None:
        """Write the record to ``path`` (:attr:`RunDir.progress`) atomically."""
        atomic_write_text(path, json.dumps(asdict(self), indent=2))


def remove_stale(run: RunDir, keep: set[str]) -> None:
    """Delete old in-progress checkpoint files (``ckpt_*``) not named in ``keep``, and orphaned temp files."""
    models = run.models
    for path in models.glob(f"{CHECKPOINT_PREFIX}*"):
        if path.name not in keep:
            path.unlink(missing_ok=True)
    for path in models.glob(".*.tmp*"):
        path.unlink(missing_ok=True)
