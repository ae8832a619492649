"""The limit entry: what :func:`racekit.laptime.limit.solve_limit` returns and :mod:`racekit.laptime.cache` stores.

One JSON object per solve (track geometry, vehicle, grid step, margin, solver version), typed here key by key so
that its readers (laptime/, the drivers, the ``racekit optimal`` and ``racekit evaluate controller=baseline``
commands, ``benchmarks/laptime.py``) and its writers agree on it. The types describe the JSON as it is; the cache's
format is unchanged (lap times in seconds, lengths in metres, speeds in m/s, arrays as lists of floats). Keys marked
``NotRequired`` are absent from some entries: the replay's results until a baseline run has written them,
``qss_version`` in entries from before it (read as ``"1"``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal, NotRequired, TypedDict, cast


class Check(TypedDict):
    """One consistency check of a solve (``docs/laptime.md``, step 7).

    Keys:
        value: the measured quantity (``pm_below_ref``: ``T_pm / T_ref``; ``qss_within_3pct``: ``T_qss / T_ref - 1``;
            ``mesh``: ``T_ref(ds / 2) / T_ref - 1``); None where it could not be measured.
        ok: within the check's tolerance.
        t_ref_half_ds_s: ``mesh`` only: ``T_ref`` at half the grid step, s.
        note: why there is no value (``mesh``: the ``ds / 2`` solve did not converge).
    """

    value: float | None
    ok: bool
    t_ref_half_ds_s: NotRequired[float]
    note: NotRequired[str]


class LimitChecks(TypedDict, total=False):
    """The checks a solve reports, by name (each only where it was run; written by ``solve_limit``, the QSS ones
    rewritten when the QSS level is recomputed).

    Keys:
        pm_below_ref: the point mass is no slower than the single-track model (up to ``PM_TOLERANCE``).
        qss_within_3pct: ``T_qss`` within 3 % of ``T_ref``.
        mesh: ``T_ref`` moves less than ``MESH_TOLERANCE`` when the grid step halves.
    """

    pm_below_ref: Check
    qss_within_3pct: Check
    mesh: Check


class QssStats(TypedDict):
    """``stats.qss``: the cheap level's statistics (written by ``qss_level``).

    Keys:
        wall_s: its wall time, s.
        points: points of the reference grid.
        length_weight: the blend towards the shortest path of ``T_qss``'s line (0: minimum curvature).
        qss_version: the QSS version that computed it (:data:`racekit.laptime.cache.QSS_VERSION`).
        t_qss_v1_s: QSS version 1's ``T_qss`` (no cornering drag, the first four lines), s.
        recomputed_from: where the level was recomputed in a cached entry: the old ``t_qss_s`` and ``qss_version``.
    """

    wall_s: float
    points: int
    length_weight: float
    qss_version: str
    t_qss_v1_s: float
    recomputed_from: NotRequired[dict[str, Any]]


class LimitStats(TypedDict):
    """``stats``: how the solve went (written by ``solve_limit``).

    Keys:
        cache_hit: the entry was read from the cache (set on every read; stored as False).
        shipped: the entry was read from the limits shipped with racekit (:mod:`racekit.laptime.shipped`), not
            solved on this machine (set on every such read).
        qss: the cheap level's statistics.
        pm: the point-mass solve's (IPOPT's ``status``, ``success``, ``iterations``, ``wall_s``, ...).
        ref: the single-track solve's, the same keys plus its gear solves (``status`` says why where it was not
            attempted).
        ref_half_ds: the mesh check's single-track solve at ``ds / 2``, where it ran.
        total_wall_s: the whole solve's wall time, s.
    """

    cache_hit: bool
    shipped: NotRequired[bool]
    qss: QssStats
    pm: dict[str, Any]
    ref: dict[str, Any]
    ref_half_ds: NotRequired[dict[str, Any]]
    total_wall_s: NotRequired[float]


class EnvelopeTable(TypedDict):
    """``envelope``: the g-g envelope the solves used, as :class:`racekit.laptime.envelope.Envelope` defines it.

    Keys:
        speeds_mps: (K,) speeds, m/s.
        ay_max: (K,) lateral limit, m/s^2.
        ax_max: (K,) net forward acceleration at full throttle, m/s^2.
        ax_min: (K,) net acceleration at full brake, m/s^2 (< 0).
        v_max: top speed, m/s.
    """

    speeds_mps: list[float]
    ay_max: list[float]
    ax_max: list[float]
    ax_min: list[float]
    v_max: float


class LimitLine(TypedDict):
    """``line``: the racing line to drive (written by ``solve_limit``): ``T_ref``'s solution where it converged,
    else the minimum-curvature line with its QSS speeds. Every array has one value per grid point.

    Keys:
        source: ``"t_ref"`` or ``"qss"``.
        s: arc length along the reference line (``t_ref``) or along the line itself (``qss``), m.
        x: the line's points, m.
        y: the line's points, m.
        speed: speed, m/s.
        n: ``t_ref`` only: lateral offset from the reference line, m (left positive).
        t: ``t_ref`` only: time from the start of the lap, s.
        steer: ``t_ref`` only: road-wheel angle, rad.
        yaw: ``t_ref`` only: heading, rad.
        f_drive: ``t_ref`` only: drive force, N.
        f_brake: ``t_ref`` only: brake force, N.
        solution: ``t_ref`` only: the whole solution, every state and command of
            :mod:`racekit.laptime.singletrack` on the reference grid (the replay's warm start).
    """

    source: Literal["t_ref", "qss"]
    s: list[float]
    x: list[float]
    y: list[float]
    speed: list[float]
    n: NotRequired[list[float]]
    t: NotRequired[list[float]]
    steer: NotRequired[list[float]]
    yaw: NotRequired[list[float]]
    f_drive: NotRequired[list[float]]
    f_brake: NotRequired[list[float]]
    solution: NotRequired[dict[str, list[float]]]


class ReplaySetup(TypedDict):
    """``replay_plan.setup``: the problem the replay plan was solved for (a kept plan is reused only for the same).

    Keys:
        mu_scale: friction share the plan uses.
        margin_share: its edge margin, share of the median road width.
        slip_share: both axles' slip angles within this share of the tyres' peak (None: free).
    """

    mu_scale: float
    margin_share: float
    slip_share: float | None


class StandingSetup(ReplaySetup):
    """``standing_plan.setup``: the replay plan's setup and where the car stands on the plan's line at the start.

    Keys:
        start_n: lateral offset from the plan's reference line, m (3 decimals).
        start_xi: heading against the line, rad (4 decimals).
    """

    start_n: float
    start_xi: float


class ReplayPlanRecord(TypedDict):
    """``replay_plan``: the flying replay plan (written by :func:`racekit.laptime.drivers.replay.replay_plan`).

    Keys:
        setup: its problem.
        stats: the solve's statistics (IPOPT's, plus ``lap_s``, the plan's lap, s; ``margin_m``, its edge margin,
            m; ``warm_start``, how it was started).
        plan: :meth:`racekit.laptime.drivers.lqr.ReplayPlan.to_dict`'s arrays; None where the solve did not converge.
    """

    setup: ReplaySetup
    stats: dict[str, Any]
    plan: dict[str, Any] | None


class StandingPlanRecord(TypedDict):
    """``standing_plan``: the plan of a lap from rest (written by
    :func:`racekit.laptime.drivers.replay.standing_plan`).

    Keys:
        setup: its problem.
        stats: the solve's statistics (IPOPT's, plus ``lap_s``, the launch and the optimum, s; ``launch_s``,
            ``launch_points``, ``start_speed_mps``: the closed-form launch's time, grid points and final speed).
        plan: the plan's arrays on the lap's grid; None where the solve did not converge.
    """

    setup: StandingSetup
    stats: dict[str, Any]
    plan: dict[str, Any] | None


class LimitEntry(TypedDict):
    """One limit entry. ``solve_limit`` writes every key but the last eight; the baseline command
    (``racekit evaluate controller=baseline``) writes the replay's, and ``solve_limit`` carries them over when it
    solves the same key again.

    Keys:
        track: the track's name.
        track_length_m: its centre line's length, m (3 decimals).
        vehicle: the vehicle's name.
        key: the cache key (:func:`racekit.laptime.cache.cache_key`; ``_est<digest>`` appended for an estimated
            limit).
        solver_version: :data:`racekit.laptime.cache.SOLVER_VERSION` of the solve.
        qss_version: :data:`racekit.laptime.cache.QSS_VERSION` of its QSS level (absent: ``"1"``).
        ds_m: grid step, m.
        margin_m: edge margin, m.
        max_iter: IPOPT's iteration cap per solve.
        t_centre_qss_s: the QSS lap on the centre line, s.
        t_qss_s: ``T_qss``, the QSS lap on the fastest minimum-curvature line, s.
        t_pm_s: ``T_pm``, the point-mass optimum, s (None: did not converge).
        t_ref_s: ``T_ref``, the single-track optimum, flying, s (None: did not converge or not solved).
        standing_start_loss_s: what a lap from rest loses against a flying one, s.
        t_ref_standing_s: ``T_ref`` from rest at the start line (what evaluations compare with), s.
        t_replay_s: ``T_replay``, the baseline controller's best lap from rest in the simulator, s (None: none yet).
        estimated: an estimated limit, from an envelope identified in another backend (no ``T_ref``).
        envelope_source: where the envelope came from (:attr:`racekit.laptime.envelope.Envelope.source`).
        t_est_s: the estimated limit (``T_pm``), flying, s (None unless ``estimated``).
        t_est_standing_s: the estimated limit from rest, s (None unless ``estimated``).
        checks: the consistency checks.
        checks_ok: there are checks and all passed.
        stats: how the solve went.
        envelope: the envelope the solves used.
        line: the racing line.
        t_replay_ratio: ``t_replay_s / t_ref_standing_s`` (None: no lap).
        t_replay_flying_s: the replay plan's flying lap in the simulator, s (None: not completed or not run).
        t_replay_flying_ratio: ``t_replay_flying_s / t_ref_s``.
        t_replay_flying_completion: the share of that lap driven.
        t_replay_setup: the baseline run's setup (``tracker``, ``action``, ``action_hz``, the plan's setup, the
            follower's ``speed_scale``).
        replay_plan: the flying replay plan.
        standing_plan: the plan from rest.
    """

    track: str
    track_length_m: float
    vehicle: str
    key: str
    solver_version: str
    qss_version: NotRequired[str]
    ds_m: float
    margin_m: float
    max_iter: int
    t_centre_qss_s: float
    t_qss_s: float
    t_pm_s: float | None
    t_ref_s: float | None
    standing_start_loss_s: float
    t_ref_standing_s: float | None
    t_replay_s: float | None
    estimated: bool
    envelope_source: str
    t_est_s: float | None
    t_est_standing_s: float | None
    checks: LimitChecks
    checks_ok: bool
    stats: LimitStats
    envelope: EnvelopeTable
    line: LimitLine
    t_replay_ratio: NotRequired[float | None]
    t_replay_flying_s: NotRequired[float | None]
    t_replay_flying_ratio: NotRequired[float | None]
    t_replay_flying_completion: NotRequired[float | None]
    t_replay_setup: NotRequired[dict[str, Any]]
    replay_plan: NotRequired[ReplayPlanRecord]
    standing_plan: NotRequired[StandingPlanRecord]


def check_items(checks: LimitChecks) -> list[tuple[str, Check]]:
    """The checks as (name, check) pairs, in the entry's order (a TypedDict's ``items()`` types its values as
    ``object``)."""
    return list(cast("Mapping[str, Check]", checks).items())


def all_ok(checks: LimitChecks) -> bool:
    """``checks_ok``: there are checks and every one passed."""
    return bool(checks) and all(check["ok"] for _, check in check_items(checks))


def as_entry(data: Mapping[str, Any]) -> LimitEntry:
    """A JSON object read from the cache as a :class:`LimitEntry` (not validated: the cache wrote it)."""
    return cast(LimitEntry, dict(data))
