"""``racekit tune``: an Optuna study over reward weights and hyperparameters that survives being interrupted.

::

    racekit tune tune.n_trials=20 'tune.space.reward.steer.beta=uniform(0,1)' \\
        'tune.space.algo.learning_rate=loguniform(1e-4,1e-3)' budget.steps=20000

Arguments starting with ``tune.`` configure the study; every other argument is a ``racekit train`` override that
every trial shares. The search space is ``tune.space.KEY=DISTRIBUTION`` (KEY is any override key, a config group
included) or ``tune.space=FILE.yaml`` (a mapping ``KEY: DISTRIBUTION``); distributions are ``uniform(a,b)``,
``loguniform(a,b)``, ``int(a,b)``, ``intlog(a,b)`` and ``choice(a,b,...)``.

Each trial is a full racekit run in ``TUNE_DIR/trial_<n>/`` (``racekit evaluate`` and ``racekit report`` work on
it, and ``racekit report TUNE_DIR`` compares the trials). The value minimised is :func:`objective_value`: the best
lap time, and without a lap a number worse than any lap that falls as more of the lap is driven. After each
curriculum stage the trial drives one evaluation lap and reports that value; the median pruner stops a trial whose
best value so far is worse than the median of the completed trials at the same stage (never after the last stage:
the run is trained by then).

The study lives in ``TUNE_DIR/study.db`` (SQLite). Running the same command again continues it: ``tune.n_trials``
is the number of finished trials the study should have, so a rerun runs only what is missing; a trial that was
running in a process that is gone (Ctrl-C, ``kill -9``, a crash) is marked failed and its parameters are tried again.

``tune.workers=N`` runs N trials at a time: this process and N-1 worker processes (the same command line, started
with ``multiprocessing``'s spawn) share the study through its storage. Each takes its next trial under a file lock
(``TUNE_DIR/.claim.lock``) only while the finished and running trials are fewer than ``tune.n_trials``, so the study
ends with exactly that many, and TPE's constant liar keeps them from sampling the same point.
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import json
import math
import multiprocessing
import os
import re
import socket
import sys
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from omegaconf import OmegaConf

from racekit.core.config import compose, load_spec
from racekit.core.errors import ConfigError
from racekit.core.extras import require
from racekit.run.rundir import RunDir

NO_LAP_S = 10_000.0
DISTRIBUTIONS = ("uniform", "loguniform", "int", "intlog", "choice")


def objective_value(completion: float, best_lap_s: float | None) -> float:
    """What ``racekit tune`` minimises: the best lap in seconds; without a lap ``NO_LAP_S * (2 - completion)``,
    worse than any lap, and better the more of the lap was driven (the order of
    :func:`racekit.run.evaluation.lap_score`). On a track set the lap is the median pace over its tracks (each
    lap over its ``T_ref``, :func:`racekit.run.set_selection.lap_pace`): lap times of different tracks do not add
    up, and a study on a set ranks its trials by how close to the limit they drive across it.

    Args:
        completion: share of the lap driven (on a set: the mean over its tracks), 0-1.
        best_lap_s: the best lap, s (on a set: the median pace); None without one.
    """
    if best_lap_s is not None:
        return float(best_lap_s)
    return NO_LAP_S * (2.0 - min(max(completion, 0.0), 1.0))


def trial_value(summary: dict[str, Any]) -> float:
    """A finished trial's :func:`objective_value` from its evaluation's ``summary.json``: the best lap on one
    track; on a set, the median pace over the tracks it trained on (a track without a lap counting as infinitely
    slow, so that more than half of them without a lap is no pace at all).

    Args:
        summary: the run's evaluation summary.
    """
    from racekit.run.set_selection import lap_pace
    from racekit.run.track_sets import median_ratio

    tracks = summary.get("tracks")
    if tracks:
        trained = [t for t in tracks if t["trained"]] or tracks
        pace = median_ratio([lap_pace(t["lap_time_s"], t["t_ref_s"], t["track_length_m"]) for t in trained])
        return objective_value(sum(t["completion"] for t in trained) / len(trained), pace)
    lap = summary["lap_time_s"]
    return objective_value(summary["completion"], None if not lap else lap["best"])


@dataclass(frozen=True)
class Dimension:
    """One searched key: ``name`` (an override key), ``kind`` (one of ``DISTRIBUTIONS``), and its arguments."""

    name: str
    kind: str
    args: tuple[Any, ...]

    def suggest(self, trial: Any) -> Any:
        if self.kind == "choice":
            return trial.suggest_categorical(self.name, list(self.args))
        if self.kind in ("int", "intlog"):
            return trial.suggest_int(self.name, int(self.args[0]), int(self.args[1]), log=self.kind == "intlog")
        return trial.suggest_float(self.name, float(self.args[0]), float(self.args[1]), log=self.kind == "loguniform")

    def __str__(self) -> str:
        return f"{self.kind}({','.join(str(a) for a in self.args)})"


def _number(text: str) -> float | int | str:
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def parse_dimension(name: str, text: str) -> Dimension:
    """``loguniform(0.1,10)`` -> a :class:`Dimension`; raises ConfigError naming ``tune.space.<name>``."""
    key = f"tune.space.{name}"
    match = re.fullmatch(r"\s*(\w+)\s*\((.*)\)\s*", str(text))
    if not match or match.group(1) not in DISTRIBUTIONS:
        raise ConfigError(f"{key}={text}: give one of {', '.join(d + '(...)' for d in DISTRIBUTIONS)}")
    kind = match.group(1)
    args = tuple(_number(a.strip()) for a in match.group(2).split(",") if a.strip())
    if kind == "choice":
        if len(args) < 1:
            raise ConfigError(f"{key}={text}: choice needs at least one value")
        return Dimension(name, kind, args)
    if len(args) != 2 or not all(isinstance(a, (int, float)) for a in args):
        raise ConfigError(f"{key}={text}: {kind} needs two numbers, low and high")
    low, high = float(args[0]), float(args[1])
    if not low < high:
        raise ConfigError(f"{key}={text}: low must be below high")
    if kind in ("loguniform", "intlog") and low <= 0:
        raise ConfigError(f"{key}={text}: {kind} needs low > 0")
    if kind in ("int", "intlog") and not all(float(a).is_integer() for a in args):
        raise ConfigError(f"{key}={text}: {kind} needs whole numbers")
    return Dimension(name, kind, args)


@dataclass
class TuneOptions:
    """``tune.*`` arguments.

    Args:
        dir: where the study and its trials live (default ``outputs/tune/<study>``).
        study: the study's name.
        n_trials: finished trials (complete or pruned) the study should have.
        seed: the sampler's seed (offset by the number of trials already in the study, so a rerun draws anew).
        pruner: ``median`` (Optuna's MedianPruner) or ``none``.
        startup_trials: trials the median pruner lets finish before it prunes.
        workers: trials run at a time, each in its own process (this one and ``workers - 1`` started for it).
        space: the searched keys.
        overrides: the ``racekit train`` overrides every trial shares.
    """

    dir: Path | None = None
    study: str = "racekit"
    n_trials: int = 10
    seed: int = 0
    pruner: str = "median"
    startup_trials: int = 2
    workers: int = 1
    space: list[Dimension] = field(default_factory=list)
    overrides: list[str] = field(default_factory=list)

    @property
    def tune_dir(self) -> Path:
        return self.dir if self.dir is not None else Path("outputs") / "tune" / self.study


def parse_args(args: list[str]) -> TuneOptions:
    """Split ``racekit tune`` arguments into :class:`TuneOptions`; raises ConfigError naming the bad argument."""
    options = TuneOptions()
    space: dict[str, Dimension] = {}
    for arg in args:
        key, sep, value = arg.partition("=")
        if not key.startswith("tune."):
            options.overrides.append(arg)
            continue
        if not sep:
            raise ConfigError(f"{arg}: give {key}=VALUE")
        if key.startswith("tune.space."):
            name = key[len("tune.space.") :]
            space[name] = parse_dimension(name, value)
        elif key == "tune.space":
            path = Path(value).expanduser()
            try:
                loaded = yaml.safe_load(path.read_text())
            except (OSError, yaml.YAMLError) as exc:
                raise ConfigError(f"tune.space={value}: cannot read the search space ({exc})") from None
            if not isinstance(loaded, dict):
                raise ConfigError(f"tune.space={value}: expected a mapping KEY: DISTRIBUTION")
            for name, text in loaded.items():
                space[str(name)] = parse_dimension(str(name), str(text))
        elif key == "tune.dir":
            options.dir = Path(value).expanduser()
        elif key == "tune.study":
            options.study = value
        elif key in ("tune.n_trials", "tune.seed", "tune.startup_trials", "tune.workers"):
            try:
                number = int(value)
            except ValueError:
                raise ConfigError(f"{key}={value}: expected a whole number") from None
            if number < (1 if key in ("tune.n_trials", "tune.workers") else 0):
                raise ConfigError(f"{key}={value}: out of range")
            setattr(options, key[len("tune.") :], number)
        elif key == "tune.pruner":
            if value not in ("median", "none"):
                raise ConfigError(f"tune.pruner={value}: use median or none")
            options.pruner = value
        else:
            raise ConfigError(
                f"{key}: unknown tune option (tune.dir, tune.study, tune.n_trials, tune.seed, tune.pruner, "
                "tune.startup_trials, tune.workers, tune.space, tune.space.KEY)"
            )
    if not space:
        raise ConfigError("racekit tune: give a search space: tune.space.KEY=DISTRIBUTION or tune.space=FILE.yaml")
    options.space = list(space.values())
    return options


def _format(value: Any) -> str:
    """An override's value as Hydra parses it back (floats in full precision)."""
    return repr(value) if isinstance(value, float) else str(value)


def _owner_alive(trial_dir: Path) -> bool:
    """Whether the process that ran a trial still runs (on this host; another host's trial is assumed alive)."""
    try:
        owner = json.loads((trial_dir / "owner.json").read_text())
    except (OSError, ValueError):
        return False
    if owner.get("host") != socket.gethostname():
        return True
    try:
        os.kill(int(owner["pid"]), 0)
    except ProcessLookupError:
        return False
    except (PermissionError, KeyError, ValueError):
        return True
    return True


def _mark_interrupted(trial_dir: Path, why: str) -> None:
    if trial_dir.is_dir():
        message = f"interrupted ({why}); its parameters were queued again as a new trial"
        RunDir(trial_dir).write_error(message, "interrupted")


def _release_orphans(study: Any, storage: Any, tune_dir: Path) -> int:
    """Mark failed the trials left RUNNING by a process that is gone, and queue their parameters again."""
    from optuna.trial import TrialState

    released = 0
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        if _owner_alive(tune_dir / f"trial_{t.number}"):
            continue
        storage.set_trial_state_values(t._trial_id, TrialState.FAIL)  # FrozenTrial keeps its storage id private
        study.enqueue_trial(t.params)
        _mark_interrupted(tune_dir / f"trial_{t.number}", "its process stopped")
        released += 1
    return released


def _write_run_config(trial_dir: Path, overrides: list[str]) -> None:
    """``.hydra/overrides.yaml`` and ``config.yaml``, as ``racekit train`` writes them, so the trial is a run
    directory that ``racekit evaluate``, ``racekit report`` and ``resume=`` understand."""
    run = RunDir(trial_dir)
    run.hydra.mkdir(parents=True, exist_ok=True)
    run.overrides.write_text(yaml.safe_dump(overrides, sort_keys=False))
    cfg = compose(overrides)
    run.config.write_text(OmegaConf.to_yaml(cfg))


def make_objective(options: TuneOptions) -> Any:
    """The Optuna objective: one racekit run per trial, a value per stage for the pruner, the final value."""
    # Imported on call: Optuna, and training's torch, SB3 and matplotlib, which parsing the options (and
    # `racekit tune`'s errors for a bad space) must not pay for.
    import optuna

    from racekit.run.evaluation import lap_env, model_policy, run_episodes
    from racekit.run.runner import train
    from racekit.run.set_selection import drive_selection, selection_tracks

    tune_dir = options.tune_dir

    def objective(trial: optuna.Trial) -> float:
        params = {d.name: d.suggest(trial) for d in options.space}
        overrides = [*options.overrides, *(f"{k}={_format(v)}" for k, v in params.items())]
        trial_dir = tune_dir / f"trial_{trial.number}"
        trial_dir.mkdir(parents=True, exist_ok=True)
        (trial_dir / "owner.json").write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname()}))
        spec = load_spec(overrides)  # a value the space allows but the config does not: exit 2, naming the key
        _write_run_config(trial_dir, overrides)
        print(f"racekit tune: trial {trial.number}: {' '.join(f'{k}={_format(v)}' for k, v in params.items())}")
        # A stage's value: one lap from rest, or on a set one on each of its selection tracks (the runner's own,
        # solved before training: read from the cache here).
        on_set = selection_tracks(spec) if spec.track_set.enabled else None
        env = lap_env(spec) if on_set is None else None

        def report_stage(stage: int, model: Any) -> None:
            policy = model_policy(model, spec.eval.deterministic)
            if on_set is not None:
                record = drive_selection(on_set, policy)
                value = objective_value(record["completion"], record["pace"])
            else:
                record = run_episodes(spec, policy, 1, env=env)[0]
                value = objective_value(record["completion"], record["lap_time_s"])
            trial.report(value, stage)
            # After the last stage the run is trained: let it finish its evaluation rather than prune it.
            if stage < len(spec.curriculum.stages) - 1 and trial.should_prune():
                message = f"pruned after stage {stage}: value {value:.2f} (median pruner)"
                RunDir(trial_dir).write_error(message, "pruned")
                raise optuna.TrialPruned(message)

        try:
            summary = train(spec, trial_dir, on_stage_end=report_stage)
        except optuna.TrialPruned:
            raise
        except KeyboardInterrupt:
            # Optuna marks the trial failed; the next run of the same command tries these parameters first.
            trial.study.enqueue_trial(params)
            _mark_interrupted(trial_dir, "Ctrl-C")
            raise
        except ConfigError:
            raise
        except Exception:
            # A crash in one trial (a diverging learner, say) fails that trial, not the study.
            RunDir(trial_dir).write_error(traceback.format_exc(), "internal")
            print(f"racekit tune: trial {trial.number} failed; see {RunDir(trial_dir).error}", file=sys.stderr)
            return math.nan
        lap = summary["lap_time_s"]
        best = None if not lap else lap["best"]
        trial.set_user_attr("completion", summary["completion"])
        trial.set_user_attr("best_lap_s", best)
        trial.set_user_attr("run_dir", str(trial_dir))
        return trial_value(dict(summary))

    return objective


def _storage(tune_dir: Path) -> Any:
    """The study's SQLite storage; a writer waits up to a minute for another process's lock (``tune.workers``)."""
    import optuna

    url = f"sqlite:///{(tune_dir / 'study.db').resolve()}"
    return optuna.storages.RDBStorage(url, engine_kwargs={"connect_args": {"timeout": 60}})


def open_study(options: TuneOptions, worker: int = 0, n_before: int | None = None) -> tuple[Any, Any]:
    """Create or load the study in ``TUNE_DIR/study.db``; a different search space in the same folder is an error.

    Args:
        options: the study's options.
        worker: which of the ``tune.workers`` processes opens it (each samples from its own seed).
        n_before: the trials the study had when the command started (the coordinator counts them once, so every
            worker's seed derives from the same number); None counts them here.
    """
    import optuna

    tune_dir = options.tune_dir
    tune_dir.mkdir(parents=True, exist_ok=True)
    storage = _storage(tune_dir)
    existing = {s.study_name for s in optuna.get_all_study_summaries(storage)}
    pruner: optuna.pruners.BasePruner = (
        optuna.pruners.MedianPruner(n_startup_trials=options.startup_trials, n_warmup_steps=0)
        if options.pruner == "median"
        else optuna.pruners.NopPruner()
    )
    if n_before is None:
        n_before = 0
        if options.study in existing:
            n_before = len(optuna.load_study(study_name=options.study, storage=storage).trials)
    # Worker k > 0 draws from a seed far from those later reruns start at (seed + trials so far), so no two of its
    # startup draws repeat another process's. The constant liar counts the running trials of the other workers as
    # bad results, so TPE does not sample beside them (one worker: nothing else runs, nothing changes).
    sampler = optuna.samplers.TPESampler(
        seed=options.seed + n_before + 100_003 * worker, constant_liar=options.workers > 1
    )
    study = optuna.create_study(
        study_name=options.study, storage=storage, direction="minimize", sampler=sampler, pruner=pruner,
        load_if_exists=True,
    )  # fmt: skip
    space = {d.name: str(d) for d in options.space}
    saved = study.user_attrs.get("space")
    if saved is None:
        study.set_user_attr("space", space)
        study.set_user_attr("overrides", options.overrides)
    elif saved != space or study.user_attrs.get("overrides") != options.overrides:
        raise ConfigError(
            f"tune.dir={tune_dir}: holds study '{options.study}' with another search space or overrides "
            f"({saved}, {study.user_attrs.get('overrides')}); give a new tune.dir or tune.study"
        )
    return study, storage


def finished(study: Any) -> int:
    from optuna.trial import TrialState

    return len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED)))


def write_results(study: Any, tune_dir: Path) -> str:
    """``trials.csv`` and ``best.json`` in the tune folder; return a printable table of the trials."""
    names = [str(k) for k in study.user_attrs.get("space", {})]
    rows = []
    for t in study.trials:
        rows.append(
            {
                "trial": t.number, "state": t.state.name.lower(), "value": t.value,
                "completion": t.user_attrs.get("completion"), "best_lap_s": t.user_attrs.get("best_lap_s"),
                "stages_reported": len(t.intermediate_values), **{n: t.params.get(n) for n in names},
            }
        )  # fmt: skip
    columns = ["trial", "state", "value", "completion", "best_lap_s", "stages_reported", *names]
    with open(tune_dir / "trials.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, columns)
        writer.writeheader()
        writer.writerows({k: "" if v is None else v for k, v in r.items()} for r in rows)
    widths = [max(10, len(c)) for c in columns]
    lines = ["  ".join(f"{c:>{w}}" for c, w in zip(columns, widths, strict=True))]
    for r in rows:
        cells = []
        for c, w in zip(columns, widths, strict=True):
            v = r[c]
            cells.append(f"{'—' if v is None else (f'{v:.4g}' if isinstance(v, float) else v):>{w}}")
        lines.append("  ".join(cells))
    complete = [t for t in study.trials if t.value is not None and t.state.name == "COMPLETE"]
    if complete:
        best = min(complete, key=lambda t: t.value)
        (tune_dir / "best.json").write_text(
            json.dumps({"trial": best.number, "value": best.value, "params": best.params, **best.user_attrs}, indent=2)
        )
        lines.append(f"best: trial {best.number}, value {best.value:.3f}, {best.params}")
    return "\n".join(lines)


@dataclass
class WorkerSlot:
    """What a ``tune.workers`` process is told: its index, the study's trial count at the start, and the trials this
    command may still start (shared by all its processes: a trial that fails is not retried in the same run)."""

    index: int
    n_before: int
    budget: Any  # a multiprocessing Value("i"), or _Budget in the one-process case
    parent: int = 0  # the first process's pid: a worker whose first process is gone (kill -9) starts no more trials


@dataclass
class _Budget:
    value: int


# Set in a worker process before it runs the command line again: tune.main then runs trials only.
_WORKER: WorkerSlot | None = None


@contextlib.contextmanager
def _claim_lock(tune_dir: Path) -> Iterator[None]:
    """One process at a time counts the study's trials and asks for a new one (every racekit tune on the folder)."""
    with open(tune_dir / ".claim.lock", "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _claim(study: Any, options: TuneOptions, budget: Any) -> Any:
    """The next trial to run, or None once the study has ``tune.n_trials`` finished and running ones (or this
    command has started all it may)."""
    from optuna.trial import TrialState

    with _claim_lock(options.tune_dir):
        if budget.value <= 0 or (_WORKER is not None and _WORKER.parent and os.getppid() != _WORKER.parent):
            return None
        states = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING)
        if len(study.get_trials(deepcopy=False, states=states)) >= options.n_trials:
            return None
        budget.value -= 1
        return study.ask()  # RUNNING in the storage before the lock is released: the next count sees it


def run_trials(study: Any, options: TuneOptions, budget: Any) -> None:
    """Run trials until :func:`_claim` gives none: what Optuna's ``optimize`` does per trial, through ask and tell
    (a pruned trial keeps its last stage's value, a NaN value or an exception fails the trial; exceptions go on up).
    """
    import optuna
    from optuna.trial import TrialState

    objective = make_objective(options)
    while (trial := _claim(study, options, budget)) is not None:
        try:
            value = objective(trial)
        except optuna.TrialPruned:
            study.tell(trial, state=TrialState.PRUNED)
            continue
        except BaseException:
            study.tell(trial, state=TrialState.FAIL)
            raise
        if math.isnan(value):
            study.tell(trial, state=TrialState.FAIL)
        else:
            study.tell(trial, value)


def _worker_entry(entry: Callable[[list[str]], int], command_line: list[str], slot: WorkerSlot) -> None:
    """A ``tune.workers`` process: the user's command line again through ``entry`` (racekit's ``main``; its trust,
    config folders and plugins as in the first process), running trials only."""
    global _WORKER
    _WORKER = slot
    sys.exit(entry(command_line))


def _start_workers(
    workers: int, entry: Callable[[list[str]], int], command_line: list[str], n_before: int, budget: Any
) -> list[Any]:
    """Start worker processes 1 .. ``workers - 1`` (this process is worker 0)."""
    context = multiprocessing.get_context("spawn")  # not fork: torch's and numba's thread pools do not survive one
    started = []
    for index in range(1, workers):
        slot = WorkerSlot(index, n_before, budget, os.getpid())
        process = context.Process(target=_worker_entry, args=(entry, command_line, slot), name=f"tune-worker-{index}")
        process.start()
        started.append(process)
    return started


def main(
    args: list[str], command_line: list[str] | None = None, entry: Callable[[list[str]], int] | None = None
) -> int:
    """``racekit tune``: run the trials the study still lacks, then write ``trials.csv`` and ``best.json``.

    Args:
        args: the ``tune.*`` arguments and the shared overrides.
        command_line: the whole ``racekit`` command line (``["tune", ...]``), which the ``tune.workers`` processes
            run again through ``entry``; None (or no ``entry``) runs every trial in this process.
        entry: racekit's command-line ``main`` (handed in by the CLI, which sits beside this module: a worker
            process imports it by reference, so this module never imports the CLI).
    """
    # Imported on call, as in make_objective; without Optuna: exit 2 naming the extra.
    optuna = require("optuna", "tune", "racekit tune")

    options = parse_args(args)
    load_spec(options.overrides)  # the shared overrides must compose before any trial starts
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    if _WORKER is not None:
        study, _ = open_study(options, worker=_WORKER.index, n_before=_WORKER.n_before)
        try:
            run_trials(study, options, _WORKER.budget)
        except KeyboardInterrupt:
            return 130
        return 0
    study, storage = open_study(options)
    tune_dir = options.tune_dir
    released = _release_orphans(study, storage, tune_dir)
    if released:
        print(f"racekit tune: {released} trial(s) left running by a stopped process marked failed, queued again")
    done = finished(study)
    remaining = options.n_trials - done
    workers = min(options.workers, max(remaining, 1)) if command_line is not None and entry is not None else 1
    print(
        f"racekit tune: study '{options.study}' in {tune_dir}: {done} trial(s) done, {max(remaining, 0)} to run"
        + (f", {workers} at a time" if workers > 1 else "")
    )
    started: list[Any] = []
    failed: list[int] = []
    code = 0
    budget: Any  # a shared multiprocessing Value for the worker processes, a plain counter for this one alone
    try:
        if remaining > 0:
            if workers > 1:
                assert command_line is not None and entry is not None
                budget = multiprocessing.get_context("spawn").Value("i", remaining)
                started = _start_workers(workers, entry, command_line, len(study.trials), budget)
            else:
                budget = _Budget(remaining)
            run_trials(study, options, budget)
    except KeyboardInterrupt:
        code = 130
    finally:
        for process in started:
            process.join()
            if process.exitcode:
                failed.append(process.exitcode)
        if failed and not code:
            # A worker's exit 2 (bad input) or 130 (Ctrl-C) is the command's; a crash or a signal is exit 1.
            code = failed[0] if failed[0] in (2, 130) else 1
    if code == 130:
        print(f"\nracekit tune: interrupted; run the same command again to continue the study in {tune_dir}")
        write_results(study, tune_dir)
        return 130
    print(write_results(study, tune_dir))
    print(f"study: {tune_dir / 'study.db'}  trials: {tune_dir / 'trials.csv'}  compare: racekit report {tune_dir}")
    if failed:
        print(f"racekit tune: worker process exit codes {failed} (a negative one is the signal that ended it); "
              "run the same command again to continue the study", file=sys.stderr)  # fmt: skip
    return code
