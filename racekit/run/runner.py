"""The runner: build, train stage by stage, checkpoint, evaluate. One straight function, top to bottom.

Stages run in order, each continuing from the previous stage's model (the thesis's curriculum). A stage's final
model is ``models/stage_<i>.zip``; resumable checkpoints are written every ``checkpoint.every_steps`` and when
interrupted. ``resume=RUN_DIR`` skips finished stages and continues the one in progress from its last checkpoint.
"""

from __future__ import annotations

import csv
import functools
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import Logger, configure
from stable_baselines3.common.vec_env import VecMonitor

from racekit.components.algos import ALGOS, AlgoEntry
from racekit.core.errors import ConfigError
from racekit.core.spec import ExperimentSpec
from racekit.envs.core import track_name
from racekit.envs.start_plan import start_plan_for
from racekit.envs.vec_env import RaceVecEnv
from racekit.run.budget import learn_exactly
from racekit.run.checkpoints import Progress, atomic_write, remove_stale
from racekit.run.demo_buffer import DemoReplayBuffer, NStepDemoReplayBuffer
from racekit.run.demo_hook import Demonstrations, demonstrations_for
from racekit.run.evaluation import Policy, evaluate_model, lap_env, lap_score, model_policy, run_episodes
from racekit.run.figures import plot_training, plot_training_stages
from racekit.run.model_files import load_model, load_replay_buffer
from racekit.run.rewind import rewind, snapshot_best
from racekit.run.rundir import RunDir
from racekit.run.set_selection import SetSelection, drive_selection, selection_score, selection_tracks
from racekit.run.summary import EvalSummary, SummaryExtras
from racekit.run.threads import configure_threads
from racekit.run.track_sets import evaluate_set, training_tracks
from racekit.run.warm_start import clone_behaviour
from racekit.tracks import Track

EPISODE_FIELDS = ["stage", "step", "fraction", "reward", "length", "completion", "lap_time", "termination"]
# logs/selection_laps.csv: env steps, wall seconds since training started (this session's), the lap's completion
# and lap time (empty: not completed).
SELECTION_FIELDS = ["step", "wall_s", "completion", "lap_time_s"]
# On a track set: the mean completion over the selection's tracks, no lap time (they do not add up), the median
# ratio to T_ref, and how many of its tracks it lapped (racekit.run.set_selection).
SET_SELECTION_FIELDS = [*SELECTION_FIELDS, "ratio", "tracks_completed"]


class EpisodeLog(BaseCallback):
    """Appends one CSV row per finished training episode (reward, length, completion, lap time, why it ended)."""

    def __init__(self, path: Path, stage: int, get_fraction: Any) -> None:
        super().__init__()
        self.path, self.stage, self.get_fraction = path, stage, get_fraction
        self.returns: np.ndarray | None = None
        self.lengths: np.ndarray | None = None

    def _on_training_start(self) -> None:
        n = self.training_env.num_envs
        if self.returns is None or len(self.returns) != n:  # a stage learnt in two calls keeps its open episodes
            self.returns, self.lengths = np.zeros(n), np.zeros(n, dtype=np.int64)
        new = not self.path.exists() or self.path.stat().st_size == 0
        self.handle = open(self.path, "a", newline="")  # noqa: SIM115  # open across callbacks, closed at the end
        self.writer = csv.writer(self.handle)
        if new:
            self.writer.writerow(EPISODE_FIELDS)
            self.handle.flush()  # a run killed before its first episode ends keeps the header

    def _on_step(self) -> bool:
        assert self.returns is not None and self.lengths is not None
        self.returns += self.locals["rewards"]
        self.lengths += 1
        for i in np.flatnonzero(self.locals["dones"]):
            info = self.locals["infos"][i]
            lap = info.get("lap_time")
            self.writer.writerow(
                [
                    self.stage,
                    self.num_timesteps,
                    f"{self.get_fraction():.4f}",
                    f"{self.returns[i]:.4f}",
                    int(self.lengths[i]),
                    f"{info.get('completion', float('nan')):.4f}",
                    "" if lap is None else f"{lap:.3f}",
                    info.get("termination", ""),
                ]
            )
            self.handle.flush()  # a killed run keeps every episode it finished
            self.returns[i], self.lengths[i] = 0.0, 0
        return True

    def _on_training_end(self) -> None:
        self.handle.close()


class Checkpointer(BaseCallback):
    """Calls ``save(model)`` every ``every`` env steps (a resumable checkpoint)."""

    def __init__(self, save: Callable[[BaseAlgorithm], None], every: int) -> None:
        super().__init__()
        self.save, self.every = save, every

    def _on_training_start(self) -> None:
        self.last = self.num_timesteps

    def _on_step(self) -> bool:
        if self.num_timesteps - self.last >= self.every:
            self.last = self.num_timesteps
            self.save(self.model)
        return True


class WallClock(BaseCallback):
    """Stops training once ``budget.wall_s`` seconds have passed since ``started``."""

    def __init__(self, started: float, wall_s: float) -> None:
        super().__init__()
        self.started, self.wall_s, self.expired = started, wall_s, False

    def _on_step(self) -> bool:
        if time.time() - self.started >= self.wall_s:
            self.expired = True
            return False
        return True


class BestLap(BaseCallback):
    """Every ``every`` env steps of a stage, drives one evaluation lap and keeps the best model as ``best.zip``.

    The clock counts from the stage's start, and the step of the last lap is in the progress record
    (``selected_at``), so a resumed run drives its laps at the steps the uninterrupted run does.

    On a track set it drives one lap on each of the set's selection tracks instead and keeps the model with the
    best :func:`~racekit.run.set_selection.selection_score` (:mod:`racekit.run.set_selection` says which tracks and
    why); ``logs/selection_laps.csv`` then also has each selection's median ``ratio`` and how many tracks it lapped.

    Args:
        spec: the experiment.
        run: the run directory.
        progress: the run's progress record (its ``best`` and ``selected_at`` are updated, and saved with the
            next checkpoint).
        every: env steps between selection laps.
        track: ``spec``'s track, already built.
        started: when training started, less the seconds of earlier sessions (``selection_laps.csv``'s clock).
        begin: env steps at the stage's start.
        on_set: the set's selection tracks (:func:`~racekit.run.set_selection.selection_tracks`); None on one track.
    """

    def __init__(
        self,
        spec: ExperimentSpec,
        run: RunDir,
        progress: Progress,
        every: int,
        track: Track,
        started: float,
        begin: int,
        on_set: SetSelection | None = None,
    ) -> None:
        super().__init__()
        self.spec, self.run, self.progress, self.every, self.started = spec, run, progress, every, started
        self.begin = begin
        self.on_set = on_set
        self.env = lap_env(spec, track=track) if on_set is None else None

    def _due(self) -> bool:
        """Whether a multiple of ``every`` steps since the stage's start was crossed since the last lap."""
        last = self.progress.selected_at
        last = last if last is not None and last >= self.begin else self.begin
        return (self.num_timesteps - self.begin) // self.every > (last - self.begin) // self.every

    def _on_training_start(self) -> None:
        if self._due():  # resumed from a Ctrl-C checkpoint that cut this step's lap short: drive it now
            self._select()

    def catch_up(self, model: BaseAlgorithm) -> None:
        """Drive the lap a Ctrl-C cut short at the stage's last step (the stage then has no step left to train)."""
        self.init_callback(model)
        self.num_timesteps = model.num_timesteps
        if self._due():
            self._select()

    def _on_step(self) -> bool:
        if self._due():
            self._select()
        return True

    def _select(self) -> None:
        """Drive the lap (or the set's laps), log it, keep the model if it is the best so far. The record
        (``progress.json``) takes the lap with the next checkpoint or stage end, with a hard link of ``best.zip``: a
        resume from an earlier record goes back to that record's best and drives the later laps again."""
        policy = model_policy(self.model, self.spec.eval.deterministic)
        best = self.progress.best
        if self.on_set is None:
            record = run_episodes(self.spec, policy, 1, env=self.env)[0]
            lap = record["lap_time_s"]
            self._log([f"{record['completion']:.4f}", "" if lap is None else f"{lap:.3f}"], SELECTION_FIELDS)
            if best is None or lap_score(record) > lap_score(best):
                self._keep({"completion": record["completion"], "lap_time_s": record["lap_time_s"]})
        else:
            record = drive_selection(self.on_set, policy)
            ratio = record["ratio"]
            self._log(
                [f"{record['completion']:.4f}", "", "" if ratio is None else f"{ratio:.4f}",
                 f"{record['tracks_completed']}/{len(self.on_set)}"],
                SET_SELECTION_FIELDS,
            )  # fmt: skip
            if best is None or selection_score(record) > selection_score(best):
                self._keep({k: record[k] for k in ("completion", "lap_time_s", "ratio", "pace", "tracks")})
        self.progress.selected_at = self.num_timesteps  # last: a lap cut short is driven again

    def _log(self, cells: list[str], fields: list[str]) -> None:
        """One row of ``logs/selection_laps.csv`` (the step and wall time, then ``cells``)."""
        new = not self.run.selection_laps.exists() or self.run.selection_laps.stat().st_size == 0
        with open(self.run.selection_laps, "a", newline="") as handle:
            writer = csv.writer(handle)
            if new:
                writer.writerow(fields)
            writer.writerow([self.num_timesteps, f"{time.time() - self.started:.1f}", *cells])

    def _keep(self, best: dict[str, Any]) -> None:
        """Save the model as ``best.zip`` and note ``best`` (with the step) in the progress record."""
        atomic_write(self.run.best, self.model.save, suffix=".zip", record_in=self.run.root)
        self.progress.best = {**best, "step": self.num_timesteps}


def make_model(
    spec: ExperimentSpec, entry: AlgoEntry, env: Any, total_steps: int, demos: Demonstrations | None = None
) -> BaseAlgorithm:
    """A new model of the spec's algorithm on ``env``.

    Args:
        spec: the experiment (its algorithm's parameters, seed and device).
        entry: the algorithm's registry entry, built from ``spec.algo.params``.
        env: the (vectorised) env to learn on.
        total_steps: the run's total env steps (for schedules over the whole run).
        demos: demonstrations to mix into every minibatch (``spec.demo.share`` of it); off-policy learners only.
    """
    n_actions = int(np.prod(env.action_space.shape or (1,)))
    kwargs = entry.kwargs(spec.algo.params, n_actions, total_steps)
    if demos is not None and spec.demo.share > 0:
        if not entry.off_policy:
            raise ConfigError(
                f"demo.share={spec.demo.share:g}: {spec.algo.type} learns from its own rollouts only; demonstrations "
                "reach an on-policy learner as a behaviour-cloning warm start (demo=baseline_bc, or demo.share=0 "
                "demo.bc_steps=N)"
            )
        n_step = kwargs.get("replay_buffer_kwargs", {})
        kwargs["replay_buffer_class"] = NStepDemoReplayBuffer if n_step else DemoReplayBuffer
        kwargs["replay_buffer_kwargs"] = {**n_step, "demonstrations": demos, "share": spec.demo.share}
    policy = policy_for(spec.algo.params.policy, env.observation_space)
    if policy != "CnnPolicy" and spec.algo.params.policy_kwargs.cnn is not None:
        raise ConfigError(
            f"algo.policy_kwargs.cnn={spec.algo.params.policy_kwargs.cnn}: a CNN reads a camera's image; this "
            "observation is a vector (drop the key, or use observation=deepracer_camera)"
        )
    model = entry.cls(policy, env, seed=spec.seed, device=spec.device, **kwargs)
    # Without a logger of its own, every learn() makes an empty SB3-<time> folder in the temp folder (hundreds from a
    # sweep or the tests). A training stage sets its CSV/TensorBoard logger (train); everything else logs nowhere.
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def policy_for(name: str, space: Any) -> str:
    """The SB3 policy for ``space``: ``CnnPolicy`` for an image (a camera's uint8 ``(C, H, W)`` box), whether
    ``name`` is the default ``MlpPolicy`` or ``CnnPolicy``; ``name`` otherwise.

    Raises:
        ConfigError: ``CnnPolicy`` on a vector observation.
    """
    image = len(space.shape or ()) == 3 and space.dtype == np.uint8
    if image:
        return "CnnPolicy"
    if name == "CnnPolicy":
        raise ConfigError(
            f"algo.policy=CnnPolicy needs an image observation (a camera: observation=deepracer_camera); this "
            f"observation is a vector of {int(np.prod(space.shape))} values: use algo.policy=MlpPolicy"
        )
    return name


def train(
    spec: ExperimentSpec,
    run_dir: Path,
    on_stage_end: Callable[[int, BaseAlgorithm], None] | None = None,
    on_ready: Callable[[], None] | None = None,
) -> EvalSummary:
    """Train ``spec`` in ``run_dir`` (resuming whatever is there), evaluate, and return the summary.

    Args:
        spec: the experiment.
        run_dir: the run directory.
        on_stage_end: called with the stage's index and model after each stage is saved (``racekit tune`` reports
            an intermediate value there and may stop the run by raising).
        on_ready: called once the run is built and its checkpoint loaded, before anything in ``run_dir`` is
            changed (the command line writes the run's record there: a refused resume leaves the run as it was).
    """
    print(configure_threads(spec).line(), flush=True)
    run = RunDir(run_dir)
    progress = Progress.load(run.progress)
    stages = spec.curriculum.stages
    stage_steps = spec.curriculum.scaled(spec.budget.steps)
    total_steps = sum(stage_steps)
    progress.check(run.progress, stage_steps)
    resumed = bool(progress.total_steps or progress.completed_stages)
    if resumed:
        print(f"racekit: resuming {run_dir} at stage {progress.stage}, {progress.total_steps} steps done")

    # -- build -------------------------------------------------------------------------------------------------
    entry: AlgoEntry = ALGOS.get(spec.algo.type).factory(spec.algo.params)
    raw_env = RaceVecEnv(spec, spec.n_envs, seed=spec.seed)
    env = VecMonitor(raw_env)
    track = raw_env.core.track  # built once: the selection laps and the evaluation drive the same one
    if spec.curriculum.random_start.enabled and spec.curriculum.random_start.from_plan:
        # Each track's own plan (a set's members each on their own spec, as their limits are solved and cached).
        members = spec.per_track()
        if len(members) > 1:
            print(
                f"racekit: the limit's plan of each of the set's {len(members)} tracks: read from the cache, or "
                "solved once (seconds to minutes a track on first use)",
                flush=True,
            )
        plans = []
        for i, ((member, alone), t) in enumerate(zip(members, raw_env.core.tracks, strict=True)):
            plan = start_plan_for(alone, t)
            plans.append(plan)
            where = f" on {member} ({i + 1}/{len(members)})" if len(members) > 1 else ""
            print(
                f"racekit: training starts on the limit's plan{where} ({len(plan)} points)"
                if plan is not None
                else f"racekit: no plan of the limit for this backend{where}: training starts on the centre line",
                flush=True,
            )
        raw_env.core.set_start_plans(plans)
    model: BaseAlgorithm | None = None

    def save_checkpoint(model: BaseAlgorithm, stage: int) -> None:
        """Model, then replay buffer, then the record naming them: a crash at any point leaves a usable record."""
        steps = model.num_timesteps
        path = run.checkpoint(steps)
        atomic_write(path, model.save, suffix=".zip", record_in=run.root)
        replay = None
        if entry.off_policy:
            replay = run.checkpoint_replay(steps)
            atomic_write(replay, model.save_replay_buffer, suffix=".pkl", record_in=run.root)  # type: ignore[attr-defined]
        progress.stage, progress.total_steps = stage, steps
        progress.stage_steps = steps - stage_begin
        # The record names files relative to models/, so a run directory can be moved and still resume.
        progress.checkpoint, progress.replay_buffer = path.name, replay.name if replay else None
        progress.fraction = raw_env.core.fraction
        progress.wall_s = session_wall()
        kept_best = snapshot_best(run, progress, steps)
        progress.save(run.progress)
        remove_stale(run, {path.name, replay.name if replay else "", kept_best or ""})

    demos = None
    if spec.demo.source != "none":
        demos = demonstrations_for(spec, track)
        best = f", best lap {min(demos.laps):.2f} s" if demos.laps else ""
        uses = [f"{spec.demo.share:.0%} of every minibatch"] if spec.demo.share > 0 else []
        uses += [f"{spec.demo.bc_steps} steps of behaviour cloning first"] if spec.demo.bc_steps else []
        print(
            f"racekit: demonstrations ({spec.demo.source}): {len(demos)} transitions, {len(demos.laps)} laps{best}; "
            f"{' and '.join(uses)} (not pure RL)",
            flush=True,
        )

    def fresh() -> BaseAlgorithm:
        """A new model from the config: what stands for a saved model's pickled parts when they are not trusted."""
        return make_model(spec, entry, env, total_steps, demos)

    def first_model() -> BaseAlgorithm:
        """The model the run goes on from: the checkpoint, the last finished stage's, the final one, or a new one."""
        todo = [i for i in range(len(stages)) if i not in progress.completed_stages]
        if progress.finished or not todo:  # training is over: the run is being evaluated again
            path = run.final if run.final.exists() else run.stage_model(len(stages) - 1)
            return load_model(entry, path, env, spec.device, run.root, fresh)
        i = todo[0]
        if progress.stage == i and progress.checkpoint:
            model = load_model(entry, run.models / progress.checkpoint, env, spec.device, run.root, fresh)
            if progress.replay_buffer:
                load_replay_buffer(model, run.models / progress.replay_buffer, run.root)
            return model
        if i > 0:
            model = load_model(entry, run.stage_model(i - 1), env, spec.device, run.root, fresh)
            if entry.off_policy and run.stage_replay(i - 1).exists():
                load_replay_buffer(model, run.stage_replay(i - 1), run.root)
            return model
        model = make_model(spec, entry, env, total_steps, demos)
        if demos is not None and spec.demo.bc_steps:

            def relabel(policy: Policy, round_: int) -> Demonstrations:
                # Each round's episodes start where no earlier round's did (their own seeds).
                own_seed = spec.model_copy(update={"seed": spec.seed + 1000 * (round_ + 1)})
                return demonstrations_for(own_seed, track, policy)

            report = clone_behaviour(model, demos, spec.demo.bc_steps, spec.seed, relabel, spec.demo.dagger_rounds)
            print(report.line(), flush=True)
        return model

    # -- accept the run, then take back what a killed session did after its record --------------------------------
    model = first_model()
    if on_ready is not None:
        on_ready()
    run.models.mkdir(parents=True, exist_ok=True)
    run.logs.mkdir(parents=True, exist_ok=True)
    if resumed:
        progress.resumed += 1
    elif run.stage_log(0).exists():
        shutil.rmtree(run.stage_log(0))  # a session killed before its first record: its logs are of nothing kept
    rewind(run, progress)
    # Training time over the sessions: this one's, after the earlier ones' up to the record.
    session_start = time.time()

    def session_wall() -> float:
        return progress_wall + time.time() - session_start

    progress_wall = progress.wall_s

    # A set's selection tracks and their limits, before the clock starts (a circuit's first solve takes minutes).
    on_set = selection_tracks(spec) if spec.track_set.enabled and spec.eval.select_every_steps else None

    # -- train, stage by stage ---------------------------------------------------------------------------------
    stage_begin = 0
    started = session_start - progress_wall
    for i, (stage, steps) in enumerate(zip(stages, stage_steps, strict=True)):
        if progress.finished:
            break
        if i in progress.completed_stages:
            continue
        fraction = progress.fraction if (progress.stage == i and progress.fraction is not None) else stage.fraction
        raw_env.set_stage(fraction, stage.increment, stage.final_fraction, spec.curriculum.random_start)
        done_in_stage = progress.stage_steps if progress.stage == i else 0
        stage_begin = model.num_timesteps - done_in_stage
        remaining = steps - done_in_stage
        name = track_name(spec)
        label = f"{spec.track.type} track '{name}'" if name else f"{spec.track.type} track"
        if spec.track_set.enabled:  # each car's own track of the set
            label = f"each car's track of [{', '.join(spec.track_set.tracks)}]"
        print(
            f"racekit: stage {i + 1}/{len(stages)}: {fraction:.0%} of {label}, "
            f"{remaining} steps{' (resumed)' if done_in_stage else ''}",
            flush=True,
        )
        selection = None
        if spec.eval.select_every_steps and stage.fraction >= 1.0:
            selection = BestLap(spec, run, progress, spec.eval.select_every_steps, track, started, stage_begin, on_set)
        if remaining <= 0 and selection is not None:
            selection.catch_up(model)
        if remaining > 0:
            formats = [f for f, on in (("csv", spec.log.csv), ("tensorboard", spec.log.tensorboard)) if on]
            model.set_logger(configure(str(run.stage_log(i, progress.resumed)), formats))
            model._last_obs = None  # type: ignore[assignment]  # start fresh episodes at the new stage's fraction
            # The selection lap before the checkpoint of the same step: the checkpoint then keeps its result.
            callbacks: list[BaseCallback] = [EpisodeLog(run.episodes, i, lambda: raw_env.core.fraction)]
            if selection is not None:
                callbacks.append(selection)
            callbacks.append(Checkpointer(functools.partial(save_checkpoint, stage=i), spec.checkpoint.every_steps))
            clock = WallClock(started, spec.budget.wall_s) if spec.budget.wall_s else None
            if clock is not None:
                callbacks.append(clock)
            try:
                learn_exactly(  # whole rollouts and a shortened last one: the stage trains `remaining` steps
                    model,
                    remaining,
                    callback=CallbackList(callbacks),
                    reset_num_timesteps=False,
                    progress_bar=spec.log.progress_bar and sys.stderr.isatty(),
                )
            except KeyboardInterrupt:
                save_checkpoint(model, i)
                print(f"\nracekit: interrupted; checkpoint saved. Resume with: racekit train resume={run_dir}")
                raise
        # The stage's model and buffer, then the record that it is done.
        atomic_write(run.stage_model(i), model.save, suffix=".zip", record_in=run.root)
        if entry.off_policy:
            atomic_write(run.stage_replay(i), model.save_replay_buffer, suffix=".pkl", record_in=run.root)  # type: ignore[attr-defined]
        progress.completed_stages.append(i)
        progress.stage, progress.stage_steps, progress.fraction = i + 1, 0, None
        progress.total_steps, progress.checkpoint, progress.replay_buffer = model.num_timesteps, None, None
        progress.wall_s = session_wall()
        kept_best = snapshot_best(run, progress, model.num_timesteps)
        progress.save(run.progress)
        remove_stale(run, {kept_best or ""})
        if on_stage_end is not None:
            on_stage_end(i, model)
        if remaining > 0 and clock is not None and clock.expired:
            print(f"racekit: budget.wall_s={spec.budget.wall_s:g} s reached at {model.num_timesteps} steps", flush=True)
            break

    if not progress.finished:
        atomic_write(run.final, lambda tmp: model.save(tmp), suffix=".zip", record_in=run.root)
        progress.finished, progress.wall_s = True, session_wall()
        progress.save(run.progress)
        remove_stale(run, set())  # the best's hard links: a finished run is never rewound
    train_seconds = progress.wall_s

    # -- evaluate ----------------------------------------------------------------------------------------------
    # The last model, unless lap selection kept a better one (then final.zip is still the last model).
    chosen, model_eval = "final", model
    if progress.best is not None and run.best.exists():
        chosen, model_eval = "best", load_model(entry, run.best, None, spec.device, run.root, fresh)
    extras: SummaryExtras = {"model": chosen}
    if demos is not None:
        extras["demonstrations"] = {
            "source": spec.demo.source, "transitions": len(demos), "share": spec.demo.share,
            "laps_s": [round(lap, 3) for lap in demos.laps], "bc_steps": spec.demo.bc_steps,
            "dagger_rounds": spec.demo.dagger_rounds,
        }  # fmt: skip
    if progress.best is not None:
        extras["selection"] = progress.best
    extras["train"] = {"steps": int(model.num_timesteps), "wall_time_s": round(train_seconds, 1), "stages": len(stages)}
    if spec.track_set.enabled:  # every track of the set alone, each in eval/tracks/<name>/
        summary = evaluate_set(spec, model_eval, run.eval, training_tracks(spec), extras=extras)
    else:
        summary = evaluate_model(spec, model_eval, run.eval, track=track, extras=extras)
    try:
        plot_training(run.episodes, run.episode_reward_figure)
        plot_training_stages(run.episodes, run.figures, [st.fraction for st in stages])
    except FileNotFoundError:
        pass
    env.close()
    return summary
