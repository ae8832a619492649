"""What a resume takes back: the steps a killed session did after its last record.

``models/progress.json`` names the run's last consistent state: a checkpoint, or a stage's end. A session killed
after it went on for a while, appending episode rows and selection laps and maybe saving a better ``best.zip``;
the resume redoes those steps from the record. :func:`rewind` puts the run's other files back to the record
first, so that the resumed run's logs hold each step once and its model selection is the one the record knew:

- ``logs/episodes.csv`` keeps its rows up to the record's step (and drops a row a kill cut in half);
- ``models/best.zip`` goes back to the best the record names (its hard link ``ckpt_<steps>_best.zip``, made
  with the record), or away where the record has none;
- ``logs/selection_laps.csv`` keeps the laps the record knows (up to its ``selected_at``);
- temporary files of writes the kill interrupted (``.NAME.*.tmp*``) are removed, in the whole run directory.
"""

from __future__ import annotations

import csv
import io
import os
import shutil
from pathlib import Path

from racekit.core import trust
from racekit.run.checkpoints import Progress, atomic_write_text
from racekit.run.rundir import CHECKPOINT_PREFIX, RunDir


def best_snapshot(run: RunDir, steps: int) -> Path:
    """``models/ckpt_<steps>_best.zip``: ``best.zip`` as of the record at ``steps`` (a hard link, no copy)."""
    return run.models / f"{CHECKPOINT_PREFIX}{steps}_best.zip"


def snapshot_best(run: RunDir, progress: Progress, steps: int) -> str | None:
    """Keep ``best.zip`` as it is now beside the record being written (``best_snapshot``); its name, or None
    without a best.

    Args:
        run: the run directory.
        progress: the record about to be saved.
        steps: the record's env steps.
    """
    if progress.best is None or not run.best.exists():
        return None
    link = best_snapshot(run, steps)
    tmp = link.with_name(f".{link.name}.tmp")
    _link(run.best, tmp)
    trust.record(run.root, [tmp], {tmp: link.name})
    os.replace(tmp, link)
    return link.name


def _link(source: Path, tmp: Path) -> None:
    """A hard link of ``source`` at ``tmp`` (a copy where the filesystem has none)."""
    tmp.unlink(missing_ok=True)
    try:
        os.link(source, tmp)
    except OSError:
        shutil.copyfile(source, tmp)


def rewind(run: RunDir, progress: Progress) -> None:
    """Put the run's logs, best model and temporary files back to ``progress`` (see the module's docstring)."""
    remove_temporary(run.root)
    if progress.finished:
        return  # training is over: only the evaluation is redone, and it writes every file anew
    _keep_rows_up_to(run.episodes, progress.total_steps)
    # A lap is in the record once its result is (a lap a Ctrl-C cut short is driven again).
    _keep_rows_up_to(run.selection_laps, progress.selected_at if progress.selected_at is not None else -1)
    snapshot = best_snapshot(run, progress.total_steps)
    if progress.best is None:
        run.best.unlink(missing_ok=True)  # a best.zip of the redone steps
    elif snapshot.is_file() and trust.is_recorded(run.root, snapshot):
        tmp = run.best.with_name(f".{run.best.name}.rewind.tmp")
        _link(snapshot, tmp)
        trust.record(run.root, [tmp], {tmp: run.best.name})
        os.replace(tmp, run.best)
    # else a record of an older racekit, without the hard link: best.zip stays as it is


def _keep_rows_up_to(path: Path, steps: int) -> None:
    """Rewrite a CSV with a ``step`` column keeping its header and the whole rows with ``step <= steps``."""
    if not path.exists():
        return
    text = path.read_text(errors="replace")
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return
    header, body = rows[0], rows[1:]
    column = header.index("step") if "step" in header else 0
    complete = text.endswith("\n")
    keep = []
    for i, row in enumerate(body):
        cut = i == len(body) - 1 and not complete  # the row a kill was writing
        if cut or len(row) != len(header) or not row[column].isdigit() or int(row[column]) > steps:
            continue
        keep.append(row)
    if len(keep) == len(body):
        return
    out = io.StringIO()
    csv.writer(out).writerows([header, *keep])
    atomic_write_text(path, out.getvalue())


def remove_temporary(root: Path) -> None:
    """Remove the temporary files of interrupted atomic writes (``.NAME.*.tmp*``) anywhere under ``root``."""
    for path in root.rglob(".*.tmp*"):
        if path.is_file():
            path.unlink(missing_ok=True)
