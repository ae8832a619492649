"""Replaying ``T_ref``'s solution in the simulator: ``T_replay`` and ``T_replay / T_ref``.

The replay drives a plan solved like ``T_ref`` (the same drivable problem, :mod:`racekit.laptime.singletrack`) with
both axles' slip angles kept within a share of the tyres' peak and a wider edge margin, so the LQR feedback of
:class:`~racekit.laptime.drivers.lqr.LqrTracker` has grip and road to correct with; the car keeps its full friction, and
``T_replay`` is compared with the true ``T_ref``.

:func:`replay_lap` drives one flying lap from the plan's own state at ``s = 0`` (compared with the flying ``T_ref``:
both periodic, "replaying T_ref's solution"); :func:`standing_driver` is the driver of an evaluation's lap from rest
(compared with ``t_ref_standing_s``, as agents' laps are). Both need simple2d: the plan is its model's.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from racekit.components.context import snapshot
from racekit.envs.race_env import RaceEnv
from racekit.laptime.drivers.lqr import LaunchThenTrack, LqrTracker, ReplayPlan
from racekit.laptime.drivers.stanley import LineFollower
from racekit.laptime.entry import LimitEntry, ReplayPlanRecord, ReplaySetup, StandingPlanRecord, StandingSetup
from racekit.laptime.envelope import Envelope
from racekit.laptime.limit import launch_lag
from racekit.laptime.pointmass import OcpResult, solve_point_mass
from racekit.laptime.reference import Reference, reference_line, resample
from racekit.laptime.singletrack import solve_single_track
from racekit.tracks import Track
from racekit.vehicles.params import VehicleParams

# Friction share of the replay plan: the car's own (the slip limit leaves the grip reserve; see docs/laptime.md).
DEFAULT_MU_SCALE = 1.0
# Edge margin of the replay plan, share of the median road width (T_ref keeps 2 %; the LQR strays up to ~7 %).
DEFAULT_MARGIN_SHARE = 0.08
# Slip angles of the replay plan within this share of the tyres' peak (the optimum drifts past it).
DEFAULT_SLIP_SHARE = 0.7
# The replay's action rate, Hz (the agents' default is 5 Hz; simple2d integrates at 100 Hz).
REPLAY_ACTION_HZ = 50.0
# IPOPT's cap for the plan warm-started from T_ref: every converged plan measured took <= 289 iterations per gear
# solve; one that has not converged by then is stuck (budapest/etk800 ran 3,000, 876 s, without), and the point-mass
# warm start below is cheaper than waiting.
FIRST_ATTEMPT_MAX_ITER = 600


def _tried_coarse(stats: dict[str, Any]) -> bool:
    return stats.get("warm_start", {}).get("then") == "coarse_grid"


def replay_plan(
    track: Track,
    vehicle: VehicleParams,
    entry: LimitEntry,
    mu_scale: float = DEFAULT_MU_SCALE,
    margin_share: float = DEFAULT_MARGIN_SHARE,
    slip_share: float | None = DEFAULT_SLIP_SHARE,
) -> tuple[ReplayPlan | None, dict[str, Any]]:
    """The plan to replay for a limit entry: solved once (warm-started from ``T_ref``'s path and speeds) and kept in
    the entry (``entry["replay_plan"]``; the caller stores the entry).

    Args:
        track: the track.
        vehicle: the car.
        entry: the limit entry (:func:`racekit.laptime.limit.solve_limit`) with ``T_ref``'s solution.
        mu_scale: friction share the plan uses.
        margin_share: edge margin of the plan, share of the median road width.
        slip_share: both axles' slip angles within this share of the tyres' peak slip (None: free).

    Returns:
        (the plan, or None where there is no ``T_ref`` solution or the solve did not converge; its statistics).
    """
    setup: ReplaySetup = {"mu_scale": mu_scale, "margin_share": margin_share, "slip_share": slip_share}
    kept = entry.get("replay_plan")
    # A failure kept from before the coarse-grid fallback is solved again.
    if kept is not None and kept.get("setup") == setup and (kept.get("plan") or _tried_coarse(kept["stats"])):
        arrays = kept.get("plan")
        plan = ReplayPlan.from_dict(arrays) if arrays else None
        return plan, kept["stats"]
    solution = entry.get("line", {}).get("solution")
    if entry.get("t_ref_s") is None or solution is None:
        return None, {"status": "no T_ref solution to replay"}
    ref = reference_line(track, float(entry["ds_m"]))
    width = float(np.median(np.asarray(track.w_left) + np.asarray(track.w_right)))
    margin = max(margin_share * width, float(entry["margin_m"]))
    sol = {k: np.asarray(v) for k, v in solution.items()}
    env = Envelope.from_vehicle(vehicle)
    n_guess = np.clip(sol["n"], -ref.w_right + margin, ref.w_left - margin)
    # Warm start: T_ref's path and speeds without its drift (the no-slip kinematics of the same lateral
    # acceleration, as from a point-mass solution). From the drifting solution itself IPOPT needs ~10x the
    # iterations to pull the slip angles inside the limit (oval/etk800: 727 against 78, to the same lap within 1e-4).
    guess = {"n": n_guess, "xi": sol["xi"], "v": sol["vx"], "ax": sol["ax"], "ay": sol["vx"] * sol["r"]}
    result = solve_single_track(
        ref, vehicle, env, margin, guess, max_iter=FIRST_ATTEMPT_MAX_ITER, mu_scale=mu_scale, slip_share=slip_share
    )
    warm_start: dict[str, Any] = {
        "from": "t_ref", "status": result.stats["status"], "iterations": result.stats["iterations"]
    }  # fmt: skip
    if not result.converged:
        # Where that guess is too far from the plan (T_ref's path clipped into the wider margin is not a path the
        # car can drive there), start over on a grid twice as coarse, as T_ref itself starts: a point-mass lap
        # inside the plan's own margin, the plan from it, then the plan on the full grid from that. From the
        # point-mass lap on the full grid IPOPT wandered for 3,000 iterations on shanghai/etk800 (3,251 s); the
        # coarse route took 39 + 59 iterations (228 + 296 s).
        first = result
        result, coarse_stats = _plan_from_coarse_grid(
            track, vehicle, env, ref, margin, float(entry["ds_m"]), {"n": n_guess, "xi": sol["xi"], "v": sol["vx"]},
            mu_scale, slip_share,
        )  # fmt: skip
        result.stats["wall_s"] = round(result.stats["wall_s"] + first.stats["wall_s"], 3)
        warm_start = {**warm_start, "then": "coarse_grid", **coarse_stats}
    stats = {**result.stats, "lap_s": result.lap_time_s, "margin_m": margin, "warm_start": warm_start}
    plan = None
    if result.converged:
        plan = ReplayPlan(
            xy=ref.xy, heading=ref.heading, kappa=ref.kappa, length=ref.length,
            states=result.states, controls=result.controls,
        )  # fmt: skip
    record: ReplayPlanRecord = {"setup": setup, "stats": stats, "plan": plan.to_dict() if plan is not None else None}
    entry["replay_plan"] = record
    return plan, stats


def _plan_from_coarse_grid(
    track: Track,
    vehicle: VehicleParams,
    env: Envelope,
    ref: Reference,
    margin: float,
    ds: float,
    path: dict[str, np.ndarray],
    mu_scale: float,
    slip_share: float | None,
) -> tuple[OcpResult, dict[str, Any]]:
    """The plan solved on a grid of ``2 ds`` from a point-mass lap there, then on ``ref``'s grid from it.

    Args:
        path: ``n``, ``xi``, ``v`` on ``ref``'s grid (the point-mass solve's warm start).

    Returns:
        (the last solve's result: a failed coarse solve's where one failed; the coarse solves' statuses and wall
        time).
    """
    coarse = reference_line(track, 2.0 * ds)
    guess = {k: resample(ref, coarse, v) for k, v in path.items()}
    guess["n"] = np.clip(guess["n"], -coarse.w_right + margin, coarse.w_left - margin)
    pm = solve_point_mass(coarse, env, margin, guess)
    stats: dict[str, Any] = {"point_mass_status": pm.stats["status"]}
    wall = pm.stats["wall_s"]
    result = pm
    if pm.converged:
        result = solve_single_track(
            coarse, vehicle, env, margin, {**pm.states, **pm.controls}, mu_scale=mu_scale, slip_share=slip_share
        )
        stats.update(coarse_status=result.stats["status"], coarse_lap_s=result.lap_time_s)
        wall += result.stats["wall_s"]
    if result is not pm and result.converged:
        fine = {k: resample(coarse, ref, v) for k, v in {**result.states, **result.controls}.items()}
        result = solve_single_track(ref, vehicle, env, margin, fine, mu_scale=mu_scale, slip_share=slip_share)
        result.stats["wall_s"] = round(result.stats["wall_s"] + wall, 3)
    stats["coarse_wall_s"] = round(wall, 3)
    return result, stats


# The standing plan's grid starts where the launch, at the traction limit, has reached this speed, m/s: simple2d's
# low-speed kinematic blend, which the optimal control leaves out, ends near 3 m/s (a tenth of a saloon's median
# speed on a circuit; a DeepRacer car starts its plan at 30 % of its median speed, below).
STANDING_START_SPEED = 3.0
STANDING_START_SHARE = 0.3


def standing_plan(
    track: Track,
    vehicle: VehicleParams,
    entry: LimitEntry,
    plan: ReplayPlan,
    start_n: float,
    start_xi: float,
) -> tuple[ReplayPlan | None, dict[str, Any]]:
    """The plan of a lap from rest at the start line: the same problem as :func:`replay_plan`'s, solved on an open
    grid from a standing start to the end of the lap, warm-started from the flying plan (its first braking zone
    rebuilt from a full-acceleration launch); kept in the entry (``entry["standing_plan"]``).

    A flying plan says nothing about a standing start. A car that launches to chase it arrives at the first
    braking point below the plan's speed, or above it, and never in the plan's state: on the fast straights of
    ``ims``, ``sepang``, ``catalunya`` and ``mexicocity`` the flying plan brakes into the first bend drifting (6 m/s
    of side slip at 50 m/s on ``sepang``), and a car that arrives there straight and on the throttle left the
    road, whatever the handover rule. The standing plan's first metres (to :data:`STANDING_START_SPEED`) are the
    launch at the traction limit, in closed form, which the launch controller drives (``dt/ds = 1/v`` is singular
    at rest); from there it is the optimum.

    Args:
        track: the track.
        vehicle: the car.
        entry: the limit entry.
        plan: the flying plan (:func:`replay_plan`).
        start_n: the car's lateral offset from the plan's reference line at the start, m.
        start_xi: its heading against the line there, rad.

    Returns:
        (the plan on the full grid, the launch's points holding the speeds of the closed-form launch, or None
        where the solve did not converge; its statistics: ``lap_s`` is the launch plus the optimum, from rest).
    """
    replay_setup = entry["replay_plan"]["setup"]
    setup: StandingSetup = {**replay_setup, "start_n": round(start_n, 3), "start_xi": round(start_xi, 4)}
    kept = entry.get("standing_plan")
    if kept is not None and kept.get("setup") == setup:
        arrays = kept.get("plan")
        return (ReplayPlan.from_dict(arrays) if arrays else None), kept["stats"]
    env = Envelope.from_vehicle(vehicle)
    n_pts = len(plan.heading)
    h = plan.length / n_pts
    vx = plan.states["vx"]
    a0 = float(env.ax_max[0])
    v_start = min(STANDING_START_SPEED, STANDING_START_SHARE * float(np.median(vx)))
    k0 = max(1, math.ceil(v_start**2 / (2.0 * a0 * h)))
    v0 = min(math.sqrt(2.0 * a0 * k0 * h), float(vx[k0]))
    t_launch = 2.0 * k0 * h / v0 + launch_lag(vehicle, env)  # constant acceleration from rest, then the pedal's lag
    # The open grid: points k0 .. N of the lap (the last is s = L, the flying plan's first point).
    idx = np.append(np.arange(k0, n_pts), 0)
    ref = reference_line(track, float(entry["ds_m"]))
    open_ref = Reference(
        s=np.arange(len(idx)) * h, xy=ref.xy[idx], heading=ref.heading[idx], kappa=ref.kappa[idx],
        normal=ref.normal[idx], w_left=ref.w_left[idx], w_right=ref.w_right[idx], length=(len(idx) - 1) * h,
    )  # fmt: skip
    guess = {k: np.asarray(v)[idx].astype(np.float64) for k, v in {**plan.states, **plan.controls}.items()}
    # The warm start's speeds: full acceleration from the start until they meet the flying plan's.
    k_yaw = guess["r"] / np.maximum(guess["vx"], 1e-6)
    v = v0
    for j in range(len(idx)):
        if v >= guess["vx"][j]:
            break
        scale = v / guess["vx"][j]
        guess["vx"][j], guess["vy"][j], guess["r"][j] = v, guess["vy"][j] * scale, guess["r"][j] * scale
        guess["throttle"][j] = guess["throttle_cmd"][j] = 1.0
        guess["brake"][j] = guess["brake_cmd"][j] = 0.0
        a = float(env.ax_range(v, v * v * k_yaw[j])[1])
        guess["ax"][j] = a
        v = math.sqrt(v * v + 2.0 * max(a, 0.0) * h)
    start = {"n": start_n, "xi": start_xi, "vx": v0, "vy": 0.0, "r": 0.0, "delta": 0.0}
    margin = float(entry["replay_plan"]["stats"]["margin_m"])
    result = solve_single_track(
        open_ref, vehicle, env, margin, guess, mu_scale=replay_setup["mu_scale"],
        slip_share=replay_setup["slip_share"], start=start,
    )  # fmt: skip
    stats = {
        **result.stats, "lap_s": t_launch + result.lap_time_s if result.lap_time_s is not None else None,
        "launch_s": t_launch, "launch_points": k0, "start_speed_mps": v0,
    }  # fmt: skip
    full = None
    if result.converged:
        # Back on the lap's grid: the launch's points before k0 (the launch controller's), the optimum after.
        states = {k: np.empty(n_pts) for k in result.states}
        controls = {k: np.empty(n_pts) for k in result.controls}
        for table, src in ((states, result.states), (controls, result.controls)):
            for k, values in src.items():
                table[k][k0:] = values[:-1]
                table[k][:k0] = values[0]
        states["vx"][:k0] = np.maximum(np.sqrt(2.0 * a0 * h * np.arange(k0)), 1.0)
        full = ReplayPlan(
            xy=plan.xy, heading=plan.heading, kappa=plan.kappa, length=plan.length, states=states, controls=controls
        )
    record: StandingPlanRecord = {"setup": setup, "stats": stats, "plan": full.to_dict() if full is not None else None}
    entry["standing_plan"] = record
    return full, stats


# The launch follower's speed gain: pedal per share of the plan's median speed (10 % short: full throttle).
LAUNCH_SPEED_GAIN = 20.0


def standing_driver(env: RaceEnv, entry: LimitEntry, plan: ReplayPlan) -> LaunchThenTrack:
    """The driver of a lap from rest (an evaluation's): the Stanley-type follower launches the car on ``T_ref``'s
    line with a stiff speed loop (full throttle until it is near the plan's speed: the grip caps of the follower
    still hold), then :class:`LqrTracker` drives the standing plan (:func:`standing_plan`), and half way round the
    flying plan. Where the standing plan does not converge, the tracker drives the flying plan from the launch.

    Args:
        env: the env (``action=direct``).
        entry: the limit entry (its ``line``; the standing plan is kept in it).
        plan: the flying plan.
    """
    # Where the env puts the car at rest.
    env.core.set_stage(1.0, random_start=None)
    env.reset(seed=0)
    st = env.core.backend.state
    return standing_driver_at(env, entry, plan, float(st.x[0]), float(st.y[0]), float(st.yaw[0]))


def standing_driver_at(
    env: Any, entry: LimitEntry, plan: ReplayPlan, x: float, y: float, yaw: float
) -> LaunchThenTrack:
    """:func:`standing_driver` for a car standing at ``(x, y)`` heading ``yaw`` (the env is not reset here).

    Args:
        env: the env, or anything with its ``core`` (``action=direct`` or ``action=residual``).
        entry: the limit entry.
        plan: the flying plan.
        x, y: the standing car's position, m.
        yaw: its heading, rad.
    """
    gain = LAUNCH_SPEED_GAIN / max(float(np.median(plan.states["vx"])), 1e-3)
    flying = LqrTracker(env, plan)
    # The car's pose against the plan's line.
    _, n0, xi0 = flying.locate(x, y, yaw)
    flying.reset()
    standing, stats = standing_plan(env.core.track, env.core.world.vehicle, entry, plan, n0, xi0)
    if standing is None:  # the launch on T_ref's line, then the flying plan
        return LaunchThenTrack(LineFollower(env, entry["line"], speed_scale=1.0, speed_gain=gain), flying)
    # The launch follows the standing plan's own line, which starts where the car stands: on T_ref's line the
    # follower steers across to it during the launch, and the LQR takes over with a lateral error that spun the
    # MIT racecar (0.6 m at 3.4 m/s).
    launch = LineFollower(env, plan_line(standing, env.core.world.vehicle), speed_scale=1.0, speed_gain=gain)
    handover_speed = 0.97 * float(stats["start_speed_mps"])
    return LaunchThenTrack(launch, LqrTracker(env, standing), handover_speed=handover_speed, then=flying)


def plan_line(plan: ReplayPlan, vehicle: VehicleParams) -> dict[str, Any]:
    """A plan as a line for :class:`~racekit.laptime.drivers.stanley.LineFollower`: its path (``x``, ``y``), ``speed``
    (the forward speed), the steering angle and the pedals' forces (``vehicle``'s brakes)."""
    normal = np.stack([-np.sin(plan.heading), np.cos(plan.heading)], axis=1)
    xy = plan.xy + plan.states["n"][:, None] * normal
    f_full = plan.controls["f_full"]
    return {
        "x": xy[:, 0].tolist(), "y": xy[:, 1].tolist(), "speed": plan.states["vx"].tolist(),
        "steer": plan.states["delta"].tolist(), "f_drive": (plan.states["throttle"] * f_full).tolist(),
        "f_brake": (plan.states["brake"] * vehicle.brakes.max_force_n).tolist(),
    }  # fmt: skip


def place_on_plan(env: RaceEnv, plan: ReplayPlan) -> None:
    """Put the env's car on the plan's state at its start (``s = 0``): pose, body velocities, yaw rate, steering
    angle, pedal positions, the plan's gear and (on simple2d) its load-transfer acceleration; the env's lap distance
    then counts from there. The env starts cars from rest: a flying lap needs the car at speed where the plan is."""
    core = env.core
    st = core.backend.state
    x0 = {k: float(v[0]) for k, v in plan.states.items()}
    xy = plan.xy[0] + x0["n"] * np.array([-math.sin(plan.heading[0]), math.cos(plan.heading[0])])
    index = np.array([0])
    yaw = plan.heading[0] + x0["xi"]
    core.backend.place(index, np.array([xy[0]]), np.array([xy[1]]), np.array([yaw]), np.array([x0["vx"]]))
    st.vy[0], st.yaw_rate[0], st.steer[0] = x0["vy"], x0["r"], x0["delta"]
    st.throttle[0], st.brake[0] = x0["throttle"], x0["brake"]
    st.gear[0] = int(plan.controls["gear"][0])
    ax = getattr(core.backend, "_ax", None)
    if ax is not None:  # simple2d's last-step acceleration, which sets the load transfer
        ax[0] = float(plan.controls["ax"][0])
    core.snap = snapshot(core.track, st, hint=None)


def replay_lap(env: RaceEnv, plan: ReplayPlan) -> dict[str, Any]:
    """Drive one flying lap of ``plan`` with :class:`LqrTracker`, starting on the plan's own state at ``s = 0``.

    Args:
        env: an env with ``action=direct`` (its stage is set here: one lap).

    Returns:
        ``lap_time_s`` (None where the lap was not completed), ``completion``, ``termination``, ``max_error_m``
        (largest distance from the plan's line), and the trajectory's ``t``, ``x``, ``y``, ``speed``, ``n_error``.
    """
    env.core.set_stage(1.0, random_start=None)
    driver = LqrTracker(env, plan)
    obs, _ = env.reset(seed=0)
    place_on_plan(env, plan)
    driver.reset()
    core = env.core
    rows = []
    done, t = False, 0.0
    info: dict[str, Any] = {}
    lap = None
    while not done:
        action = driver(obs)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        t += core.dt
        st = core.backend.state
        rows.append((t, float(st.x[0]), float(st.y[0]), math.hypot(float(st.vx[0]), float(st.vy[0])), driver.error_n))
        if info.get("lap_time") is not None and np.isfinite(info["lap_time"]):
            lap = float(info["lap_time"])
    traj = np.asarray(rows)
    assert core.snap is not None
    return {
        "lap_time_s": lap,
        "completion": float(min(core.snap.distance[0] / core.track.length, 1.0)),
        "termination": str(info.get("termination", "")),
        "max_error_m": float(np.max(np.abs(traj[:, 4]))),
        "t": traj[:, 0].tolist(), "x": traj[:, 1].tolist(), "y": traj[:, 2].tolist(), "speed": traj[:, 3].tolist(),
        "n_error": traj[:, 4].tolist(),
    }  # fmt: skip
