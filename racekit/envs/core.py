"""The batched race: N cars, one track, one call per step.

:class:`RaceCore` is the single code path behind :class:`~racekit.envs.race_env.RaceEnv` (a batch of one) and
:class:`~racekit.envs.vec_env.RaceVecEnv` (an SB3 ``VecEnv`` of N). It builds every component from a validated
:class:`~racekit.core.spec.ExperimentSpec`, steps the backend, builds the step context and evaluates observations,
rewards and terminations on whole arrays.
"""

from __future__ import annotations

import functools
import itertools
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from racekit.backends import BACKENDS, Backend
from racekit.components.actions import ACTIONS, ActionMap
from racekit.components.context import Snapshot, StepContext, World, restart, snapshot
from racekit.components.fused import NO_TERMINATION, FusedPlan, Kind
from racekit.components.observations import OBSERVATIONS, ImageObservation
from racekit.components.rewards import REWARDS
from racekit.components.terminations import TERMINATIONS
from racekit.core.errors import ActionError, ConfigError
from racekit.core.spec import ExperimentSpec, RandomStart
from racekit.envs.baseline_hook import baseline_controller_for
from racekit.envs.frames import FrameStack
from racekit.envs.start_plan import StartPlan, start_plan_for
from racekit.envs.track_draw import TrackDraw, check_set_support
from racekit.objects import ObjectWorld
from racekit.tracks import TRACKS, Track
from racekit.tracks.atlas import TrackAtlas

# The kind codes as plain ints: numpy compares an array with an IntEnum member about 3x slower than with an int.
_FAILURE, _SUCCESS, _TRUNCATION = int(Kind.FAILURE), int(Kind.SUCCESS), int(Kind.TRUNCATION)


def build_track(spec: ExperimentSpec) -> Track:
    """The spec's track (a set's first)."""
    return TRACKS.get(spec.track.type).factory(spec.track.params)


def build_tracks(spec: ExperimentSpec) -> list[Track]:
    """Every track the spec's cars drive: its track set's members in order, or its one track."""
    if not spec.track_set.enabled:
        return [build_track(spec)]
    return [TRACKS.get(member.type).factory(member.params) for member in spec.track_set.members]


def track_name(spec: ExperimentSpec) -> str | None:
    """The track as a user names it within its type (the circuit, the route or the file), None where the type is
    the whole name (``oval``, ``generated``).

    Args:
        spec: the experiment.
    """
    params = spec.track.params
    name = getattr(params, "circuit", None) or getattr(params, "route", None) or getattr(params, "path", None)
    return str(name) if name else None


def non_finite_action(actions: np.ndarray, limit: int = 3) -> ActionError:
    """The error for a batch of actions that holds NaN or infinite values: the first cars' indices and actions.

    Args:
        actions: ``(N, ...)`` actions of N cars, at least one of them not finite.
        limit: cars named in full (the rest are counted).
    """
    batch = np.asarray(actions, dtype=np.float64).reshape(len(actions), -1)
    bad = np.flatnonzero(~np.isfinite(batch).all(axis=1))
    shown = "; ".join(f"car {int(i)}: [{', '.join(f'{v:g}' for v in batch[i])}]" for i in bad[:limit])
    more = f" and {bad.size - limit} more cars" if bad.size > limit else ""
    return ActionError(
        f"action not finite (NaN or infinite) for {shown}{more}; actions must be finite numbers (a policy that "
        "outputs NaN has diverged: lower algo.learning_rate or check the reward scale). Nothing was stepped."
    )


@dataclass
class StepResult:
    """One step of N cars.

    Args:
        obs: ``(N, obs_dim)`` float32, or ``(N, C, H, W)`` uint8 for an image observation.
        reward: ``(N,)``.
        terminated: ``(N,)`` bool (failure or success).
        truncated: ``(N,)`` bool (out of time).
        reason: ``(N,)`` name of the termination that ended each episode, "" where none did.
        lap_time: ``(N,)`` seconds to drive the target distance, NaN where not reached this step.
        completion: ``(N,)`` share of a full lap driven this episode.
        track: ``(N,)`` int64 the track (of :attr:`RaceCore.tracks`) each car drove this step (0 for one track).
    """

    obs: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    reason: np.ndarray
    lap_time: np.ndarray
    completion: np.ndarray
    track: np.ndarray | None = None


class RaceCore:
    """N cars racing on one track, or on the tracks of a set (``spec.track_set``), each car on its own.

    A set's tracks are one geometry (:class:`~racekit.tracks.atlas.TrackAtlas`: their rows concatenated, each
    track in its own coordinates), so the batch steps in the same calls as on one track, and each car is measured
    as on its track alone; a car draws its track at each episode start (``track_set.draw``,
    :mod:`racekit.envs.track_draw`) and drives its track's lap (target distance, time limit, start plan). One
    track is an atlas of one: the same code, the same arrays.

    Args:
        spec: the validated experiment.
        n: number of cars.
        seed: seed of the start randomisation, the tracks drawn and sensor noise.
        track: a prebuilt track (saves rebuilding it for several cores); default: built from ``spec``.
        tracks: prebuilt tracks of the spec's set, in its order; default: built from ``spec``.
        compiled: evaluate the observation, reward and terminations in one compiled call per step when every
            component is a built-in one (:mod:`racekit.components.fused`; same arrays as the generic path, several times
            faster); False: always call the components one by one.
    """

    def __init__(
        self,
        spec: ExperimentSpec,
        n: int = 1,
        seed: int | None = None,
        track: Track | None = None,
        compiled: bool = True,
        tracks: list[Track] | None = None,
    ) -> None:
        self.spec = spec
        self.n = n
        if tracks is None:
            tracks = [track] if track is not None else build_tracks(spec)
        #: Every track the cars drive (the set's members in order; one track: a list of it).
        self.tracks: list[Track] = list(tracks)
        self.track = self.tracks[0]
        #: Each track's name as ``spec.track_set.tracks`` gives it (one track: its type), for ``info["track"]``.
        # A prebuilt `track` of a set's spec is its first (an evaluation lap on it): the core then drives it alone.
        self.track_names = [name for name, _ in spec.per_track()][: len(self.tracks)]
        if len(self.tracks) > 1:
            check_set_support(spec, self._sources(spec))
        #: The tracks as one geometry: what the cars are projected on and walled in by, each on its own track.
        self.atlas = TrackAtlas(self.tracks)
        self.vehicle = spec.vehicle
        self.dt = 1.0 / spec.env.action_hz
        #: Every car's obstacles and bot cars (``spec.objects``), None without any: nothing then costs a thing.
        self.objects: ObjectWorld | None = None
        if spec.objects.enabled:
            first_layout = np.random.default_rng(None if seed is None else [seed, 1])
            self.objects = ObjectWorld(
                spec.objects, self.track, n, self.vehicle.length_m, self.vehicle.width_m, first_layout
            )
        self.world = World(self.track, self.vehicle, self.dt, objects=self.objects, atlas=self.atlas)
        # A set's cars are walled in by their own tracks' walls: the backend gets the atlas (simple2d's walls follow
        # each segment's own loop); one track's backends get the track, as they always have.
        self.backend: Backend = BACKENDS.get(spec.backend.type).factory(
            spec.backend.params, self.track if self.atlas.size == 1 else self.atlas, self.vehicle, n
        )
        self.world.shared["backend"] = self.backend  # for components that read a backend's own sensor
        # A backend that tests contact in its own integration loop (simple2d) reads the objects in place; for the
        # others the env tests the pose after each step.
        self._contact_in_backend = False
        if self.objects is not None:
            set_objects = getattr(self.backend, "set_objects", None)
            if set_objects is not None:
                set_objects(self.objects.packed, self.objects.contact)
                self._contact_in_backend = True
            self._check_collision_termination(spec)
        self.observers = [OBSERVATIONS.get(c.type).factory(c.params, self.world) for c in spec.observation.values()]
        self.action_map: ActionMap = ACTIONS.get(spec.action.type).factory(spec.action.params, self.world, n)
        if self.action_map.needs_baseline and self.atlas.size > 1:
            raise ConfigError(
                f"action: {spec.action.type} corrects a baseline controller on one track; not supported yet with a "
                f"track set ([{', '.join(spec.track_set.tracks)}])"
            )
        self.action_map.bind(self.backend.state)
        self._extra = self.action_map.obs_size  # observation columns the action map appends
        # Whether the action map measures at every observation (its columns, or a baseline's command it keeps).
        self._measure = bool(self._extra) or self.action_map.needs_baseline
        self.rewards = [REWARDS.get(c.type).factory(c.params, self.world) for c in spec.reward.values()]
        self.terminations = [
            (name, TERMINATIONS.get(c.type).factory(c.params, self.world)) for name, c in spec.termination.items()
        ]
        low = np.concatenate([o.low for o in self.observers])
        high = np.concatenate([o.high for o in self.observers])
        extra_low, extra_high = np.full(self._extra, -1.0, np.float32), np.full(self._extra, 1.0, np.float32)
        self.observation_space = spaces.Box(
            np.concatenate([low, extra_low]), np.concatenate([high, extra_high]), dtype=np.float32
        )
        self._obs_low, self._obs_high = low.astype(np.float32), high.astype(np.float32)
        #: The stacked frames of an image observation (a camera), None for a vector observation.
        self.frames: FrameStack | None = None
        self._image: ImageObservation | None = None
        images = [
            name for name, o in zip(spec.observation, self.observers, strict=True) if isinstance(o, ImageObservation)
        ]
        if images:
            others = [name for name in spec.observation if name not in images[:1]]
            if others or self._extra:
                extra = [f"the action's {self._extra} observation columns"] if self._extra else []
                raise ConfigError(
                    f"observation.{images[0]}: an image is the whole observation (SB3's CnnPolicy takes one image); "
                    f"drop {', '.join([f'observation.{n}' for n in others] + extra)}"
                )
            self._image = self.observers[0]  # type: ignore[assignment]  # the only one, checked above
            assert self._image is not None
            self.frames = FrameStack(n, self._image.shape, self._image.stack)
            self.observation_space = self.frames.space  # type: ignore[assignment]  # a uint8 image Box
        ends = np.cumsum([0] + [o.size for o in self.observers])
        self._obs_columns = [slice(int(a), int(b)) for a, b in itertools.pairwise(ends)]
        self.action_space = self.action_map.space
        self.rng = np.random.default_rng(seed)
        self._starts = 0  # episodes placed so far, for RandomStart.advance_fraction
        # random_start.from_plan's poses, one plan per track (set_start_plans); each handed over, or asked of the
        # lap-time wing at its track's first such start (once).
        self.start_plans: list[StartPlan | None] = [None] * self.atlas.size
        self._plans_asked = [False] * self.atlas.size
        self._warned_no_plan = False
        self._warned_unsettled = False
        # Settled plan starts placed by this reset, applied once every car is placed: (cars, vy, yaw rate, steer).
        self._settling: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        #: ``(N,)`` int64 each car's track (an index into :attr:`tracks`), drawn at each episode start.
        self.track_index = np.zeros(n, dtype=np.int64)
        self._pinned: np.ndarray | None = None  # tracks given to reset(tracks=...) for the cars placed next
        #: The draw of the next tracks (``track_set.draw``) and its per-track record.
        self.draw = TrackDraw(spec.track_set.draw, self.atlas.lengths)
        # (N,) each car's lap length, m (its track's).
        self._lap_length = np.full(n, self.atlas.lengths[0])
        first = spec.curriculum.stages[0]
        self.set_stage(first.fraction, first.increment, first.final_fraction, spec.curriculum.random_start)
        self.learning_starts = spec.curriculum.learning_starts
        self.total_steps = 0
        self.steps = np.zeros(n, dtype=np.int64)
        self.elapsed = np.zeros(n)
        self.target_distance = self.fraction * self._lap_length
        self.snap: Snapshot | None = None
        self._last_obs: np.ndarray | None = None
        self.render_mode: str | None = None  # read by SB3's VecEnv
        # The hinted projection searches as far as a car can go in three steps at its top speed (at least a few
        # segments), not the default 5 % of a lap: on a 4 km circuit that is 10x fewer candidates per car.
        # Per track of a set: each its own.
        top = self.vehicle.gearing_top_speed_mps
        windows = tuple(
            float(min(0.05 * t.length, max(3.0 * top * self.dt, 4.0 * t.seg_len.max()))) for t in self.tracks
        )
        self._window_m: float | tuple[float, ...] = windows if len(windows) > 1 else windows[0]
        # Per-termination lookups (index NO_TERMINATION, -1, reads the last entry and is masked out). The kinds are
        # coded as the compiled step codes them (fused.Kind), so both paths read `code` alike.
        self._kinds = np.array([int(Kind[t.kind.upper()]) for _, t in self.terminations] + [NO_TERMINATION])
        self._penalties = np.array([t.penalty for _, t in self.terminations] + [0.0])
        self._names = np.array([name for name, _ in self.terminations] + [""], dtype=object)
        # Shared read-only results of a step where nothing ended.
        self._none, self._no_reason, self._no_lap = (
            np.zeros(n, dtype=bool),
            np.full(n, "", dtype=object),
            np.full(n, np.nan),
        )
        for arr in (self._none, self._no_reason, self._no_lap):
            arr.setflags(write=False)
        #: The compiled observation / reward / termination step, None where a component has no compiled form (a
        #: plugin's) or ``compiled=False``.
        # With objects the generic path runs: the compiled step's LiDAR does not see them.
        fusable = compiled and self.objects is None
        self.fused = (
            FusedPlan.build(self.observers, self.rewards, self.terminations, n, *self._set_tables())
            if fusable
            else None
        )
        self._obs_dim = int(self._obs_low.shape[0])
        self._all = np.arange(n)
        if self.action_map.needs_baseline:
            # After everything else: the provider reads the built core (its spec, track and backend state).
            self.action_map.set_baseline(baseline_controller_for(self))

    def _set_tables(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The compiled step's per-track tables (each segment's track, each track's length); None for one track,
        whose step then reads neither."""
        if self.atlas.size == 1:
            return None, None
        return self.atlas.row_member, self.atlas.lengths

    @staticmethod
    def _sources(spec: ExperimentSpec) -> dict[str, str]:
        """Each observation, reward and termination component's key -> where its type was registered."""
        families = (("observation", OBSERVATIONS), ("reward", REWARDS), ("termination", TERMINATIONS))
        return {
            f"{family}.{name}": registry.get(c.type).source  # type: ignore[attr-defined]
            for family, registry in families
            for name, c in getattr(spec, family).items()
        }

    @staticmethod
    def _check_collision_termination(spec: ExperimentSpec) -> None:
        """Warn when objects are configured but no termination ends an episode on contact (cars then drive
        through them)."""
        types = {c.type for c in spec.termination.values()}
        if not types & {"collision", "deepracer_crashed"}:
            warnings.warn(
                "objects are configured but no termination ends an episode on contact: add "
                "+termination.collision.type=collision (DeepRacer presets: termination=deepracer), or the cars "
                "drive through the objects",
                stacklevel=3,
            )

    # -- stage -------------------------------------------------------------------------------------------------

    def set_stage(
        self,
        fraction: float,
        increment: float = 0.0,
        final_fraction: float = 1.0,
        random_start: RandomStart | None = None,
    ) -> None:
        """Episodes from now on end successfully after ``fraction`` of a lap, starting as ``random_start`` says
        (None: at the start line, on the centre line, heading along it).

        The stage is also recorded in ``world.shared["stage"]`` (``fraction`` and ``random_start``, None for
        start-line episodes such as evaluation laps) for components that behave differently per stage."""
        self.fraction = fraction
        self.increment = increment
        self.final_fraction = max(final_fraction, fraction)
        self.random_start = random_start if random_start is not None else RandomStart(enabled=False)
        self.world.shared["stage"] = {"fraction": fraction, "random_start": random_start}

    def set_start_plan(self, plan: StartPlan | None) -> None:
        """The poses and speeds that ``random_start.from_plan`` draws training starts from, instead of the plan the
        core would ask the lap-time wing for at its first such start (None: none; such starts then fall back to
        the centre line, with a warning). A set's first track's (:meth:`set_start_plans` gives every track's)."""
        self.start_plans[0] = plan
        self._plans_asked[0] = True

    def set_start_plans(self, plans: list[StartPlan | None]) -> None:
        """:meth:`set_start_plan` for every track of the set, in its order (each plan on its track alone, in its
        own coordinates)."""
        if len(plans) != self.atlas.size:
            raise ValueError(f"{len(plans)} start plans for {self.atlas.size} tracks")
        self.start_plans = list(plans)
        self._plans_asked = [True] * self.atlas.size

    @property
    def start_plan(self) -> StartPlan | None:
        """The first track's start plan (see :meth:`set_start_plan`)."""
        return self.start_plans[0]

    # -- reset -------------------------------------------------------------------------------------------------

    def reset(
        self, index: np.ndarray | None = None, seed: int | None = None, tracks: np.ndarray | None = None
    ) -> np.ndarray:
        """Start new episodes for cars ``index`` (all when None); return the whole batch's observations.

        Args:
            index: the cars.
            seed: reseed the env's generator first.
            tracks: a set's track (index into :attr:`tracks`) for each car of ``index``, instead of drawing them.
        """
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        idx = np.arange(self.n) if index is None else np.asarray(index)
        if tracks is not None and idx.size:
            pinned = np.broadcast_to(np.asarray(tracks, dtype=np.int64), idx.shape)
            if pinned.size and not ((pinned >= 0) & (pinned < self.atlas.size)).all():
                raise ValueError(f"tracks must be 0 ... {self.atlas.size - 1}, got {tracks}")
            self._pinned = pinned.copy()
        if idx.size:
            self._place(idx)
        if self.frames is not None:
            everyone = index is None or self._last_obs is None
            rows = np.arange(self.n) if everyone else idx
            ctx = self._context(np.zeros((self.n, *self.action_shape)), np.zeros(self.n)) if everyone else None
            frames = self._observe(ctx if ctx is not None else self._subset_context(idx))
            obs = self._last_obs = self.frames.start(rows, frames)
            return obs
        if self.fused is not None:
            assert self.snap is not None
            if index is None or self._last_obs is None:
                obs, rows = np.empty((self.n, self._obs_dim), dtype=np.float32), np.arange(self.n)
            else:
                obs, rows = self._last_obs.copy(), idx  # the other cars' observations are the last step's
            self.fused.observe(rows, self.snap, self.backend.state, obs)
        elif index is None or self._last_obs is None:
            obs = self._observe(self._context(np.zeros((self.n, *self.action_shape)), np.zeros(self.n)))
        else:
            # Only the new episodes need observing; the other cars' observations are the last step's.
            obs = self._last_obs.copy()
            obs[idx] = self._observe(self._subset_context(idx))
        self._last_obs = obs
        return self._with_extra(obs, idx)

    def observe(self) -> np.ndarray:
        """The whole batch's observations as the cars stand now (after a caller placed them on the backend by hand
        and re-measured ``snap``, as the lap-time wing's replay does); also the next step's previous observation."""
        assert self.snap is not None, "call reset() first"
        rows = np.arange(self.n)
        if self.frames is not None:
            obs = self._last_obs = self.frames.start(rows, self._observe(self._subset_context(rows)))
            return obs
        if self.fused is not None:
            obs = np.empty((self.n, self._obs_dim), dtype=np.float32)
            self.fused.observe(rows, self.snap, self.backend.state, obs)
        else:
            obs = self._observe(self._subset_context(rows))
        self._last_obs = obs
        return self._with_extra(obs, rows)

    def _with_extra(self, obs: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """``obs`` with the action map's columns (cars ``rows`` measured afresh); ``obs`` itself where it has none.
        The stored previous observation keeps the components' columns only (the compiled step's width)."""
        if not self._measure:
            return obs
        columns = self.action_map.observation(np.asarray(rows))
        return np.concatenate([obs, columns], axis=1) if columns.shape[1] else obs

    def _subset_context(self, idx: np.ndarray) -> StepContext:
        """A context of cars ``idx`` only, at rest (for observing fresh episodes)."""
        assert self.snap is not None
        snap, k = self.snap.take(idx), idx.size
        return StepContext(
            track=self.track,
            state=self.backend.state.take(idx),
            before=snap,
            after=snap,
            action=np.zeros((k, *self.action_shape)),
            steer_rate=np.zeros(k),
            dt=self.dt,
            steps=self.steps[idx],
            elapsed=self.elapsed[idx],
            target_distance=self.target_distance[idx],
            rng=self.rng,
            cars=idx,
            lap_length=self._lap_length[idx],
            track_index=self.track_index[idx],
        )

    @property
    def action_shape(self) -> tuple[int, ...]:
        return self.action_space.shape or ()

    def _place(self, idx: np.ndarray) -> None:
        """Start episodes for cars ``idx``: each draws its track (a set's), then its start on that track."""
        atlas = self.atlas
        if atlas.size > 1:
            pinned, self._pinned = self._pinned, None
            self.track_index[idx] = pinned if pinned is not None else self.draw.sample(self.rng, idx.size)
            self._lap_length[idx] = atlas.lengths[self.track_index[idx]]
            rs = self.random_start
            if not (rs.enabled and rs.from_plan):
                # Every car on its own track's centre line at once (one draw per quantity, one compiled look-up).
                frame = functools.partial(atlas.frame_at, members=self.track_index[idx])
                self._finish_place(idx, *self._start_on_line(frame, self._lap_length[idx], idx, rs))
                self._sort_by_track()
                return
            # Track by track (each its own plan), in the set's order; every car placed in one call at the end.
            groups = [(k, idx[self.track_index[idx] == k]) for k in range(atlas.size)]
        else:
            groups = [(0, idx)]
        groups = [(k, rows) for k, rows in groups if rows.size]
        starts = [self._start_on(k, rows) for k, rows in groups]
        if len(starts) == 1:
            rows, (x, y, yaw, speed, seg0) = groups[0][1], starts[0]
        else:
            rows = np.concatenate([rows for _, rows in groups])
            x, y, yaw, speed, seg0 = (np.concatenate(parts) for parts in zip(*starts, strict=True))
        self._finish_place(rows, x, y, yaw, speed, seg0)
        self._settle()
        self._sort_by_track()

    def _settle(self) -> None:
        """Give the settled plan starts of this reset the plan's lateral velocity, yaw rate and steering."""
        pending, self._settling = self._settling, []
        if not pending:
            return
        settle = getattr(self.backend, "settle", None)
        if settle is None:
            if not self._warned_unsettled:
                warnings.warn(
                    f"curriculum.random_start.settled: backend={self.spec.backend.type} cannot set a car's yaw rate "
                    "and steering at a reset; plan starts begin with only their forward speed",
                    stacklevel=3,
                )
                self._warned_unsettled = True
            return
        lock = self.vehicle.max_steer_rad
        for rows, vy, yaw_rate, steer in pending:
            settle(rows, vy, yaw_rate, steer)
            self.action_map.settle(rows, np.clip(steer / lock, -1.0, 1.0))

    def _sort_by_track(self) -> None:
        """The compiled step evaluates a set's cars track by track (its tables stay in the cache meanwhile)."""
        if self.fused is not None and self.atlas.size > 1:
            self.fused.order = np.argsort(self.track_index, kind="stable").astype(np.int64)

    def _start_on(self, k: int, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Starts of cars ``idx`` on track ``k``: (x, y, yaw, speed, segment), the segment a row of the atlas."""
        track, rs = self.tracks[k], self.random_start
        if rs.enabled and rs.from_plan and not self._plans_asked[k]:
            # A core built by hand (gymnasium.make, a notebook) starts where racekit train's would: the limit's plan
            # (solved once per track and car, then cached), each track's on that track alone.
            self.start_plans[k] = start_plan_for(self.spec.per_track()[k][1], track)
            self._plans_asked[k] = True
        plan = self.start_plans[k] if (rs.enabled and rs.from_plan) else None
        if rs.enabled and rs.from_plan and plan is None and not self._warned_no_plan:
            warnings.warn(
                "curriculum.random_start.from_plan: no plan of the limit for this car and backend (or None was "
                "handed to set_start_plan); starting on the centre line instead",
                stacklevel=3,
            )
            self._warned_no_plan = True
        if plan is not None:
            x, y, yaw, speed, seg0 = self._start_on_plan(track, idx, plan, rs)
        else:
            x, y, yaw, speed, seg0 = self._start_on_line(track.frame_at, track.length, idx, rs)
        return x, y, yaw, speed, seg0 + self.atlas.base[k]  # the track's segment as the atlas's row

    def _start_on_line(
        self,
        frame: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
        length: float | np.ndarray,
        idx: np.ndarray,
        rs: RandomStart,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Starts of cars ``idx`` on (or jittered about) the centre line: ``frame`` looks arc lengths up (a track's
        :meth:`~racekit.tracks.Track.frame_at`, or the atlas's for each car's track), ``length`` is the lap (one,
        or each car's)."""
        k = idx.size
        if rs.enabled and rs.advance_fraction is not None:
            # Round robin: each new episode starts advance_fraction of a lap further on than the one before.
            count = self._starts + np.arange(k)
            s0 = ((rs.offset_fraction + count * rs.advance_fraction) % 1.0) * length
            self._starts += k
        elif not rs.enabled:
            s0 = np.zeros(k)
        elif isinstance(length, float):
            s0 = self.rng.uniform(0.0, length, k)
        else:  # rng.uniform(0, length) with each car's lap, drawn as numpy does it (0 + length * u)
            s0 = length * self.rng.random(k)
        points, heading, w_left, w_right, seg0 = frame(s0)
        x, y, yaw = points[:, 0], points[:, 1], heading
        if rs.enabled:
            margin = 0.5 * self.vehicle.width_m
            room_left = np.minimum(rs.lateral_m, np.maximum(w_left - margin, 0.0))
            room_right = np.minimum(rs.lateral_m, np.maximum(w_right - margin, 0.0))
            # rng.uniform(-room_right, room_left), drawn as numpy does it (low + (high - low) * u), without its
            # per-call cost with array bounds (10 us: more than the rest of a reset's arithmetic).
            d0 = -room_right + (room_left + room_right) * self.rng.random(k)
            # Shifted along the left normal (-sin, cos) of the heading.
            x, y = x - d0 * np.sin(heading), y + d0 * np.cos(heading)
            yaw = heading + np.radians(self.rng.uniform(-rs.heading_deg, rs.heading_deg, k))
        if rs.enabled and self.objects is not None:
            x, y, yaw = self._clear_start(idx, x, y, yaw)
        low, high = rs.speed_range
        speed = self.rng.uniform(low, high, k) if (rs.enabled and high > low) else np.full(k, low)
        return x, y, yaw, speed, seg0

    def _clear_start(
        self, idx: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """DeepRacer's training start beside an object: a car whose start has an object (where its world's objects
        stand now, before they are laid out afresh, as DeepRacer resets the car first) less than
        ``objects.start_clear_m`` along the centre line starts in the other lane, heading to its next point."""
        assert self.objects is not None
        x, y, yaw = x.copy(), y.copy(), yaw.copy()
        moved = self.objects.start_lanes(idx, np.stack([x, y], axis=1), self.spec.objects.start_clear_m)
        for r, outer in moved:
            (x[r], y[r]), yaw[r] = outer[0], outer[1]
        return x, y, yaw

    def _finish_place(
        self, idx: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, speed: np.ndarray, seg0: np.ndarray
    ) -> None:
        """Put cars ``idx`` there (``seg0``: their start segments, rows of the atlas) and start their episodes."""
        if self.objects is not None:
            self.objects.reset(idx, self.rng)
        if self.atlas.size == 1:
            self.backend.place(idx, x, y, yaw, speed)
        else:  # the set's tracks overlap in the plane: simple2d's walls start from the car's own segment
            self.backend.place(idx, x, y, yaw, speed, segment=seg0)  # type: ignore[call-arg]
        self.action_map.reset(idx)
        self.steps[idx] = 0
        self.elapsed[idx] = 0.0
        self.target_distance[idx] = self.fraction * self._lap_length[idx]
        if self.snap is None:
            # A set's tracks overlap: each car is searched for on its own track only (its first segment a hint).
            hint = None if self.atlas.size == 1 else self.atlas.base[self.track_index]
            self.snap = snapshot(self.atlas, self.backend.state, hint=hint)
        # The start's own segment is the hint: a local search, not a global one (and right on a figure-of-eight).
        restart(self.snap, self.atlas, self.backend.state, idx, seg0, self._window_m)
        self._update_grade(idx)

    def _start_on_plan(
        self, track: Track, idx: np.ndarray, plan: StartPlan, rs: RandomStart
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Starts of cars ``idx`` at plan points drawn uniformly, jittered by ``lateral_m`` and ``heading_deg``, at a
        share of the plan's speed; ``standing_share`` of them at the start line at rest instead (``track``'s
        coordinates). Settled starts (``rs.settled``) are queued for :meth:`_settle`: their speed is the plan's
        forward speed, the rest of its motion follows once the cars are placed."""
        k = idx.size
        j = self.rng.integers(0, len(plan), k)
        x, y, yaw, seg0 = plan.x[j].copy(), plan.y[j].copy(), plan.yaw[j].copy(), plan.segment[j].copy()
        low, high = rs.plan_speed_range
        share = self.rng.uniform(low, high, k) if high > low else np.full(k, low)
        speed = plan.speed[j] * share
        settled = rs.settled and plan.has_motion
        if rs.settled and not settled and not self._warned_unsettled:
            warnings.warn(
                "curriculum.random_start.settled: this plan has only poses and speeds (not the T_ref solution, e.g. "
                "an estimated limit); plan starts begin with their forward speed only",
                stacklevel=4,
            )
            self._warned_unsettled = True
        if settled:
            assert plan.vy is not None and plan.yaw_rate is not None and plan.steer is not None
            # The same path at another speed: velocities and yaw rate scale with it, the wheels' angle stays.
            vy, yaw_rate, steer = plan.vy[j] * share, plan.yaw_rate[j] * share, plan.steer[j].copy()
            speed = np.sqrt(np.maximum(speed**2 - vy**2, 0.0))  # forward; the speed over ground stays the plan's
        if rs.lateral_m > 0.0:
            # Up to lateral_m either way, but never off the road: the plan runs at the edges in and out of every
            # corner, where an unclipped shift put the car's centre off the road before its first step (7.3 % of
            # the plan starts on Spielberg, 31 % on DeepRacer's re:Invent 2018 track: benchmarks/start_placement.py).
            # A side is clipped so that the whole car stays on the road, or not shifted towards at all where the
            # plan is closer to it than half a car's width. Unclipped, the draw is rng.uniform(-lateral_m,
            # lateral_m)'s, number for number.
            room_left = room_right = np.full(k, rs.lateral_m)
            if plan.edge_left is not None and plan.edge_right is not None:
                half = 0.5 * self.vehicle.width_m
                room_left = np.minimum(rs.lateral_m, np.maximum(plan.edge_left[j] - half, 0.0))
                room_right = np.minimum(rs.lateral_m, np.maximum(plan.edge_right[j] - half, 0.0))
            shift = -room_right + (room_left + room_right) * self.rng.random(k)
            x, y = x - shift * np.sin(yaw), y + shift * np.cos(yaw)
        if rs.heading_deg > 0.0:
            yaw = yaw + np.radians(self.rng.uniform(-rs.heading_deg, rs.heading_deg, k))
        if rs.standing_share > 0.0:
            standing = self.rng.random(k) < rs.standing_share
            if np.count_nonzero(standing):
                points, heading, _, _, seg_start = track.frame_at(np.zeros(int(np.count_nonzero(standing))))
                x[standing], y[standing], yaw[standing] = points[:, 0], points[:, 1], heading
                seg0[standing], speed[standing] = seg_start, 0.0
                if settled:
                    vy[standing], yaw_rate[standing], steer[standing] = 0.0, 0.0, 0.0
        if settled:
            self._settling.append((idx.copy(), vy, yaw_rate, steer))
        return x, y, yaw, speed, seg0

    def _update_grade(self, idx: np.ndarray | slice) -> None:
        """Backends without elevation of their own read the road grade under each car (signed by direction)."""
        assert self.snap is not None
        st, snap = self.backend.state, self.snap
        if not self.atlas.has_elevation:
            return
        if self.atlas.size == 1:
            st.pitch[idx] = self.track.grade_at(snap.s[idx]) * np.cos(snap.heading_error[idx])
            st.z[idx] = self.track.elevation_at(snap.s[idx])
            return
        rows = np.arange(self.n)[idx]
        for k, track in enumerate(self.tracks):
            on = rows[self.track_index[rows] == k]
            if on.size:
                st.pitch[on] = track.grade_at(snap.s[on]) * np.cos(snap.heading_error[on])
                st.z[on] = track.elevation_at(snap.s[on])

    # -- step --------------------------------------------------------------------------------------------------

    def _context(self, actions: np.ndarray, steer_rate: np.ndarray, before: Snapshot | None = None) -> StepContext:
        assert self.snap is not None
        return StepContext(
            track=self.track,
            state=self.backend.state,
            before=before if before is not None else self.snap,
            after=self.snap,
            action=actions,
            steer_rate=steer_rate,
            dt=self.dt,
            steps=self.steps,
            elapsed=self.elapsed,
            target_distance=self.target_distance,
            rng=self.rng,
            lap_length=self._lap_length,
            track_index=self.track_index,
        )

    def _observe(self, ctx: StepContext) -> np.ndarray:
        if self._image is not None:
            return self._image.fn(ctx)  # uint8 frames, within their bounds by construction
        obs = np.empty((ctx.steps.shape[0], self._obs_low.shape[0]), dtype=np.float32)
        for observer, columns in zip(self.observers, self._obs_columns, strict=True):
            block = observer.fn(ctx)
            obs[:, columns] = block if block.ndim == 2 else block[:, None]
        np.maximum(obs, self._obs_low, out=obs)
        return np.minimum(obs, self._obs_high, out=obs)

    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every car by one action period.

        Raises:
            ActionError: an action is NaN or infinite (checked before anything moves, so the cars, the action
                map's state and the counters are as before the call).
        """
        assert self.snap is not None, "call reset() first"
        if not np.isfinite(actions).all():  # one check of the whole batch: the only cost a finite step pays
            raise non_finite_action(actions)
        before = self.snap
        controls, steer_rate = self.action_map.controls(actions)
        objects = self.objects
        if objects is not None:
            objects.advance(self.dt)  # the bots move on; the backend tests contact against where they get to
        self.backend.advance(controls, self.dt)
        if objects is not None and not self._contact_in_backend:
            st = self.backend.state
            objects.check(st.x, st.y, st.yaw)
        self.steps += 1
        self.elapsed += self.dt
        self.total_steps += self.n
        self.snap = snapshot(
            self.atlas, self.backend.state, hint=before.index, previous=before, window_m=self._window_m
        )
        if self.atlas.has_elevation:
            self._update_grade(slice(None))
        n = self.n
        if self.fused is not None:
            obs = np.empty((n, self._obs_dim), dtype=np.float32)
            reward, code = np.empty(n), np.empty(n, dtype=np.int64)
            ended = self.fused.step(
                before, self.snap, self.backend.state, steer_rate, self.elapsed, self.target_distance, self.steps,
                obs, reward, code,
            )  # fmt: skip
            self._last_obs = obs
            obs = self._with_extra(obs, self._all) if self._measure else obs
            return self._ended(code, before, obs, reward) if ended else self._running(obs, reward)
        ctx = self._context(np.asarray(actions), steer_rate, before=before)

        # Terminations in config order; the first that fires names the reason and adds its penalty. Most steps
        # nothing fires: then no per-kind arrays are built at all.
        code_or_none: np.ndarray | None = None
        for k, (name, term) in enumerate(self.terminations):
            fired = term.fn(ctx)
            if np.count_nonzero(fired):  # several times cheaper than .any() on small arrays
                if code_or_none is None:
                    code_or_none = np.full(n, NO_TERMINATION, dtype=np.int64)
                fired = fired & (code_or_none < 0)
                code_or_none[fired] = k
            ctx.terminated_by[name] = fired
        if code_or_none is None:
            ctx.failed, ctx.truncated, ctx.succeeded, ctx.any_ended = self._none, self._none, self._none, False
            reward = np.zeros(n)
        else:
            ended_mask = code_or_none >= 0
            kind = self._kinds[code_or_none]
            ctx.failed, ctx.truncated = ended_mask & (kind == _FAILURE), ended_mask & (kind == _TRUNCATION)
            ctx.succeeded = ended_mask & (kind == _SUCCESS)
            ctx.any_ended = bool(np.count_nonzero(ctx.failed | ctx.truncated))
            reward = np.where(ended_mask, self._penalties[code_or_none], 0.0)
        for reward_term in self.rewards:
            reward += reward_term(ctx)
        if self.frames is not None:
            obs = self._last_obs = self.frames.push(self._observe(ctx))
        else:
            obs = self._last_obs = self._observe(ctx)
            obs = self._with_extra(obs, self._all) if self._measure else obs
        if code_or_none is None:
            return self._running(obs, reward)
        return self._ended(code_or_none, before, obs, reward)

    def _completion(self) -> np.ndarray:
        assert self.snap is not None
        return self.snap.distance / self._lap_length

    def _running(self, obs: np.ndarray, reward: np.ndarray) -> StepResult:
        """The result of a step where no episode ended (shared read-only flags)."""
        return StepResult(
            obs, reward, self._none, self._none, self._no_reason, self._no_lap, self._completion(), self.track_index
        )

    def _ended(self, code: np.ndarray, before: Snapshot, obs: np.ndarray, reward: np.ndarray) -> StepResult:
        """The result of a step where some episodes ended: ``code`` is the index of the termination that ended
        each (NO_TERMINATION: none)."""
        assert self.snap is not None
        # The kind of the termination that ended each episode (-1: running): the kinds exclude one another.
        kind = self._kinds[code]
        success = kind == _SUCCESS
        lap_time = self._no_lap
        if np.count_nonzero(success):
            lap_time = np.full(self.n, np.nan)
            # Interpolate within the step, so lap times are not quantised to the action period.
            gained = np.maximum(self.snap.distance - before.distance, 1e-9)
            over = np.clip((self.snap.distance - self.target_distance) / gained, 0.0, 1.0)
            lap_time[success] = (self.elapsed - over * self.dt)[success]
            if self.increment > 0.0 and self.total_steps > self.learning_starts:
                self.fraction = min(self.fraction + self.increment, self.final_fraction)
        ended = np.flatnonzero(code >= 0)
        reason = self._no_reason.copy()  # object arrays are slow to build with np.where: fill only the ended
        reason[ended] = self._names[code[ended]]
        if self.atlas.size > 1:  # what track_set.draw=hardness weighs by
            self.draw.record(self.track_index[ended], self.snap.distance[ended] / self.target_distance[ended])
        return StepResult(
            obs=obs,
            reward=reward,
            terminated=(kind == _FAILURE) | success,
            truncated=kind == _TRUNCATION,
            reason=reason,
            lap_time=lap_time,
            completion=self._completion(),
            track=self.track_index.copy(),
        )
