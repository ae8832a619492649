"""The ``racekit`` command: ``train``, ``evaluate``, ``list``.

``racekit train`` hands its arguments to Hydra, so every Hydra feature works: overrides, ``-m`` multirun,
launchers (``hydra/launcher=joblib``), ``hydra.run.dir=...``, and Hydra's flags (``--cfg job``, ``--info``,
``--help``, ``--config-dir``, ...) before or after the overrides. The commands that compose a config without a Hydra
job (``evaluate``, ``optimal``, ``tune``) take the same flags: ``--cfg``/``--info``/``--help`` show, through Hydra
itself, the config the command would use, and ``--config-dir`` adds a config folder. User mistakes end with exit
code 2 and a message naming the key or file; a run interrupted by Ctrl-C saves a checkpoint and exits 130.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import re
import sys
import time
import traceback
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf

from racekit.core import trust

# The core layer is what every command loads anyway (main() loads the plugins, `racekit list` the catalog);
# each command imports its own heavier modules (torch, SB3, matplotlib, CasADi) when it runs.
from racekit.core.catalog import check_choices, check_keys, render
from racekit.core.config import (
    add_config_dir,
    check_options,
    check_run_config,
    clear_config_dirs,
    load_spec,
    register_search_path,
    split_hydra_args,
    to_container,
)
from racekit.core.errors import CheckpointError, ConfigError, RacekitError
from racekit.core.plugins import load_plugins
from racekit.core.spec import validate_config
from racekit.run.record import (
    NO_HYDRA_RECORD,
    UsedRunDirError,
    check_unused,
    check_unused_sweep,
    not_a_run,
    own_overrides,
    read_overrides,
    write_record,
)
from racekit.run.rundir import EvalDir, RunDir
from racekit.tools.arguments import writable_folder

USAGE = """usage: racekit COMMAND [ARGS]

commands:
  train [OVERRIDES...]             train an experiment (Hydra overrides, -m for a sweep)
  evaluate RUN_DIR [OVERRIDES...]  evaluate a run (track=, vehicle=A,B, backend=, episodes=N,
                                   model=best|final|stage_K|stages, zoom=S0:S1, gif=true)
  report DIR                       tables and figures over a run or a multirun (per member, per stage, per car)
  tune [tune.KEY=...] [OVERRIDES]  an Optuna study over reward weights and hyperparameters (resumable)
  optimal [OVERRIDES...]           the physical limit of a car on a track (track=, vehicle=, ds=, out=, max_iter=,
                                   check_mesh=false; a set, track_set= or track=[a,b]: every track, jobs=N at once)
  evaluate controller=baseline [OVERRIDES...]  drive the optimal line with a tracking controller
  list [GROUP]                     every config option and registered component, with its source
  bench [track=NAME] [quick=true]  simulator and training throughput, beside references measured in the same run
  bench cold_start [repeats=N]     start-up of fresh processes (the env alone, racekit list) against python's own

examples:
  racekit train
  racekit train reward=thesis_speed2 curriculum=stages8 budget.steps=20000
  racekit train -m seed=1,2,3 hydra/launcher=joblib
  racekit train resume=outputs/2026-12-15/10-31-07
  racekit evaluate outputs/2026-12-15/10-31-07 vehicle=bastion episodes=3
  racekit evaluate outputs/2026-12-15/10-31-07 model=stages gif=true
  racekit report outputs/multirun/2026-12-15/10-40-00
  racekit tune tune.n_trials=20 'tune.space.reward.steer.beta=uniform(0,1)' budget.steps=20000
  racekit optimal track=spielberg vehicle=etk800
  racekit train experiment=thesis --cfg job       (Hydra's flags, before or after the overrides)
"""

_task_started = False
# The sweep members of this process that failed (a launcher running members here: Hydra's basic one).
_failed_members: list[Path] = []
# The command line main() was given: `racekit tune tune.workers=N` starts its worker processes with it again.
_command_line: list[str] = []


def _fail(exc: RacekitError) -> None:
    print(f"racekit: error: {exc}", file=sys.stderr)


@hydra.main(version_base="1.3", config_path="pkg://racekit.conf", config_name="train")
def _train_task(cfg: DictConfig) -> float | None:
    """One Hydra job: validate, train, evaluate. Returns the best lap time (for sweepers), None without a lap."""
    global _task_started
    _task_started = True
    # Imported in the job, not at the top: training's modules (torch, SB3) are what `racekit list` must not load.
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from racekit.run.evaluation import format_summary
    from racekit.run.runner import train
    from racekit.run.track_sets import format_set_summary

    hydra_cfg = HydraConfig.get()
    run_dir = Path(hydra_cfg.runtime.output_dir)
    run = RunDir(run_dir)
    multirun = hydra_cfg.mode == RunMode.MULTIRUN
    # A single run's record is racekit's to write, once the run is accepted (racekit.run.record); a sweep's
    # members keep Hydra's.
    writes_record = not multirun and NO_HYDRA_RECORD in list(hydra_cfg.overrides.hydra)
    resuming = cfg.get("resume") is not None
    accepted: list[bool] = []

    def accept() -> None:
        """The run is built (and its checkpoint loaded): from here on this job's config is the run's."""
        own = own_overrides(list(hydra_cfg.overrides.task))
        if not resuming or read_overrides(run) != own:  # a plain resume=RUN leaves the record as it was
            write_record(run, cfg, hydra_cfg, own)
        accepted.append(True)

    try:
        load_plugins()  # again: a launcher may run this job in a fresh process
        # A sweep member composes its own config: no _target_ or callbacks in it either (racekit.core.trust).
        trust.check_data({**to_container(cfg), "hydra": OmegaConf.to_container(hydra_cfg)})
        if writes_record and not resuming:
            check_unused(run)  # a new run never lands on another one's models and record
        trust.allow([], run=run_dir)  # code this job is allowed to run is recorded in its run (resume needs no flag)
        spec = validate_config(to_container(cfg))
        summary = train(spec, run_dir, on_ready=accept if writes_record else None)
    except RacekitError as exc:
        _fail(exc)
        # A refused resume, or a new run refused in a used folder, leaves that run's files as they were.
        if accepted or not writes_record or not (resuming or isinstance(exc, UsedRunDirError)):
            run.write_error(str(exc), type(exc).__name__)
        if multirun:
            _failed_members.append(run_dir)
            return None
        raise SystemExit(exc.exit_code) from None
    except Exception:
        if accepted or not writes_record or not resuming:
            run.write_error(traceback.format_exc(), "internal")
        raise
    run.error.unlink(missing_ok=True)  # an earlier session's failure, resumed and finished since
    print(format_set_summary(summary) if "track_set" in summary else format_summary(summary))
    figures = run.eval.root / "tracks" / "NAME" / "path.png" if "track_set" in summary else run.eval.path_figure
    print(f"run directory: {run_dir}\n  summary: {run.summary}\n  figures: {figures}, {run.episode_reward_figure}")
    lap = summary["lap_time_s"]
    return float(lap["best"]) if lap else None


def _resume_overrides(overrides: list[str]) -> list[str]:
    """``resume=RUN_DIR``: the run's own overrides again, in its own directory, plus any new ones after them."""
    resume = [o for o in overrides if o.startswith("resume=")]
    if not resume:
        return overrides
    run_dir = Path(resume[-1].split("=", 1)[1]).expanduser()
    run = RunDir(run_dir)
    if not run.is_run():
        raise CheckpointError(f"resume={not_a_run(run)}")
    saved = read_overrides(run)
    keep = [o for o in saved if not o.startswith(("resume=", "hydra.run.dir=", "hydra.searchpath="))]
    extra = [o for o in overrides if not o.startswith("resume=")]
    return [*keep, *extra, f"resume={run_dir}", f"hydra.run.dir={run_dir}"]


# Hydra's flags that only show something (the config, the defaults, the help) and run nothing.
_SHOW_FLAGS = ("cfg", "info", "help", "hydra_help", "version", "shell_completion")


def _hydra_flags(args: list[str]) -> tuple[list[str], list[str]]:
    """Split ``args`` into Hydra's flags and the overrides; ``--config-dir DIR`` is taken here, for every command.

    racekit's SearchPathPlugin adds the folder (where Hydra's own ``--config-dir`` would put it), so ``train`` and
    the commands that compose without a Hydra job find the same options, and ``racekit list``'s catalog knows them.
    """
    flags, overrides = split_hydra_args(args)
    kept: list[str] = []
    i = 0
    while i < len(flags):
        name, equals, value = flags[i].partition("=")
        if name in ("--config-dir", "-cd"):
            if not equals:
                i += 1
                if i >= len(flags):
                    raise ConfigError(f"{name}: give the folder: {name} DIR")
                value = flags[i]
            add_config_dir(value)
        else:
            kept.append(flags[i])
        i += 1
    return kept, overrides


def _parse_flags(flags: list[str]) -> Any:
    """Hydra's flags as Hydra's parser reads them; the combinations Hydra refuses with a traceback are exit 2."""
    from hydra._internal.utils import get_args_parser  # Hydra's parser, to read the flags as Hydra does

    parsed = get_args_parser().parse_args(flags)
    shown = parsed.cfg is not None or parsed.help
    if parsed.resolve and not shown:
        raise ConfigError("--resolve: only with --cfg or --help (it resolves the config they show)")
    given = {"--run": parsed.run, "--multirun": parsed.multirun, "--cfg": parsed.cfg, "--info": parsed.info,
             "--shell-completion": parsed.shell_completion}  # fmt: skip
    commands = [flag for flag, on in given.items() if on]
    if len(commands) > 1:
        raise ConfigError(f"{' and '.join(commands)}: give only one of --run, --multirun, --cfg, --info")
    return parsed


@contextlib.contextmanager
def _process_state_kept() -> Iterator[None]:
    """Undo what a Hydra app leaves behind in the calling process: ``sys.argv`` and the logging setup, and keep the
    caller's log handlers open through it.

    Hydra's ``--info`` adds a root handler bound to the ``sys.stdout`` of that moment and sets the root logger to
    DEBUG; a job adds its own handlers. In a process that goes on after ``main()`` (a test, a notebook), a later
    log record would be written through them: at DEBUG (numba logs every compilation) and, once that stdout is
    closed (a test's captured stream), as a "Logging error ... I/O operation on closed file" on stderr.

    Hydra configures its logging with ``logging.config.dictConfig``, which first closes every handler of the
    process (``logging._handlerList``), the caller's too. One of them closes more than itself: absl's handler
    (absl comes with TensorBoard, which SB3's logger imports) closes the stream it was made with, the
    ``sys.stderr`` of its import, unless that is still ``sys.stderr``. In a pytest worker that stream is pytest's
    own capture file, and every later test on the worker failed in pytest's capture ("I/O operation on closed
    file"). The handlers that exist before the app are hidden from that list while it runs and put back after.
    """
    root = logging.getLogger()
    argv, handlers, level = list(sys.argv), list(root.handlers), root.level
    disabled = {
        name: lg.disabled for name, lg in logging.Logger.manager.loggerDict.items() if isinstance(lg, logging.Logger)
    }
    # The stdlib's list of weak references that dictConfig and logging.shutdown close: no public accessor exists.
    live: list[Any] = logging._handlerList  # type: ignore[attr-defined]
    callers = live[:]
    live[:] = []
    try:
        yield
    finally:
        live[:0] = [ref for ref in callers if ref not in live]  # still closed at exit (logging.shutdown)
        sys.argv = argv
        for handler in root.handlers:
            if handler not in handlers:
                handler.close()  # a job's log file; a stream handler leaves its stream open
        root.handlers[:] = handlers
        root.setLevel(level)
        for name, was in disabled.items():
            logger = logging.Logger.manager.loggerDict.get(name)
            if isinstance(logger, logging.Logger):
                logger.disabled = was


def _run_hydra(flags: list[str], overrides: list[str], command: str = "train") -> int:
    """Run the ``train`` Hydra app with ``flags`` and ``overrides``; Hydra's exit 1 before the job is exit 2."""
    from hydra.core.global_hydra import GlobalHydra

    global _task_started
    _task_started = False
    parsed = _parse_flags(flags)
    check_choices(overrides)
    register_search_path()
    GlobalHydra.instance().clear()  # a compose() or an earlier command in this process may have left it set
    if "--hydra-help" in flags:
        # Hydra composes its own help without the primary config, where a group override has nothing to override
        # (plain Hydra apps fail so too): Hydra's help depends on the hydra.* overrides only.
        overrides = [o for o in overrides if o.lstrip("+~").startswith(("hydra.", "hydra/"))]
    # Flags first: Hydra's parser takes its flags before the overrides (racekit has already taken them from anywhere).
    if parsed.multirun and not any(getattr(parsed, dest, None) for dest in _SHOW_FLAGS):
        # The sweep's master config, whose callbacks Hydra instantiates first (a single run's config was checked by
        # check_options' composition); showing a config runs none of it.
        sweep_dir = check_run_config(overrides, multirun=True)
        if sweep_dir is not None:
            check_unused_sweep(Path(sweep_dir).expanduser())
            if not any(o.startswith("hydra.sweep.dir=") for o in overrides):
                # Fixed here, not by each process's own clock: the members (in other processes, on other nodes) and
                # this master, which reads their error.json, then agree on one folder.
                overrides = [*overrides, f"hydra.sweep.dir={_quoted(sweep_dir)}"]
    _failed_members.clear()
    started = time.time()
    try:
        with _process_state_kept():
            sys.argv = [f"racekit {command}", *flags, *overrides]
            _train_task()
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
        # Hydra exits 1 when composition fails (an unknown option, a bad override): a user mistake.
        if code == 1 and not _task_started:
            return 2
        return code
    except KeyboardInterrupt:
        return 130
    return _sweep_code(overrides, started) if parsed.multirun else 0


def _quoted(value: str) -> str:
    """``value`` as a Hydra override's value: quoted unless it is a plain path."""
    if re.fullmatch(r"[\w./~-]+", value):
        return value
    return "'" + value.replace("'", "\\'") + "'"


def _sweep_code(overrides: list[str], started: float) -> int:
    """A sweep with a failed member ends in exit 2, naming them: the members that failed in this process, and those
    of ``hydra.sweep.dir=DIR`` (given) whose ``error.json`` was written since ``started`` (other launchers' workers)."""
    failed = set(_failed_members)
    for o in overrides:
        if o.startswith("hydra.sweep.dir="):
            for error in Path(o.split("=", 1)[1]).expanduser().glob(f"*/{RunDir(Path()).error.name}"):
                if error.stat().st_mtime >= started - 1:
                    failed.add(error.parent)
    if not failed:
        return 0
    names = ", ".join(str(p) for p in sorted(failed))
    print(f"racekit: error: {len(failed)} sweep member(s) failed: {names} (each has its error.json)", file=sys.stderr)
    return 2


def train_command(args: list[str]) -> int:
    flags, overrides = _hydra_flags(args)
    resume = [o.split("=", 1)[1] for o in overrides if o.startswith("resume=")]
    if resume:  # the run's record vouches for the code and checkpoints racekit wrote or ran for it
        trust.allow([], run=Path(resume[-1]).expanduser())
    overrides = _resume_overrides(overrides)
    check_choices(overrides)
    parsed = _parse_flags(flags)
    shows = any(getattr(parsed, dest, None) for dest in _SHOW_FLAGS)
    if not parsed.multirun and not shows and not any(o.startswith("hydra.output_subdir=") for o in overrides):
        overrides = [*overrides, NO_HYDRA_RECORD]  # racekit writes the run's record (racekit.run.record)
        for o in overrides:
            if o.startswith("hydra.run.dir="):  # Hydra's answer to an impossible one is a traceback
                writable_folder("hydra.run.dir", trust.unquoted(o.split("=", 1)[1]))
    if not parsed.multirun:
        # An option named inside a preset (an experiment's defaults list) as well: Hydra's own answer to it would
        # be its search path. A sweep's members are composed by Hydra's launcher, each on its own.
        check_options(overrides)
    return _run_hydra(flags, overrides)


def _compose_flags(command: str, args: list[str]) -> tuple[list[str], list[str]]:
    """Hydra's flags for a command that composes a config without a Hydra job: (the flags that show, the rest).

    ``--cfg``, ``--info``, ``--help`` (and ``--resolve``, ``-p`` with them) are shown by Hydra itself, for the config
    the command would compose; ``-m`` and the flags that pick another primary config have no meaning here.
    """
    flags, rest = _hydra_flags(args)
    if not flags:
        return [], rest
    parsed = _parse_flags(flags)
    if parsed.multirun:
        raise ConfigError(
            f"racekit {command}: -m/--multirun sweeps racekit train"
            + (
                " (evaluate sweeps vehicle=A,B, track= and backend= lists by itself)"
                if command == "evaluate"
                else "; run one racekit " + command + " per member"
            )
        )
    for dest, flag in (("config_name", "--config-name"), ("config_path", "--config-path"),
                       ("experimental_rerun", "--experimental-rerun")):  # fmt: skip
        if getattr(parsed, dest):
            raise ConfigError(f"racekit {command}: {flag} is for racekit train (this command composes train.yaml)")
    if not any(getattr(parsed, dest) for dest in _SHOW_FLAGS):
        return [], rest  # --run, or -p without --cfg: as in Hydra, they change nothing here
    return flags, rest


def _show(command: str, flags: list[str], override_sets: list[list[str]]) -> int:
    """What Hydra shows for ``flags`` (``--cfg job``, ``--info defaults``, ``--help``), per set of overrides."""
    for overrides in override_sets:
        code = _run_hydra(flags, overrides, command)
        if code != 0:
            return code
    return 0


def _saved_overrides(run: RunDir) -> list[str]:
    """The overrides a run was trained with (its ``.hydra/overrides.yaml``), less ``resume=`` and ``hydra.*``."""
    saved = read_overrides(run)
    return [o for o in saved if not o.startswith(("resume=", "hydra."))]


def _load_run(run: RunDir, extra: list[str]) -> tuple[Any, list[str]]:
    """The run's spec, composed from its own overrides and then ``extra``; and its own overrides.

    Where ``extra`` names the track (``track=``, ``track=[a,b]``, ``track_set=``), the run's own track overrides
    are left out (a run trained on ``track_set.tracks=[a,b]`` would otherwise keep its list whatever group
    ``track_set=`` picks; its ``track.*`` parameters stay where ``extra`` names its own track option again), and a
    single ``track=NAME`` drives that track alone (``track_set=none``), also when the run's preset trains on a set.
    """
    saved = _saved_overrides(run)
    if any(_names_track(o) for o in extra):
        # The run's track parameters (track.seed=3 of a generated track) stay for the same track option.
        same = {o for o in saved if o.startswith("track=")} == {o for o in extra if o.startswith("track=")}
        kept = [o for o in saved if not _names_track(o) or (same and o.startswith("track."))]
        single = [o for o in extra if o.startswith("track=") and not o.startswith("track=[")]
        sets = [o for o in extra if o.startswith(("track=[", "track_set=", "track_set."))]
        extra = [*extra, *(["track_set=none"] if single and not sets else [])]
        return load_spec([*kept, *extra], named=False), saved
    return load_spec([*saved, *extra], named=False), saved  # main() allowed what `extra` names


def as_typed(overrides: list[str]) -> list[str]:
    """``overrides`` as the user typed them: the pair a ``track=[a,b]`` became on the command line
    (:func:`racekit.core.config.expand_track_list`) back into ``track=[a,b]`` (an evaluation's folder and record)."""
    out = []
    for o in overrides:
        if o.startswith("track_set.tracks=[") and "track_set.name=null" in overrides:
            out.append("track=" + o.partition("=")[2])
        elif o != "track_set.name=null" or not any(x.startswith("track_set.tracks=[") for x in overrides):
            out.append(o)
    return out


def _names_track(override: str) -> bool:
    """Whether an override chooses the track or the track set (``track=``, ``track.path=``, ``track_set=...``)."""
    key = override.partition("=")[0].lstrip("+~")
    return key in ("track", "track_set") or key.startswith(("track.", "track_set."))


EVALUATE_OPTIONS = ("episodes", "model", "zoom", "gif")
# Config groups whose option names never hold a comma: `vehicle=legran,bastion` evaluates on each in turn.
SWEEPABLE_GROUPS = ("vehicle", "track", "backend")


def _parse_zoom(value: str) -> tuple[float, float] | None:
    """``zoom=s0:s1``: metres of arc length, or shares of the lap when both are at most 1; ``zoom=none``: default."""
    if value.lower() in ("none", "null", "auto", ""):
        return None
    try:
        a, b = (float(v) for v in value.split(":"))
    except ValueError:
        raise ConfigError(f"zoom={value}: give zoom=S0:S1 (metres of arc length, or shares of the lap)") from None
    if a < 0 or b < 0 or a == b:
        raise ConfigError(f"zoom={value}: S0 and S1 must be >= 0 and differ")
    return (a, b)


def _zoom_metres(zoom: tuple[float, float] | None, length: float) -> tuple[float, float] | None:
    if zoom is None:
        return None
    if max(zoom) <= 1.0:
        return (zoom[0] * length, zoom[1] * length)
    if max(zoom) > length:
        raise ConfigError(f"zoom={zoom[0]:g}:{zoom[1]:g}: the track is only {length:.0f} m long")
    return zoom


def _evaluation_plan(args: list[str]) -> tuple[list[list[str]], dict[str, str]]:
    """Split ``racekit evaluate`` arguments into override sets (comma lists of cars, tracks, backends expanded into
    one set each) and the evaluation's own options (``EVALUATE_OPTIONS``)."""
    options: dict[str, str] = {}
    sweeps: list[list[str]] = []
    for arg in args:
        key, sep, value = arg.partition("=")
        if not sep:
            raise ConfigError(f"racekit evaluate: '{arg}' is not KEY=VALUE")
        if key in EVALUATE_OPTIONS:
            options[key] = value
        elif key in SWEEPABLE_GROUPS and "," in value and not value.startswith("["):  # track=[a,b]: one set
            sweeps.append([f"{key}={v}" for v in value.split(",") if v])
        else:
            sweeps.append([arg])
    return [list(combo) for combo in itertools.product(*sweeps)], options


def evaluate_command(args: list[str]) -> int:
    if any(a == "controller=baseline" for a in args):
        return baseline_command([a for a in args if a != "controller=baseline"])
    show, args = _compose_flags("evaluate", args)
    # A run's folder may hold an '=' (the learning bench's runs/racing+reward=progress/seed0): a folder is the run.
    if not args or ("=" in args[0] and not Path(args[0]).is_dir()):
        raise ConfigError("racekit evaluate: give the run directory first: racekit evaluate RUN_DIR [OVERRIDES]")
    run_dir = Path(args[0])
    run = RunDir(run_dir)
    trust.allow([], run=run_dir)
    override_sets, options = _evaluation_plan(args[1:])
    if show:
        episodes_override = [f"eval.episodes={options['episodes']}"] if "episodes" in options else []
        return _show("evaluate", show, [[*_saved_overrides(run), *o, *episodes_override] for o in override_sets])

    # Imported on call (and after --cfg/--help, which need none of them): SB3, torch and matplotlib are what
    # `racekit list` must not load.
    from racekit.components.algos import ALGOS
    from racekit.envs.core import build_track
    from racekit.envs.vec_env import RaceVecEnv
    from racekit.run.evaluate_args import model_path as checked_model_path
    from racekit.run.evaluate_args import parse_bool
    from racekit.run.evaluation import evaluate_model, format_episodes, format_summary, model_policy
    from racekit.run.figures import plot_training, plot_training_stages
    from racekit.run.gif import record_lap
    from racekit.run.model_files import load_model
    from racekit.run.runner import make_model
    from racekit.run.summary import SummaryExtras

    # The model training evaluated: the lap-selected one where there is one. model=stages: each stage's model
    # in turn (the thesis's table 5 and figures 5.9-5.24).
    requested = options.get("model")
    if requested in ("stages", "all"):
        stages = run.stage_models()
        if not stages:
            raise CheckpointError(f"{run.models}: no stage_<i>.zip models to evaluate")
        model_names = [p.stem for p in stages]
    else:
        model_names = [requested or ("best" if run.best.exists() else "final")]
    zoom = _parse_zoom(options.get("zoom", ""))
    episodes = options.get("episodes")
    gif = parse_bool("gif", options.get("gif", "false"))  # a bad value fails before any lap is driven
    for name in model_names:
        checked_model_path(run, name)
    for model_name in model_names:
        for overrides in override_sets:
            extra = [*overrides, *([f"eval.episodes={episodes}"] if episodes else [])]
            spec, _ = _load_run(run, extra)
            model_path = checked_model_path(run, model_name)
            if not model_path.exists():
                available = run.saved_models()
                raise CheckpointError(f"{model_path}: no such model. Available: {', '.join(available) or 'none'}")
            entry = ALGOS.get(spec.algo.type).factory(spec.algo.params)

            def fresh(spec: Any = spec, entry: Any = entry) -> Any:
                """A new model from the run's config: its pickled parts stand in for an untrusted file's."""
                return make_model(spec, entry, RaceVecEnv(spec, 1, seed=spec.seed), 1)

            model = load_model(entry, model_path, None, spec.device, run.root, fresh)
            # One folder per evaluation, named by what was asked (figures options aside), so several evaluations
            # of one run (other cars, other stages) sit side by side for `racekit report`.
            named = [*as_typed(overrides), *([f"episodes={episodes}"] if episodes else [])]
            if requested:
                named.insert(0, f"model={model_name}")
            out = run.evaluation("_".join(a.replace("/", "-") for a in named))
            extras: SummaryExtras = {"model": model_name, "overrides": as_typed(overrides)}
            if spec.track_set.enabled:  # each track alone, into eval/<name>/tracks/<track>/
                _evaluate_set(run, spec, model, out, extras, zoom, gif)
                continue
            track = build_track(spec)  # once per evaluation: the laps, the limit and the figures share it
            summary = evaluate_model(
                spec, model, out, zoom=_zoom_metres(zoom, track.length), track=track, extras=extras
            )
            print(format_summary(summary))
            print(format_episodes(summary))
            if gif:
                lap = record_lap(spec, model_policy(model, spec.eval.deterministic), out.gif, track=track)
                print(f"lap GIF: {out.gif} ({lap['frames']} frames)")
            print(f"summary: {out.summary}  figures: {out.path_figure}, {out.path_zoom_figure}\n")
    if run.episodes.exists():
        fractions = [stage.fraction for stage in spec.curriculum.stages]
        plot_training(run.episodes, run.episode_reward_figure)
        plot_training_stages(run.episodes, run.figures, fractions)
    return 0


def _evaluate_set(
    run: RunDir, spec: Any, model: Any, out: Any, extras: Any, zoom: tuple[float, float] | None, gif: bool
) -> None:
    """``racekit evaluate`` on a track set: every track alone (racekit.run.track_sets), each marked trained or
    unseen against the tracks the run trained on; ``gif=true`` records a lap on each."""
    from racekit.envs.core import build_track
    from racekit.run.evaluation import model_policy
    from racekit.run.gif import record_lap
    from racekit.run.rundir import EvalDir
    from racekit.run.track_sets import evaluate_set, folder_name, format_set_summary, training_tracks

    if zoom is not None:
        raise ConfigError("zoom=: one track's section; on a set of tracks each track's path_zoom.png is its tightest")
    training, _ = _load_run(run, [])
    summary = evaluate_set(spec, model, out, training_tracks(training), extras=extras)
    print(format_set_summary(summary))
    if gif:
        for name, alone in spec.per_track():
            target = EvalDir(out.root / "tracks" / folder_name(name)).gif
            lap = record_lap(alone, model_policy(model, alone.eval.deterministic), target, track=build_track(alone))
            print(f"lap GIF: {target} ({lap['frames']} frames)")
    print(f"summary: {out.summary}  per track: {out.root / 'tracks.csv'}, {out.root / 'tracks'}/NAME/\n")


def report_command(args: list[str]) -> int:
    # Imported on call: the report's tables and figures (matplotlib).
    from racekit.tools.report import build_report

    if len(args) != 1 or "=" in args[0]:
        raise ConfigError("racekit report: give one directory: racekit report RUN_OR_MULTIRUN_DIR")
    text, out = build_report(Path(args[0]))
    print(text, end="")
    print(f"report: {out / 'report.md'}")
    return 0


def tune_command(args: list[str]) -> int:
    # Imported on call: Optuna and training.
    from racekit.tools.tune import main as tune_main

    show, rest = _compose_flags("tune", args)
    if show:  # the config every trial shares (the tune.* arguments are the study's, not the config's)
        return _show("tune", show, [[a for a in rest if not a.startswith("tune.")]])
    # tune.workers processes run the whole command line again (its trust= and --config-dir included).
    return tune_main(rest, command_line=list(_command_line), entry=main)


def _split_options(args: list[str], keys: tuple[str, ...]) -> tuple[dict[str, str], list[str]]:
    """Pull ``key=value`` options the command reads itself out of the Hydra overrides."""
    options, rest = {}, []
    for arg in args:
        key, sep, value = arg.partition("=")
        if sep and key in keys:
            options[key] = value
        else:
            rest.append(arg)
    return options, rest


def _number(options: dict[str, str], key: str, kind: type) -> Any:
    if key not in options:
        return None
    try:
        return kind(options[key])
    except ValueError:
        raise ConfigError(f"{key}={options[key]}: not a number") from None


def _flag(options: dict[str, str], key: str, default: bool = True) -> bool:
    if key not in options:
        return default
    value = options[key].lower()
    if value not in ("true", "false"):
        raise ConfigError(f"{key}={options[key]}: must be true or false")
    return value == "true"


def optimal_command(args: list[str]) -> int:
    show, args = _compose_flags("optimal", args)
    options, overrides = _split_options(args, ("ds", "out", "max_iter", "margin", "cache", "check_mesh", "jobs"))
    if show:
        return _show("optimal", show, [overrides])

    # Imported on call: the lap-time solver (CasADi) and the simulator's modules.
    from racekit.envs.core import build_track
    from racekit.laptime.limit import estimated_envelope, solve_limit
    from racekit.laptime.outputs import format_entry, write_outputs

    if options.get("out"):
        writable_folder("out", options["out"])  # before the solve's minutes
    ds, margin, max_iter, jobs = (
        _number(options, "ds", float),
        _number(options, "margin", float),
        _number(options, "max_iter", int),
        _number(options, "jobs", int),
    )
    if ds is not None and ds <= 0:
        raise ConfigError(f"ds={ds}: the grid step must be > 0")
    if jobs is not None and jobs < 1:
        raise ConfigError(f"jobs={jobs}: solves side by side, must be >= 1")
    flags = {k: _flag(options, k) for k in ("cache", "check_mesh")}
    spec = load_spec(overrides)
    track = build_track(spec)
    envelope = None
    if spec.backend.type != "simple2d":
        if spec.backend.type != "pybullet":
            raise ConfigError(
                f"backend={spec.backend.type}: racekit optimal knows simple2d (exact) and pybullet (estimated)"
            )
        print("pybullet: estimated limit from a g-g envelope identified in pybullet runs (T_qss and T_pm only)")
        envelope = estimated_envelope(spec.vehicle, spec.backend.type, spec.backend.params)
    suffix = "_pybullet_estimated" if envelope is not None else ""
    if spec.track_set.enabled:  # every member's limit, jobs at a time (racekit/laptime/set_limits.py)
        from racekit.laptime.set_limits import SolveOptions, format_set, solve_set

        where = spec.track_set.name or "set"
        out = Path(options.get("out") or Path("outputs") / "optimal" / f"{where}_{spec.vehicle.name}{suffix}")
        settings = SolveOptions(ds, margin, max_iter or 3000, flags["cache"], flags["check_mesh"], envelope)
        members = spec.per_track()
        print(f"racekit optimal: {len(members)} tracks of {where}, {jobs or 1} at a time", flush=True)
        results = solve_set(members, settings, out, jobs or 1, echo=lambda line: print(line, flush=True))
        print(format_set(results))
        print(f"written: {out / 'limits.csv'}, and each track's limit.json, line.csv, line.png in {out}/<track>/")
        return 0
    entry = solve_limit(
        track, spec.vehicle, ds=ds, margin_m=margin, check_mesh=flags["check_mesh"], max_iter=max_iter or 3000,
        use_cache=flags["cache"], envelope=envelope,
    )  # fmt: skip
    out = Path(options.get("out") or Path("outputs") / "optimal" / f"{track.name}_{spec.vehicle.name}{suffix}")
    write_outputs(entry, track, out)
    print(format_entry(entry))
    print(f"written: {out / 'limit.json'}, {out / 'line.csv'}, {out / 'line.png'}")
    return 0


def baseline_command(args: list[str]) -> int:
    # Imported on call, as every command's own modules are: `racekit list` must not pay for the lap-time solver
    # (CasADi), SB3 or matplotlib.
    from racekit.envs.core import build_track
    from racekit.laptime.drivers.baseline import BASELINE_ACTION_HZ, DEFAULT_SPEED_SCALE, drive_baseline
    from racekit.laptime.drivers.replay import REPLAY_ACTION_HZ
    from racekit.run.evaluation import format_summary

    show, args = _compose_flags("evaluate", args)
    options, overrides = _split_options(args, ("episodes", "out", "speed_scale", "tracker"))
    tracker = options.get("tracker")
    if tracker not in (None, "lqr", "stanley"):
        raise ConfigError(f"tracker={tracker}: must be lqr (the default on simple2d) or stanley")
    # Both controllers command a steering angle (action=direct) unless the user names an action space: through the
    # thesis's steering-rate integrator they would chase their own angle one step late (the LQR needs direct).
    if not any(a.startswith("action=") for a in overrides if "=" in a):
        overrides = [*overrides, "action=direct"]
    # And faster than the agents' 5 Hz (a saloon covers 6 m between commands at 30 m/s): the classical reference.
    # The LQR replay is simple2d's model: on another backend the default is the model-free follower.
    backend = next((a.split("=", 1)[1] for a in overrides if a.startswith("backend=")), "simple2d")
    tracker = tracker or ("lqr" if backend == "simple2d" else "stanley")
    if not any(a.startswith("env.action_hz=") for a in overrides):
        hz = REPLAY_ACTION_HZ if tracker == "lqr" else BASELINE_ACTION_HZ
        overrides = [*overrides, f"env.action_hz={hz}"]
    speed_scale = _number(options, "speed_scale", float)
    speed_scale = DEFAULT_SPEED_SCALE if speed_scale is None else speed_scale
    if not 0.0 < speed_scale <= 1.2:
        raise ConfigError(f"speed_scale={speed_scale}: must be in (0, 1.2]")
    if show:
        from_run = overrides and "=" not in overrides[0]
        shown = [*_saved_overrides(RunDir(Path(overrides[0]))), *overrides[1:]] if from_run else overrides
        return _show("evaluate", show, [shown])
    if overrides and "=" not in overrides[0]:
        spec, _ = _load_run(RunDir(Path(overrides[0])), overrides[1:])
    else:
        spec = load_spec(overrides)
    track = build_track(spec)
    episodes = _number(options, "episodes", int) or spec.eval.episodes
    out = EvalDir(Path(options.get("out") or Path("outputs") / "baseline" / f"{track.name}_{spec.vehicle.name}"))
    result = drive_baseline(spec, track, tracker, speed_scale, episodes, out)
    summary, entry = result.summary, result.entry
    print(format_summary(summary))
    if "t_replay_flying_s" in summary:
        fly_text = f"{entry['t_replay_flying_s']:.2f} s" if entry["t_replay_flying_s"] else "not completed"
        ratio = entry["t_replay_flying_ratio"]
        print(
            f"T_replay flying: {fly_text} against T_ref {entry['t_ref_s']:.2f} s"
            + (f": {ratio:.3f} x T_ref" if ratio else f" (off at {entry['t_replay_flying_completion']:.0%})")
        )
    print(f"summary: {out.summary}")
    return 0


def list_command(args: list[str]) -> int:
    print(render(args[0] if args else None), end="")
    return 0


def bench_command(args: list[str]) -> int:
    # Imported on call: the benchmark loads torch and SB3 for its training figures.
    from racekit.tools.bench import main as bench_main

    return bench_main(args)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``racekit`` console script."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help", "help"):
        print(USAGE)
        return 0
    command, rest = args[0], args[1:]
    _command_line[:] = args
    commands = {
        "train": train_command, "evaluate": evaluate_command, "report": report_command, "tune": tune_command,
        "optimal": optimal_command, "list": list_command, "bench": bench_command,
    }  # fmt: skip
    if command not in commands:
        print(f"racekit: unknown command '{command}'\n\n{USAGE}", file=sys.stderr)
        return 2
    clear_config_dirs()  # --config-dir folders belong to one command line
    trust.reset()  # and so do the code files and runs it trusts
    try:
        # trust=... is racekit's, taken out before Hydra sees the overrides; the files the user's own overrides
        # name are code the user named (racekit.core.trust).
        check_keys(rest)
        rest, allowed, whole = trust.split_trust(rest)
        trust.allow([*allowed, *trust.named_files(rest)], whole=whole, shell=trust.named_shell_keys(rest))
        load_plugins()
        return commands[command](rest)
    except RacekitError as exc:
        _fail(exc)
        return exc.exit_code
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
