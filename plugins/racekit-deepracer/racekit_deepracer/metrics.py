"""``metrics/TrainingMetrics.json``: one record per episode, as DeepRacer's simulator writes it (s3_metrics.py,
``TrainingMetrics.append_episode_metrics``), so deepracer-utils' ``TrainingMetrics(None, fname=...)`` reads it.

A record has ``reward_score`` (the episode's reward, rounded to an int), ``metric_time`` and ``start_time`` (sim
time in ms at the episode's last and first step), ``elapsed_time_in_milliseconds``, ``episode`` (1-based count of
training episodes), ``trial`` (the training episode's place in its iteration, 1..K), ``phase`` (``training`` or
``evaluation``), ``completion_percentage`` (the last progress, int) and ``episode_status`` (DeepRacer's label:
"Lap complete", "Off track", ...). An evaluation record carries the ``episode`` and ``trial`` of the last training
episode before it, as DeepRacer's do. The file is ``{"metrics": [...], "version": 2.0, "best_model_metric":
"progress"}``.

The file is rewritten (atomically) when a training iteration's K episodes are done, after every evaluation episode
and when the process exits, so a long run does not rewrite it every episode. A resumed run reads it back and goes
on counting.
"""

from __future__ import annotations

import atexit
import json
import os
from pathlib import Path
from typing import Any

#: EpisodeStatus value -> the label DeepRacer writes (metrics/constants.py EPISODE_STATUS_LABEL_MAP).
STATUS_LABELS = {
    "lap_complete": "Lap complete",
    "crashed": "Crashed",
    "off_track": "Off track",
    "immobilized": "Immobilized",
    "in_progress": "In progress",
    "pause": "Pause",
    "reversed": "Reversed",
    "time_up": "Time up",
    "prepare": "Prepare",
    "park": "Park",
}
METRICS_VERSION = 2.0
#: Positions of the fields a record needs in a sim-trace row (simtrace.FIELDS).
REWARD, PROGRESS, TSTAMP, STATUS = 8, 11, 14, 15


class TrainingMetricsFile:
    """The records of one model folder's ``metrics/TrainingMetrics.json``, shared by every env of the process.

    Args:
        path: the file.
        per_iteration: training episodes per iteration (K).
    """

    def __init__(self, path: Path, per_iteration: int) -> None:
        self.path = path
        self.per_iteration = per_iteration
        self.records: list[dict[str, Any]] = []
        if path.is_file():
            try:
                self.records = list(json.loads(path.read_text()).get("metrics", []))
            except (json.JSONDecodeError, AttributeError):
                self.records = []  # a file cut off by a kill: start it again rather than stop the run
        training = [int(r["episode"]) for r in self.records if r.get("phase") == "training"]
        #: Training episodes recorded so far (the 0-based id of the next one, on resume).
        self.training_episodes = max(training, default=0)
        self.dirty = False

    def _record(self, rows: list[list[Any]], episode: int, trial: int, phase: str) -> None:
        start, end = float(rows[0][TSTAMP]), float(rows[-1][TSTAMP])
        self.records.append(
            {
                "reward_score": round(sum(float(r[REWARD]) for r in rows)),
                "metric_time": round(end * 1000),
                "start_time": round(start * 1000),
                "elapsed_time_in_milliseconds": round((end - start) * 1000),
                "episode": episode,
                "trial": trial,
                "phase": phase,
                "completion_percentage": int(float(rows[-1][PROGRESS])),
                "episode_status": STATUS_LABELS.get(str(rows[-1][STATUS]), "In progress"),
            }
        )
        self.dirty = True

    def training(self, rows: list[list[Any]], episode: int) -> None:
        """Record a training episode.

        Args:
            rows: its sim-trace rows.
            episode: its 0-based id in the sim trace.
        """
        trial = episode % self.per_iteration + 1
        self._record(rows, episode + 1, trial, "training")
        self.training_episodes = max(self.training_episodes, episode + 1)
        if trial == self.per_iteration:
            self.flush()

    def evaluation(self, rows: list[list[Any]]) -> None:
        """Record an evaluation episode (with the last training episode's ``episode`` and ``trial``)."""
        done = self.training_episodes
        self._record(rows, done, (done - 1) % self.per_iteration + 1 if done else 0, "evaluation")
        self.flush()

    def flush(self) -> None:
        """Write the file if records were added since the last write."""
        if not self.dirty:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        body = {"metrics": self.records, "version": METRICS_VERSION, "best_model_metric": "progress"}
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text(json.dumps(body))
        os.replace(tmp, self.path)
        self.dirty = False


_files: dict[Path, TrainingMetricsFile] = {}


def metrics_file(root: Path, per_iteration: int) -> TrainingMetricsFile:
    """The metrics of the model folder ``root`` (one object per folder and process)."""
    path = root / "metrics" / "TrainingMetrics.json"
    if path not in _files:
        _files[path] = TrainingMetricsFile(path, per_iteration)
    return _files[path]


@atexit.register
def _flush_all() -> None:
    for file in _files.values():
        file.flush()
