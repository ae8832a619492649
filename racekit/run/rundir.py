"""The run-directory contract in one place: every path of a run directory, named once.

A run directory (``outputs/<date>/<time>/``, or ``hydra.run.dir=...``) holds ``.hydra/`` (the composed config and
the overrides), ``models/`` (``stage_<i>.zip`` per stage with its replay buffer for off-policy algorithms,
resumable ``ckpt_<steps>.zip`` checkpoints, ``best.zip``, ``final.zip``, ``progress.json``), ``logs/`` (SB3's
loggers per stage, ``episodes.csv``), ``eval/`` (the evaluation at the end of training; ``eval/<name>/`` for each
``racekit evaluate``), ``figures/``, ``error.json`` when the job failed, and the DeepRacer plugin's ``deepracer/``.
Code that reads or writes one of these asks :class:`RunDir` for its path instead of spelling it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

#: The in-progress checkpoints' name prefix (``ckpt_<steps>.zip``), which stage models and finals never start with.
CHECKPOINT_PREFIX = "ckpt_"


@dataclass(frozen=True)
class EvalDir:
    """One evaluation's folder: ``eval/`` of a run, ``eval/<name>/``, or a baseline's ``out=`` folder.

    Args:
        root: the folder.
    """

    root: Path

    @property
    def summary(self) -> Path:
        """``summary.json``: the :class:`~racekit.run.summary.EvalSummary`."""
        return self.root / "summary.json"

    @property
    def trajectories(self) -> Path:
        """``trajectories.csv``: every step of every episode."""
        return self.root / "trajectories.csv"

    @property
    def episodes(self) -> Path:
        """``episodes.csv``: one row per episode."""
        return self.root / "episodes.csv"

    @property
    def path_figure(self) -> Path:
        """``path.png``: the driven paths on the track."""
        return self.root / "path.png"

    @property
    def path_zoom_figure(self) -> Path:
        """``path_zoom.png``: the same, on one section of the track."""
        return self.root / "path_zoom.png"

    @property
    def telemetry(self) -> Path:
        """``telemetry.csv``: each lap's time and speed against distance beside the limit's plan, and the time lost
        against it (``delta_t_s``), over the distance it drove."""
        return self.root / "telemetry.csv"

    @property
    def plan_trace(self) -> Path:
        """``plan_trace.csv``: the limit's plan from rest, time and speed against distance, the whole lap."""
        return self.root / "plan_trace.csv"

    @property
    def telemetry_figure(self) -> Path:
        """``telemetry.png``: the best lap's speed beside the plan's, the delta-time trace, its worst corners."""
        return self.root / "telemetry.png"

    @property
    def gif(self) -> Path:
        """``lap.gif``: one lap (``racekit evaluate ... gif=true``)."""
        return self.root / "lap.gif"


@dataclass(frozen=True)
class RunDir:
    """The layout of one run directory.

    Args:
        root: the run directory.
    """

    root: Path

    # -- .hydra/ ----------------------------------------------------------------------------------------------------

    @property
    def hydra(self) -> Path:
        """``.hydra/``: what Hydra (or ``racekit tune``) records of the composition."""
        return self.root / ".hydra"

    @property
    def overrides(self) -> Path:
        """``.hydra/overrides.yaml``: the run's overrides (what ``resume=`` and ``racekit evaluate`` compose again)."""
        return self.hydra / "overrides.yaml"

    @property
    def config(self) -> Path:
        """``.hydra/config.yaml``: the composed config."""
        return self.hydra / "config.yaml"

    def is_run(self) -> bool:
        """Whether this is a racekit run directory (it has ``.hydra/overrides.yaml``)."""
        return self.overrides.exists()

    # -- models/ ----------------------------------------------------------------------------------------------------

    @property
    def models(self) -> Path:
        """``models/``: the stage models, checkpoints, best and final models and the progress record."""
        return self.root / "models"

    @property
    def progress(self) -> Path:
        """``models/progress.json``: the record naming the current checkpoint
        (:class:`~racekit.run.checkpoints.Progress`)."""
        return self.models / "progress.json"

    def model(self, name: str) -> Path:
        """``models/<name>.zip`` (``best``, ``final``, ``stage_<i>``, or a checkpoint's stem)."""
        return self.models / f"{name}.zip"

    def stage_model(self, stage: int) -> Path:
        """``models/stage_<i>.zip``: the final model of stage ``stage``."""
        return self.model(f"stage_{stage}")

    def stage_replay(self, stage: int) -> Path:
        """``models/stage_<i>_replay_buffer.pkl``: its replay buffer (off-policy algorithms)."""
        return self.models / f"stage_{stage}_replay_buffer.pkl"

    def stage_models(self) -> list[Path]:
        """The ``models/stage_<i>.zip`` there are, in stage order."""
        found = [p for p in self.models.glob("stage_*.zip") if p.stem.split("_", 1)[1].isdigit()]
        return sorted(found, key=lambda p: int(p.stem.split("_", 1)[1]))

    def saved_models(self) -> list[str]:
        """The names of the models there are to evaluate (``models/*.zip`` but the in-progress checkpoints), sorted."""
        return sorted(p.stem for p in self.models.glob("*.zip") if not p.name.startswith(CHECKPOINT_PREFIX))

    def checkpoint(self, steps: int) -> Path:
        """``models/ckpt_<steps>.zip``: a resumable checkpoint after ``steps`` env steps."""
        return self.models / f"{CHECKPOINT_PREFIX}{steps}.zip"

    def checkpoint_replay(self, steps: int) -> Path:
        """``models/ckpt_<steps>_replay_buffer.pkl``: that checkpoint's replay buffer."""
        return self.models / f"{CHECKPOINT_PREFIX}{steps}_replay_buffer.pkl"

    @property
    def best(self) -> Path:
        """``models/best.zip``: the best model of the lap selection."""
        return self.model("best")

    @property
    def final(self) -> Path:
        """``models/final.zip``: the last model of training."""
        return self.model("final")

    # -- logs/ ------------------------------------------------------------------------------------------------------

    @property
    def logs(self) -> Path:
        """``logs/``: SB3's loggers and the episode log."""
        return self.root / "logs"

    @property
    def episodes(self) -> Path:
        """``logs/episodes.csv``: one row per training episode."""
        return self.logs / "episodes.csv"

    @property
    def selection_laps(self) -> Path:
        """``logs/selection_laps.csv``: one row per lap selection's evaluation lap (the learning curve)."""
        return self.logs / "selection_laps.csv"

    def stage_log(self, stage: int, resumed: int = 0) -> Path:
        """``logs/stage_<i>`` (``logs/stage_<i>_resumed<k>`` after the k-th resume): SB3's CSV and TensorBoard."""
        return self.logs / f"stage_{stage}{f'_resumed{resumed}' if resumed else ''}"

    # -- eval/ ------------------------------------------------------------------------------------------------------

    @property
    def eval(self) -> EvalDir:
        """``eval/``: the evaluation at the end of training."""
        return EvalDir(self.root / "eval")

    def evaluation(self, name: str) -> EvalDir:
        """``eval/<name>/``: one ``racekit evaluate``; ``eval/`` itself when ``name`` is empty."""
        return EvalDir(self.root / "eval" / name) if name else self.eval

    @property
    def summary(self) -> Path:
        """``eval/summary.json``: the training's evaluation summary."""
        return self.eval.summary

    # -- figures/, error.json, deepracer/ ---------------------------------------------------------------------------

    @property
    def figures(self) -> Path:
        """``figures/``: the training figures (``episode_reward*.png``)."""
        return self.root / "figures"

    @property
    def episode_reward_figure(self) -> Path:
        """``figures/episode_reward.png``: reward per training episode."""
        return self.figures / "episode_reward.png"

    @property
    def error(self) -> Path:
        """``error.json``: why the job failed."""
        return self.root / "error.json"

    def write_error(self, message: str, kind: str) -> None:
        """Write ``error.json``: ``{"error": message, "type": kind}``.

        Args:
            message: what went wrong (a message or a traceback).
            kind: the error's class name, or ``internal``, ``pruned``, ``interrupted``.
        """
        self.error.write_text(json.dumps({"error": message, "type": kind}))

    @property
    def deepracer(self) -> Path:
        """``deepracer/``: the DeepRacer plugin's model folder (sim traces, the model's files), as deepracer-utils
        reads it."""
        return self.root / "deepracer"
