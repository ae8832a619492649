"""The run's record (``.hydra/``): what ``resume=`` and ``racekit evaluate`` compose again, written by racekit.

Hydra writes ``.hydra/config.yaml``, ``hydra.yaml`` and ``overrides.yaml`` at a job's start, before racekit sees the
job, with plain writes. Two kinds of damage came of it: a resume that failed (``resume=RUN algo=td3``) had already
saved its overrides, so every later plain ``resume=RUN`` failed the same way; and a job killed while Hydra wrote them
left an empty ``overrides.yaml``, which resumed with the default config. So for a single ``racekit train`` run
racekit tells Hydra not to write them (``hydra.output_subdir=null``) and writes them itself, atomically and
``overrides.yaml`` last, once the run is accepted: a new run once it is built (before its first step), a resume
once its checkpoint loaded, and then only when it changed what the record holds (new overrides after
``resume=RUN``). A run directory therefore has a whole record or none.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from racekit.core.errors import CheckpointError
from racekit.run.checkpoints import atomic_write_text
from racekit.run.rundir import RunDir

#: Where Hydra keeps the record, racekit's default (``hydra.output_subdir``).
RECORD_SUBDIR = ".hydra"
#: The override racekit adds to a single ``racekit train`` so that Hydra leaves the record to racekit.
NO_HYDRA_RECORD = "hydra.output_subdir=null"


def read_overrides(run: RunDir) -> list[str]:
    """The overrides in a run's ``.hydra/overrides.yaml`` (a YAML list of ``key=value`` strings).

    Raises:
        CheckpointError: no record, or one that is empty, not YAML, or not a list of strings (named, with why).
    """
    path = run.overrides
    if not path.is_file():
        raise CheckpointError(not_a_run(run))
    try:
        data = yaml.safe_load(path.read_bytes().decode())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise CheckpointError(f"{path}: unreadable run record ({type(exc).__name__}); {_damaged}") from None
    if data is None:
        # A run has at least `[]` there; an empty file is a record whose writing was cut short.
        raise CheckpointError(f"{path}: the run record is empty; {_damaged}")
    if not isinstance(data, list) or not all(isinstance(o, str) and "=" in o for o in data):
        raise CheckpointError(f"{path}: not a list of key=value overrides; {_damaged}")
    return [str(o) for o in data]


_damaged = "the run cannot be resumed or evaluated from it (restore the file, or train the run again elsewhere)"


def not_a_run(run: RunDir) -> str:
    """Why ``run`` is not a run directory, and what to do: a run stopped in its first seconds (before its record
    was written) has nothing to resume, and its command line starts it again in the same folder."""
    if not run.root.is_dir():
        return f"{run.root}: no such run directory"
    if holds_training(run):
        return f"{run.root}: holds models/ but no .hydra/overrides.yaml: not a run racekit can compose again"
    return (
        f"{run.root}: not a racekit run directory (no .hydra/overrides.yaml). A run stopped in its first seconds, "
        "before it was built, has no record and nothing trained: start it again with its own command line "
        "(the same hydra.run.dir is accepted)"
    )


def holds_training(run: RunDir) -> bool:
    """Whether ``run`` holds a run's record or anything a run trained (a progress record, a model)."""
    return run.overrides.exists() or run.progress.exists() or any(run.models.glob("*.zip"))


class UsedRunDirError(CheckpointError):
    """A new run was pointed at a folder that holds a run (exit code 2)."""


def check_unused(run: RunDir) -> None:
    """Refuse to start a new run in a folder that holds one (it would overwrite its record and models).

    Raises:
        UsedRunDirError: naming the folder, with the resume command.
    """
    if holds_training(run):
        raise UsedRunDirError(
            f"hydra.run.dir={run.root}: this folder holds a run already (.hydra/overrides.yaml, models/): resume it "
            f"with racekit train resume={run.root}, or train into another folder (delete this one to start over)"
        )


def check_unused_sweep(sweep_dir: Path) -> None:
    """Refuse to start a sweep in a folder whose members hold runs (Hydra's launchers would overwrite them).

    Raises:
        UsedRunDirError: naming the folder and its used members, with the resume command.
    """
    used = sorted(p for p in sweep_dir.glob("*") if p.is_dir() and holds_training(RunDir(p)))
    if used:
        names = ", ".join(p.name for p in used[:5]) + (", ..." if len(used) > 5 else "")
        trained = [p for p in used if RunDir(p).progress.exists()] or used
        raise UsedRunDirError(
            f"hydra.sweep.dir={sweep_dir}: this folder holds a sweep already ({len(used)} member run(s): {names}): "
            f"sweep into another folder, or resume a member with racekit train resume={trained[0]}"
        )


def write_record(run: RunDir, cfg: Any, hydra_cfg: Any, overrides: list[str]) -> None:
    """Write ``.hydra/config.yaml``, ``hydra.yaml`` and, last, ``overrides.yaml``, each atomically.

    Args:
        run: the run directory.
        cfg: the composed config (an OmegaConf container, without ``hydra``).
        hydra_cfg: Hydra's config of the job (``HydraConfig.get()``); recorded with ``output_subdir`` as Hydra's
            default, the value it had before racekit took the writing over.
        overrides: the run's own overrides (``resume=`` and ``hydra.*`` left out).
    """
    from omegaconf import OmegaConf

    hydra = OmegaConf.to_container(hydra_cfg, resolve=False)
    assert isinstance(hydra, dict)
    hydra["output_subdir"] = RECORD_SUBDIR
    given = (hydra.get("overrides") or {}).get("hydra") or []
    if isinstance(given, list) and NO_HYDRA_RECORD in given:
        hydra["overrides"]["hydra"] = [o for o in given if o != NO_HYDRA_RECORD]
    run.hydra.mkdir(parents=True, exist_ok=True)
    atomic_write_text(run.config, OmegaConf.to_yaml(cfg))
    atomic_write_text(run.hydra / "hydra.yaml", OmegaConf.to_yaml({"hydra": hydra}))
    atomic_write_text(run.overrides, OmegaConf.to_yaml(OmegaConf.create(list(overrides))))


def own_overrides(task_overrides: list[str]) -> list[str]:
    """A job's task overrides as the record keeps them: ``resume=`` (the record's own folder) left out."""
    return [o for o in task_overrides if not o.startswith("resume=")]
