"""DeepRacer sim-trace logs, in the layout deepracer-utils reads (docs/deepracer.md s4).

Under ``racekit train`` the ``deepracer`` reward term writes, in ``RUN_DIR/deepracer/`` (a DRfC single-worker model
folder, so ``DeepRacerLog(model_folder="RUN_DIR/deepracer")`` finds it):

- ``training-simtrace/{iteration}-iteration.csv``: every training step, with a header of the 19 ``StepMetrics``
  names; an iteration is ``episodes_per_iteration`` episodes (DeepRacer: ``num_episodes_between_training``, 20);
- ``evaluation-{YYYYmmddHHMMSS}/evaluation-simtrace/0-iteration.csv``: the evaluation laps (episodes from the start
  line: the lap selection and the final evaluation), one folder per evaluation env;
- ``logs/training/training-{YYYYmmddHHMMSS}-racekit-robomaker.log``: the training steps as ``SIM_TRACE_LOG:`` lines
  (all 19 fields) after the hyperparameters, action space and sensors, as DeepRacer's training log has them; no
  evaluation step is in it (DeepRacer logs only training steps there either);
- ``logs/evaluation/evaluation-{YYYYmmddHHMMSS}-racekit-robomaker.log``: each evaluation env's steps, likewise;
- ``metrics/TrainingMetrics.json``: one record per episode, training and evaluation (:mod:`racekit_deepracer.metrics`).

Rows are written when an episode ends, so a file only ever holds whole episodes. A resumed run goes on numbering
training episodes after the last one in ``TrainingMetrics.json``.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path
from typing import Any

import numpy as np

from racekit.api import RunDir, StepContext
from racekit_deepracer.metrics import TrainingMetricsFile, metrics_file
from racekit_deepracer.params import StepParams

FIELDS = [
    "episode", "steps", "X", "Y", "yaw", "steer", "throttle", "action", "reward", "done", "all_wheels_on_track",
    "progress", "closest_waypoint", "track_len", "tstamp", "episode_status", "pause_duration",
    "obstacle_crash_counter", "wall_clock",
]  # fmt: skip
#: Termination names of ``termination=deepracer`` that are DeepRacer episode statuses; others map to time_up.
STATUSES = {"off_track", "lap_complete", "crashed", "immobilized", "reversed"}
LINE_FORMAT = "SIM_TRACE_LOG:%d,%d,%.4f,%.4f,%.4f,%.2f,%.2f,%s,%.4f,%s,%s,%.4f,%d,%.2f,%s,%s,%.2f,%d,%.4f"


def run_dir() -> RunDir | None:
    """The Hydra run directory of ``racekit train``, or None outside a Hydra job."""
    try:
        from hydra.core.hydra_config import HydraConfig

        if HydraConfig.initialized():
            return RunDir(Path(HydraConfig.get().runtime.output_dir))
    except Exception:  # hydra not configured in this process: no run directory to log to
        return None
    return None


def closest_waypoint(params: StepParams, i: int) -> int:
    """The Euclidean-nearer of ``closest_waypoints`` to the model point (the sim trace's ``closest_waypoint``)."""
    prev, nxt = (int(k) for k in params.closest_waypoints[i])
    wp = params.geometry.waypoints
    d_prev = np.hypot(wp[prev][0] - params.x[i], wp[prev][1] - params.y[i])
    d_next = np.hypot(wp[nxt][0] - params.x[i], wp[nxt][1] - params.y[i])
    return prev if d_prev <= d_next else nxt


def _stamp(moment: float) -> str:
    return time.strftime("%Y%m%d%H%M%S", time.localtime(moment))


def _evaluation_stamp(root: Path) -> str:
    """A 14-digit timestamp no evaluation folder of ``root`` has yet (a second later while one has it)."""
    moment = time.time()
    while (root / f"evaluation-{_stamp(moment)}").exists():
        moment += 1.0
    return _stamp(moment)


def _training_log(root: Path) -> Path:
    """The training log of ``root``: the one already there (a resumed run appends to it), else a new name."""
    folder = root / "logs" / "training"
    found = sorted(folder.glob("*-robomaker.log"))
    return found[0] if found else folder / f"training-{_stamp(time.time())}-racekit-robomaker.log"


class SimTraceWriter:
    """Buffers each car's episode and, when it ends, appends it to its sim-trace CSV, its log and the metrics.

    Args:
        root: the model folder (``RUN_DIR/deepracer``).
        evaluation: write an evaluation trace (episodes from the start line) instead of a training one.
        episodes_per_iteration: episodes per training CSV.
        log_header: the lines a new log starts with (hyperparameters, action space, sensors).
    """

    def __init__(self, root: Path, evaluation: bool, episodes_per_iteration: int = 20, log_header: str = "") -> None:
        self.root = root
        self.evaluation = evaluation
        self.per_iteration = episodes_per_iteration
        self.metrics: TrainingMetricsFile = metrics_file(root, episodes_per_iteration)
        if evaluation:
            stamp = _evaluation_stamp(root)
            self.folder = root / f"evaluation-{stamp}" / "evaluation-simtrace"
            self.log = root / "logs" / "evaluation" / f"evaluation-{stamp}-racekit-robomaker.log"
        else:
            self.folder = root / "training-simtrace"
            self.log = _training_log(root)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.log.parent.mkdir(parents=True, exist_ok=True)
        if not self.log.exists():
            self.log.write_text(log_header)
        self.episodes = 0 if evaluation else self.metrics.training_episodes
        self.episode: np.ndarray = np.zeros(0, dtype=np.int64)
        self.rows: list[list[list[Any]]] = []

    def _ensure(self, n: int) -> None:
        if len(self.rows) != n:
            self.rows = [[] for _ in range(n)]
            self.episode = np.full(n, -1, dtype=np.int64)

    def record(self, ctx: StepContext, params: StepParams, reward: np.ndarray) -> None:
        """Add this step's row of every car; write out the episodes that ended."""
        n = params.x.shape[0]
        self._ensure(n)
        fired = {name: mask for name, mask in ctx.terminated_by.items() if mask.any()}
        done = np.zeros(n, dtype=bool)
        for mask in fired.values():
            done |= mask
        now = time.time()
        for i in range(n):
            if ctx.steps[i] <= 1 or self.episode[i] < 0:
                self.rows[i] = []
                self.episode[i] = self.episodes
                self.episodes += 1
            status = "prepare" if ctx.steps[i] <= 1 else "in_progress"
            for name, mask in fired.items():
                if mask[i]:
                    status = name if name in STATUSES else "time_up"
                    break
            self.rows[i].append(
                [
                    int(self.episode[i]), float(params.steps[i]), float(params.x[i]), float(params.y[i]),
                    float(params.heading[i]), float(params.steering_angle[i]), float(params.speed[i]),
                    params.action_label[i], float(reward[i]), bool(done[i]), bool(params.all_wheels_on_track[i]),
                    float(params.progress[i]), closest_waypoint(params, i), params.geometry.length, params.sim_time,
                    status, 0.0, 0, now,
                ]
            )  # fmt: skip
            if done[i]:
                self._flush(i)

    def _flush(self, i: int) -> None:
        rows, self.rows[i] = self.rows[i], []
        iteration = 0 if self.evaluation else int(rows[0][0]) // self.per_iteration
        path = self.folder / f"{iteration}-iteration.csv"
        new = not path.exists()
        with open(path, "a", newline="") as handle:
            writer = csv.writer(handle)
            if new:
                writer.writerow(FIELDS)
            writer.writerows(rows)
        with open(self.log, "a") as log:
            for row in rows:
                log.write(LINE_FORMAT % tuple(row) + "\n")
        if self.evaluation:
            self.metrics.evaluation(rows)
        else:
            self.metrics.training(rows, int(rows[0][0]))
