"""Validation of the composed config, before anything is built.

Hydra composes; this module checks. Every section is a pydantic model with ``extra="forbid"``, and every
component section (``{type: name, ...}``) is checked against the parameter model its registry entry declares.
A failure becomes one :class:`~racekit.core.errors.ConfigError` that names each bad key by its dotted path and says
what is allowed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from racekit.core import families, reference_results
from racekit.core.errors import ConfigError
from racekit.core.families import FAMILIES
from racekit.core.objects_spec import ObjectsSettings
from racekit.core.validation import format_validation_error

# --------------------------------------------------------------------------------------------------------------
# The experiment: every section of the composed config.
# --------------------------------------------------------------------------------------------------------------


class Section(BaseModel):
    """Base of the structural sections: unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", frozen=True)


# The most env steps a budget may ask for: 1e12 steps at a million steps a second is 11 days, so more is a typo
# (budget.steps=5e22 would otherwise start, and scale every stage by 1e17).
MAX_BUDGET_STEPS = 10**12


class Budget(Section):
    """Args:
    steps: cap on the run's total env steps, a whole number up to 1e12 (``5e4`` is accepted as 50000); the
        curriculum's stages are scaled in proportion (None: as configured).
    wall_s: stop training after this many seconds of wall time (the learning benchmark's budget), then save and
        evaluate as at the end of the last stage; None: no limit. Results then depend on the machine's speed."""

    steps: int | None = Field(None, ge=1, le=MAX_BUDGET_STEPS)
    wall_s: float | None = Field(None, gt=0.0)

    @field_validator("steps", mode="before")
    @classmethod
    def _whole_steps(cls, value: Any) -> Any:
        # pydantic turns True into 1 and 5e22 into an int; a step count is neither a flag nor a huge float.
        if isinstance(value, bool):
            raise ValueError("must be a whole number of steps, not a boolean")
        if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
            raise ValueError("must be a whole number of steps")
        if isinstance(value, float) and value > MAX_BUDGET_STEPS:  # before pydantic's "exceeded maximum size"
            raise ValueError(f"must be at most {MAX_BUDGET_STEPS:.0e} steps (11 days at a million steps a second)")
        return value


class EnvSettings(Section):
    """Args:
    action_hz: actions per second (thesis 5, DeepRacer 15); the backend's internal step is separate."""

    action_hz: float = Field(5.0, gt=0.0, le=1000.0)


class RandomStart(Section):
    """Where training episodes start.

    Args:
        enabled: anywhere on the centre line (uniform); off: at the start line.
        lateral_m: uniform lateral offset up to this, m (clipped to keep the car on the road).
        heading_deg: uniform heading offset up to this, degrees.
        speed_mps: initial forward speed, m/s: a number, or ``[low, high]`` for a uniform draw per episode.
        advance_fraction: instead of a uniform draw along the lap, start each new episode this share of a lap
            further on than the one before (a round robin; AWS DeepRacer: 0.05). The env counts the episodes it
            places, all cars together. None: uniform draw.
        offset_fraction: where the round robin's first episode starts, share of a lap from the start line.
        from_plan: start on the physical limit's plan instead of the centre line: at a point of the ``T_ref``
            racing line drawn uniformly, with the plan's heading and lateral position, at the plan's speed times
            ``plan_speed`` (``lateral_m`` and ``heading_deg`` then jitter around the plan's pose; ``speed_mps`` is
            not used). The agent meets limit speeds from its first steps. The runner hands the env the plan.
        plan_speed: the share of the plan's speed a plan start gets: a number, or ``[low, high]`` drawn per episode.
        standing_share: the share of episodes that start as evaluation laps do: at the start line, centred, at rest.
        settled: a plan start also takes the plan's lateral velocity, yaw rate and road-wheel angle there (scaled
            with the speed, the path's curvature kept), so a car placed in a bend is already cornering instead of
            sliding straight on with its wheels straight; needs a plan from the ``T_ref`` solution and a backend
            that can set them (simple2d). Off: at rest but for the forward speed.
    """

    enabled: bool = True
    lateral_m: float = Field(2.5, ge=0.0)
    heading_deg: float = Field(20.0, ge=0.0, le=90.0)
    speed_mps: float | tuple[float, float] = 0.0
    advance_fraction: float | None = Field(None, ge=0.0, lt=1.0)
    offset_fraction: float = Field(0.0, ge=0.0, lt=1.0)
    from_plan: bool = False
    plan_speed: float | tuple[float, float] = 1.0
    standing_share: float = Field(0.0, ge=0.0, le=1.0)
    settled: bool = False

    @model_validator(mode="after")
    def _speeds(self) -> RandomStart:
        low, high = self.speed_range
        if not 0.0 <= low <= high:
            raise ValueError(f"speed_mps must be >= 0, or [low, high] with 0 <= low <= high (got {self.speed_mps})")
        low, high = self.plan_speed_range
        if not 0.0 <= low <= high <= 2.0:
            raise ValueError(f"plan_speed must be in [0, 2], or [low, high] within it (got {self.plan_speed})")
        return self

    @property
    def plan_speed_range(self) -> tuple[float, float]:
        """(low, high) of the share of the plan's speed."""
        if isinstance(self.plan_speed, tuple):
            return self.plan_speed
        return (self.plan_speed, self.plan_speed)

    @property
    def speed_range(self) -> tuple[float, float]:
        """(low, high) of the start speed, m/s."""
        if isinstance(self.speed_mps, tuple):
            return self.speed_mps
        return (self.speed_mps, self.speed_mps)


class Stage(Section):
    """One curriculum stage.

    Args:
        fraction: share of a lap that completes an episode, 0-1.
        steps: env steps to train in this stage.
        increment: grow the fraction by this each time it is completed (the thesis's progressive mode).
        final_fraction: the fraction stops growing here.
    """

    fraction: float = Field(gt=0.0, le=1.0)
    steps: int = Field(ge=1)
    increment: float = Field(0.0, ge=0.0, le=1.0)
    final_fraction: float = Field(1.0, gt=0.0, le=1.0)


class Curriculum(Section):
    """Training stages, each starting from the previous stage's model.

    Args:
        stages: the stages, in order.
        learning_starts: progressive increments only count after this many steps (thesis ``learn_starts``).
        random_start: start randomisation for training episodes.
    """

    stages: list[Stage] = Field(min_length=1)
    learning_starts: int = Field(100, ge=0)
    random_start: RandomStart = RandomStart()

    def scaled(self, budget: int | None) -> list[int]:
        """Steps per stage after ``budget.steps``: proportional, at least one each, summing to the budget."""
        steps = [s.steps for s in self.stages]
        if budget is None:
            return steps
        total = sum(steps)
        scaled = [max(1, int(budget * s / total)) for s in steps]
        scaled[-1] = max(1, scaled[-1] + budget - sum(scaled))
        return scaled


class EvalSettings(Section):
    """Evaluation: laps of the whole track from the start line, at rest.

    Args:
        episodes: episodes to run at the end of training.
        deterministic: use the policy's mean action.
        select_every_steps: during stages that train on the whole lap, drive one evaluation lap this often and keep
            the model that drove the best one as ``models/best.zip`` (SB3's EvalCallback idea; the thesis likewise
            picked its best stage). The final evaluation then uses it. None: evaluate the last model.
        select_tracks: on a track set, how many of its tracks each selection drives (one lap each, all at once in
            one batch): that many, spread evenly over the set's order, the same ones every time, so that selections
            compare, or ``all``; the model kept is the one that completes most of them, then with the best median
            ratio to ``T_ref`` over them (:mod:`racekit.run.set_selection`).
    """

    episodes: int = Field(1, ge=1)
    deterministic: bool = True
    select_every_steps: int | None = Field(2000, ge=1)
    select_tracks: Annotated[int, Field(ge=1)] | Literal["all"] = 4


class CheckpointSettings(Section):
    """Args:
    every_steps: write a resumable checkpoint this often, env steps (and at the end of every stage)."""

    every_steps: int = Field(10_000, ge=1)


class LogSettings(Section):
    """Args:
    tensorboard: write TensorBoard event files.
    csv: write SB3's progress.csv.
    progress_bar: show a progress bar on the terminal."""

    tensorboard: bool = True
    csv: bool = True
    progress_bar: bool = True


class ThreadSettings(Section):
    """Threads of one run (:mod:`racekit.run.threads`). A sweep's members run side by side on one machine, so a run
    takes few threads by default: a thread that waits for a core held by a neighbour stalls its whole team (torch
    at 2 threads beside one busy process measured 7 SAC steps/s against 39 at 1).

    Args:
        torch: torch's intra-op threads. 1 (default): SAC's and PPO's small MLPs gain nothing from a second thread
            and lose most of their speed when it is contended.
        numba: threads of the simulator's parallel kernels (big batches only). None (default): every core this
            process may use when ``n_envs`` >= 64, else 1. Sweep members side by side: set 1 (or cores / members).
    """

    torch: int = Field(1, ge=1, le=1024)
    numba: int | None = Field(None, ge=1, le=1024)


class DemoSettings(Section):
    """Demonstrations beside the agent's own data (``demo=baseline``): off-policy learners draw ``share`` of every
    minibatch from them (RLPD's symmetric sampling); any learner can start from a policy cloned from them
    (``bc_steps``, the only way they reach PPO). Runs with demonstrations are not pure RL: their summaries say
    ``demonstrations``, and the learning benchmark labels them.

    Args:
        source: ``none``, or ``baseline`` (the LQR tracker on the limit's replay plan, in the training spec's env).
        laps: laps from rest at the start line.
        flying_laps: flying laps from the plan's own state at the start line.
        random_laps: episodes from the training's own random starts (``curriculum.random_start``, never at rest):
            the states off the start line's path that the agent meets, and the baseline's way back from them.
        share: the share of each minibatch drawn from the demonstrations (off-policy learners; 0 for on-policy).
        bc_steps: gradient steps of behaviour cloning before training (0: none): the policy's deterministic action
            is fitted to the demonstrations' actions (mean squared error), an actor-critic's value to their
            discounted returns.
        dagger_rounds: after cloning, rounds in which the clone drives the same episodes, the demonstrator labels
            each state it meets, and the policy is fitted again to every label so far (``bc_steps`` each; DAgger).
    """

    source: Literal["none", "baseline"] = "none"
    laps: int = Field(2, ge=0, le=100)
    flying_laps: int = Field(2, ge=0, le=100)
    random_laps: int = Field(0, ge=0, le=1000)
    share: float = Field(0.5, ge=0.0, le=1.0)
    bc_steps: int = Field(0, ge=0, le=1_000_000)
    dagger_rounds: int = Field(0, ge=0, le=50)

    @model_validator(mode="after")
    def _used(self) -> DemoSettings:
        if self.source != "none" and self.share == 0 and self.bc_steps == 0:
            raise ValueError(
                f"demo={self.source} with share=0 and bc_steps=0 uses its demonstrations nowhere: give demo.share "
                "(off-policy learners) or demo.bc_steps (any learner)"
            )
        return self


class Component(BaseModel):
    """A validated component section: its registry type name and validated parameters."""

    model_config = ConfigDict(frozen=True, arbitrary_types_allowed=True)
    type: str
    params: Any


class TrackSet(Section):
    """Several tracks for one run: each car drives its own, and draws its next one when an episode ends.

    Args:
        name: the named set (``track_set=NAME``, ``racekit list track_set``); None for a list given on the command
            line as ``track=[spielberg,budapest,file:PATH]``.
        tracks: the set's tracks as the user named them: ``track`` options, or ``file:PATH`` for a track file.
            Empty: the run drives ``track`` alone (the default).
        draw: how a car that ends an episode picks its next track: ``uniform``; ``length``, weighted by lap length
            (every metre of the set equally often); ``hardness``, weighted by how badly the policy does there:
            ``w_k = max(1 - c_k, 0.1)`` with ``c_k`` the track's recent completion (an exponential average over
            about 20 episodes of each one's share of its target distance; the formulas:
            :mod:`racekit.envs.track_draw`, ``docs/simulator.md``).
        width_scales: for each scale, a narrowed copy of every track (``track.width_scale``: the same centre line,
            the road that share as wide), named ``NAME_wSCALE`` and appended to ``tracks``; each is a track of its
            own, with its own limit. Empty: the tracks as they are (the default).
        width_wave_m: None: the copies are narrowed evenly. Else each copy's road narrows and widens along the lap,
            between its full width and ``SCALE`` of it, in waves about this long, m (``track.width_wave_m``); the
            copies are named ``NAME_wSCALE_WAVEm``.
        members: the tracks as validated components, in the order of ``tracks``. racekit fills it from the track
            options (:func:`racekit.core.config.resolve_track_set`); the first member is also ``track``.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)
    name: str | None = None
    tracks: tuple[str, ...] = ()
    draw: Literal["uniform", "length", "hardness"] = "uniform"
    width_scales: tuple[Annotated[float, Field(gt=0.0, lt=1.0)], ...] = ()
    width_wave_m: float | None = Field(None, gt=0.0)
    members: tuple[Component, ...] = ()

    @property
    def enabled(self) -> bool:
        """Whether the run drives a set rather than one track."""
        return bool(self.members)


class ExperimentSpec(Section):
    """The validated experiment. Built by :func:`validate_config`, read by the env and the runner.

    Args:
        references: reference results ``racekit report`` sets beside the run's (``references: [thesis]``): each a
            name of ``racekit/data/NAME.yaml``, a ``package:path`` or a path (:mod:`racekit.core.reference_results`).
            Every one must name a file that exists.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)
    name: str = "default"
    seed: int = Field(42, ge=0)
    n_envs: int = Field(1, ge=1, le=65536)
    device: Literal["cpu", "cuda", "auto"] = "cpu"
    resume: str | None = None
    references: tuple[str, ...] = ()
    budget: Budget = Budget()
    env: EnvSettings = EnvSettings()
    curriculum: Curriculum
    eval: EvalSettings = EvalSettings()
    checkpoint: CheckpointSettings = CheckpointSettings()
    log: LogSettings = LogSettings()
    threads: ThreadSettings = ThreadSettings()
    demo: DemoSettings = DemoSettings()
    objects: ObjectsSettings = ObjectsSettings()
    track_set: TrackSet = TrackSet()
    backend: Component
    track: Component
    vehicle: Any
    observation: dict[str, Component]
    action: Component
    reward: dict[str, Component]
    termination: dict[str, Component]
    algo: Component

    def per_track(self) -> list[tuple[str, ExperimentSpec]]:
        """(name, spec) of every track the run drives, each spec on that track alone (no set): the set's members in
        order, or the run's one track (named by its ``track`` type). What a limit, a start plan or an evaluation lap
        is computed from."""
        if not self.track_set.enabled:
            return [(self.track.type, self)]
        alone = TrackSet()
        return [
            (name, self.model_copy(update={"track": member, "track_set": alone}))
            for name, member in zip(self.track_set.tracks, self.track_set.members, strict=True)
        ]


_STRUCTURAL = {
    "name",
    "seed",
    "n_envs",
    "device",
    "resume",
    "references",
    "budget",
    "env",
    "curriculum",
    "eval",
    "checkpoint",
    "log",
    "threads",
    "demo",
    "objects",
    "track_set",
}


def _component(raw: Any, registry: Any, key: str, errors: list[str]) -> Component | None:
    if not isinstance(raw, Mapping):
        errors.append(f"{key}: expected a mapping with a 'type' key (got {raw!r})")
        return None
    values = dict(raw)
    name = values.pop("type", None)
    if name is None:
        errors.append(f"{key}.type: missing. Choose one of: {', '.join(registry.names())}")
        return None
    if name not in registry:
        errors.append(f"{key}.type: unknown {registry.family} '{name}'. Registered: {', '.join(registry.names())}")
        return None
    model = registry.get(name).params
    try:
        return Component(type=name, params=model.model_validate(values))
    except ValidationError as exc:
        errors.append(format_validation_error(exc, key, allowed=list(model.model_fields)))
        return None


def _check_references(raw: Any, errors: list[str]) -> None:
    """Each entry of ``references`` names a file that exists (the type itself is left to the model)."""
    if not isinstance(raw, (list, tuple)):
        return
    for i, entry in enumerate(raw):
        if isinstance(entry, str):
            try:
                reference_results.locate(entry)
            except ConfigError as exc:
                errors.append(f"references[{i}]: {exc}")


def _track_set(raw: Mapping[str, Any], registry: Any, errors: list[str]) -> dict[str, Any]:
    """``track_set`` with its members validated as track components, each error named by its place in the set."""
    names = list(raw.get("tracks") or [])
    members = [
        _component(member, registry, f"track_set.tracks[{i}] ({names[i] if i < len(names) else '?'})", errors)
        for i, member in enumerate(raw["members"])
    ]
    return {**raw, "members": tuple(m for m in members if m is not None)}


def validate_config(cfg: Mapping[str, Any]) -> ExperimentSpec:
    """Validate a composed, resolved config (a plain mapping); raise one :class:`ConfigError` listing every problem."""
    single = {f.group: families.registry(f.group) for f in FAMILIES if f.shape == "one"}
    mapped = {f.group: families.registry(f.group) for f in FAMILIES if f.shape == "named"}
    models = {f.group: families.resolve(f.group) for f in FAMILIES if f.shape == "model"}
    errors: list[str] = []
    known = _STRUCTURAL | {f.group for f in FAMILIES}
    for key in cfg:
        if key not in known:
            errors.append(f"{key}: unknown top-level key. Allowed: {', '.join(sorted(known))}")
    values: dict[str, Any] = {}
    for key in _STRUCTURAL & set(cfg):
        values[key] = cfg[key]
    if isinstance(cfg.get("track_set"), Mapping) and cfg["track_set"].get("members"):
        values["track_set"] = _track_set(cfg["track_set"], single["track"], errors)
    for key, registry in single.items():
        if key not in cfg:
            errors.append(f"{key}: missing section (choose an option with {key}=NAME)")
            continue
        values[key] = _component(cfg[key], registry, key, errors)
    if isinstance(values.get("track_set"), Mapping) and values["track_set"].get("members"):
        values["track"] = values["track_set"]["members"][0]  # a set's first track is the run's track
    for key, registry in mapped.items():
        section = cfg.get(key)
        if isinstance(section, Mapping) and isinstance(section.get("type"), str):
            # One component given directly ({type: ..., ...}): it is the section's only component, named by its
            # type, so its keys are addressed as reward.<key> (e.g. reward=deepracer reward.file=PATH).
            section = {section["type"]: section}
        if not isinstance(section, Mapping) or not section:
            errors.append(f"{key}: expected a non-empty mapping of named components (got {section!r})")
            continue
        values[key] = {name: _component(sub, registry, f"{key}.{name}", errors) for name, sub in section.items()}
    for key, model in models.items():
        try:
            values[key] = model.model_validate(cfg.get(key))
        except ValidationError as exc:
            errors.append(format_validation_error(exc, key, allowed=list(model.model_fields)))
    _check_references(cfg.get("references"), errors)
    if "curriculum" not in cfg:
        errors.append("curriculum: missing section (choose an option with curriculum=NAME)")
    if errors:
        raise ConfigError("invalid config:\n" + "\n".join(errors))
    try:
        return ExperimentSpec.model_validate(values)
    except ValidationError as exc:
        raise ConfigError("invalid config:\n" + format_validation_error(exc)) from None
