"""The ``deepracer`` reward term: any file that defines ``reward_function(params)``, called as DeepRacer calls it.

``reward=deepracer reward.file=PATH`` loads your file; ``reward=deepracer_ex1`` ... ``deepracer_ex4`` and the AWS
examples (``deepracer_centerline``, ``deepracer_borders``, ``deepracer_zigzag``) load the files shipped in
``racekit_deepracer/rewards/``.

As in DeepRacer, the function is not called on an episode's first ("prepare") step, whose reward is 0; it is called
on the terminal step, and its value is the step's reward unchanged. A function that raises, or returns something
``float()`` cannot convert, NaN, infinity or a value outside +-1e5 stops the run with a
:class:`RewardFunctionError` (exit code 2) that names the file, the line and the step's params. The error is raised
inside the env's step, before the learner receives anything, so no bad value reaches it and the last checkpoint is
left as it was.

The file is ordinary Python and runs with your permissions: racekit runs it only when you name it on the command
line (``reward.file=PATH``), allow it (``trust=PATH``), or resume or evaluate a run of yours that ran it; a file
named only inside a shared config or run is refused (docs/trust.md). DeepRacer's console checked imports; racekit
does not.
"""

from __future__ import annotations

import contextlib
import importlib.util
import math
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from pathlib import Path
from types import CodeType, FrameType
from typing import Any, Literal, get_args

import numpy as np
from pydantic import Field, model_validator

from racekit.api import REWARDS, RacekitError, RewardTerm, StepContext, TermParams, World, check_code
from racekit_deepracer.modelfiles import write_model_files
from racekit_deepracer.params import Session
from racekit_deepracer.simtrace import SimTraceWriter, run_dir

SAMPLES_DIR = Path(__file__).parent / "rewards"
#: Shipped functions (file stems in ``rewards/``).
SampleName = Literal[
    "ex1",
    "ex2",
    "ex3",
    "ex4",
    "follow_centerline",
    "stay_inside_borders",
    "prevent_zigzag",
    "object_avoidance",
]
SAMPLES: tuple[str, ...] = get_args(SampleName)
REWARD_LIMIT = 1e5


class RewardFunctionError(RacekitError):
    """A DeepRacer reward function cannot be loaded, raised, or returned an unusable value."""


class DeepRacerRewardParams(TermParams):
    """A DeepRacer reward function as a reward term.

    Args:
        file: path of a Python file defining ``reward_function(params)``.
        sample: instead of ``file``, one of the shipped functions: ex1..ex4 (the article's), follow_centerline,
            stay_inside_borders, prevent_zigzag, object_avoidance (AWS's examples).
        when: DeepRacer uses the function's value on every step, the terminal one included (``always``).
        simtrace: under ``racekit train``, write DeepRacer's sim traces, logs and ``TrainingMetrics.json`` in
            ``RUN_DIR/deepracer/`` (:mod:`racekit_deepracer.simtrace`); the model's ``model_metadata.json`` and
            ``hyperparameters.json`` are written either way (:mod:`racekit_deepracer.modelfiles`).
        episodes_per_iteration: training episodes per sim-trace CSV (DeepRacer's num_episodes_between_training).
        time_limit_s: the most one call of the function may take, s; past it the run stops with an error naming
            the line it was on (a function that loops forever would hang the run). DeepRacer's simulator has no
            such limit (its step waits); racekit's default is generous: the shipped functions take microseconds.
            None: no limit. Enforced with a timer signal, so in the main thread only (where ``racekit train`` calls
            it).
    """

    file: str | None = None
    sample: SampleName | None = None
    when: Literal["no_failure", "failure", "always"] = "always"
    simtrace: bool = True
    episodes_per_iteration: int = Field(20, ge=1)
    time_limit_s: float | None = Field(1.0, gt=0.0)

    @model_validator(mode="after")
    def _one_source(self) -> DeepRacerRewardParams:
        if (self.file is None) == (self.sample is None):
            raise ValueError(
                "give the reward function file (reward.file=PATH) or a shipped one (reward.sample=ex1), not both"
            )
        return self

    @property
    def path(self) -> Path:
        """The reward function's file."""
        return SAMPLES_DIR / f"{self.sample}.py" if self.sample is not None else Path(self.file or "").expanduser()


def load_reward_function(path: Path, copy: int = 0) -> Callable[[dict[str, Any]], Any]:
    """Import ``path`` and return its ``reward_function``.

    Each call imports a fresh module (its own globals and classes), so every car gets its own copy, as each
    DeepRacer worker has: a function that keeps state in module globals or class attributes sees one car only.

    Args:
        path: the file.
        copy: which car's copy (part of the module's name, for tracebacks and logs).

    Raises:
        RewardFunctionError: the file is missing, does not compile or import (naming the line), or defines no
            callable ``reward_function``.
    """
    if not path.is_file():
        raise RewardFunctionError(f"reward.file: {path}: file not found (resolved to {path.resolve()})")
    name = f"racekit_deepracer_reward_{abs(hash(str(path.resolve())))}_car{copy}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise RewardFunctionError(f"reward.file: {path}: not a Python file")
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except SyntaxError as exc:
        raise RewardFunctionError(f"{path}, line {exc.lineno}: syntax error: {exc.msg}") from None
    except Exception as exc:
        raise RewardFunctionError(
            f"{path}, line {_line_in(exc, path)}: importing it raised {type(exc).__name__}: {exc}"
        ) from None
    fn = getattr(module, "reward_function", None)
    if not callable(fn):
        raise RewardFunctionError(f"{path}: defines no function reward_function(params)")
    return fn  # type: ignore[no-any-return]


def _line_in(exc: BaseException, path: Path) -> int | str:
    """The line of the innermost traceback frame in ``path`` ('?' if none)."""
    target = str(path.resolve())
    line: int | str = "?"
    for frame in traceback.extract_tb(exc.__traceback__):
        if Path(frame.filename).resolve().as_posix() == Path(target).as_posix():
            line = frame.lineno if frame.lineno is not None else "?"
    return line


def _return_line(fn: Callable[[dict[str, Any]], Any], params: dict[str, Any]) -> int | str:
    """Call ``fn`` once more under a profiler to find the line its ``return`` ran on (for bad values)."""
    code: CodeType | None = getattr(fn, "__code__", None)
    found: list[int] = []

    def hook(frame: FrameType, event: str, arg: object) -> None:
        if event == "return" and frame.f_code is code:
            found.append(frame.f_lineno)

    previous = sys.getprofile()
    sys.setprofile(hook)
    try:
        fn(params)
    except Exception:
        pass
    finally:
        sys.setprofile(previous)
    return found[-1] if found else (code.co_firstlineno if code is not None else "?")


def _show(params: dict[str, Any]) -> str:
    shown = {k: (f"<{len(v)} points>" if k == "waypoints" else v) for k, v in params.items()}
    return repr(shown)


class RewardTimeout(BaseException):
    """Raised inside a reward function that ran past its time limit (not an ``Exception``: a function's own
    ``except Exception`` must not swallow it)."""


@contextlib.contextmanager
def time_limit(seconds: float | None) -> Iterator[None]:
    """Raise :class:`RewardTimeout` in the code inside if it runs longer than ``seconds`` (None: no limit).

    A one-shot ``ITIMER_REAL`` timer (two system calls a call) interrupts the main thread wherever it is, a loop
    without a function call included; in other threads, and where there are no timer signals, nothing is limited.
    """
    if seconds is None or threading.current_thread() is not threading.main_thread() or not hasattr(signal, "SIGALRM"):
        yield
        return

    def expire(signum: int, frame: FrameType | None) -> None:
        raise RewardTimeout(f"took longer than {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    outer, _ = signal.setitimer(signal.ITIMER_REAL, seconds)  # a caller's own timer (pytest-timeout's), if any
    start = time.monotonic()
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
        if outer > 0.0:  # give the caller's timer back what it had left (at least a moment: it may be due now)
            signal.setitimer(signal.ITIMER_REAL, max(outer - (time.monotonic() - start), 1e-3))


def call_reward(
    fn: Callable[[dict[str, Any]], Any], path: Path, params: dict[str, Any], time_limit_s: float | None = None
) -> float:
    """``float(reward_function(params))`` with DeepRacer's checks.

    Args:
        fn: the reward function.
        path: its file (named in errors).
        params: DeepRacer's params of one car.
        time_limit_s: the most the call may take, s (None: no limit).

    Raises:
        RewardFunctionError: the call raised (``sys.exit`` included) or ran past ``time_limit_s``, or the value
            is not a number, NaN, infinite or outside +-1e5.
    """
    shown = dict(params)
    try:
        with time_limit(time_limit_s):
            value = fn(params)
    except RewardTimeout as exc:
        raise RewardFunctionError(
            f"{path}, line {_line_in(exc, path)}: reward_function {exc} (reward.time_limit_s={time_limit_s:g}; "
            f"a loop that never ends?)\n  at step {shown['steps']:.0f}, params = {_show(shown)}"
        ) from None
    except (Exception, SystemExit) as exc:  # sys.exit(0) in a reward function is an error, not a finished run
        raise RewardFunctionError(
            f"{path}, line {_line_in(exc, path)}: reward_function raised {type(exc).__name__}: {exc}\n"
            f"  at step {shown['steps']:.0f}, params = {_show(shown)}"
        ) from None
    problem = None
    try:
        reward = float(value)
    except (TypeError, ValueError):
        problem, reward = f"returned {value!r} ({type(value).__name__}), not a number", math.nan
    if problem is None and not math.isfinite(reward):
        problem = f"returned {reward}"
    elif problem is None and abs(reward) > REWARD_LIMIT:
        problem = f"returned {reward:g}, outside [-1e5, 1e5]"
    if problem is not None:
        line = _return_line(fn, dict(shown))
        raise RewardFunctionError(
            f"{path}, line {line}: reward_function {problem}\n  at step {shown['steps']:.0f}, params = {_show(shown)}"
        )
    return reward


@REWARDS.register("deepracer", DeepRacerRewardParams)
def deepracer(params: DeepRacerRewardParams, world: World) -> RewardTerm:
    """A DeepRacer reward_function(params) file (reward.file=PATH or reward.sample=ex1), called as DeepRacer does."""
    path = params.path
    if params.file is not None:  # the shipped samples are the plugin's own code; a file is run only if allowed
        check_code(path, "reward.file")
    # One copy per car (DeepRacer: one per worker), made as the batch's size becomes known; the first is loaded
    # now so that a broken file stops the run before anything is built.
    fns = [load_reward_function(path)]
    session = Session.of(world)
    run = run_dir()
    files = write_model_files(run) if run is not None else None
    root = run if params.simtrace else None
    header = files.log_header if files is not None else ""
    writers: dict[bool, SimTraceWriter] = {}

    def term(ctx: StepContext) -> np.ndarray:
        batch = session.params(ctx)
        n = batch.x.shape[0]
        out = np.zeros(n)
        while len(fns) < n:
            fns.append(load_reward_function(path, copy=len(fns)))
        for i in np.flatnonzero(ctx.steps >= 2):  # the prepare step (steps == 1) is not rewarded
            car = batch.as_dict(int(i))
            out[i] = call_reward(fns[i], path, car, params.time_limit_s)
        session.last_reward = out
        if root is not None:
            # Episodes from the start line (random_start None: evaluation laps) go to an evaluation trace.
            evaluation = world.shared.get("stage", {}).get("random_start") is None
            writer = writers.get(evaluation)
            if writer is None:
                writer = writers[evaluation] = SimTraceWriter(
                    root.deepracer, evaluation, params.episodes_per_iteration, header
                )
            writer.record(ctx, batch, out)
        return out

    return RewardTerm(params, term)
