"""The physical limit: the minimum lap time of the same car (the same :class:`VehicleParams`) on the same track.

Three numbers, from cheap to exact (see ``docs/laptime.md``): ``T_qss`` (minimum-curvature line and a quasi-steady
speed profile), ``T_pm`` (point-mass optimal control inside the car's envelope) and ``T_ref`` (optimal control of
simple2d's own single-track model, the denominator of every ``ratio``). :func:`solve_limit` computes them and
caches the result; :func:`cached_limit` only looks it up.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from typing import Any, cast

import numpy as np

from racekit.core.spec import ExperimentSpec
from racekit.envs.start_plan import StartPlan, register_plan
from racekit.laptime import cache
from racekit.laptime.entry import Check, LimitChecks, LimitEntry, LimitLine, LimitStats, QssStats, all_ok
from racekit.laptime.envelope import Envelope, resistance
from racekit.laptime.gearbox import gear_force
from racekit.laptime.identify import identify_envelope
from racekit.laptime.mincurv import SolverError, length_weights, min_curvature_line
from racekit.laptime.pointmass import solve_point_mass
from racekit.laptime.qss import lap_time, speed_profile
from racekit.laptime.reference import Reference, default_ds, reference_line, resample
from racekit.laptime.singletrack import solve_single_track
from racekit.run.limit_hook import NO_LIMIT, LimitPlan, LimitReference, register_limit
from racekit.tracks import Track
from racekit.vehicles.params import VehicleParams

__all__ = ["Envelope", "LimitEntry", "SolverError", "cached_limit", "default_margin", "solve_limit"]

# The checks every solve reports (laptime.md, step 7).
QSS_TOLERANCE = 0.03
# T_pm < T_ref up to this share: a car at its governor the whole lap (a DeepRacer or the MIT racecar on the oval)
# drives the shortest path at v_max in both problems, and their two discretisations of the path's length differ by
# 1e-5 to 3e-5 of it.
PM_TOLERANCE = 1e-4
MESH_TOLERANCE = 0.002


def default_margin(track: Track) -> float:
    """Distance the car's reference point keeps from each edge in the solves: 2 % of the median road width (0.24 m
    on a 12 m road, 2 cm on a DeepRacer track), so that a tracking controller can drive the line without touching
    the env's off-road rule; it costs the limit a few hundredths of a second."""
    return float(0.02 * np.median(np.asarray(track.w_left) + np.asarray(track.w_right)))


def launch_lag(vehicle: VehicleParams, env: Envelope) -> float:
    """Time a standing start loses to the throttle's first-order lag ``tau``, s (the QSS profile from rest has none).

    From rest the drive force follows the pedal, ``1 - exp(-t / tau)`` of full throttle, up to the share ``c`` of it
    the driven tyres can take; the car then runs ``tau + t_c (1 - 1 / c)`` behind an instant launch, with
    ``t_c = -tau ln(1 - c)`` (``tau`` when the engine, not the grip, limits: 0.12 s for the DeepRacer car, 2.6 % of
    its lap). An identified envelope (another backend) has no lag of simple2d's to add: 0 then.

    Args:
        vehicle: the car.
        env: its envelope (the traction-limited launch acceleration at its lowest speed).
    """
    tau = vehicle.throttle_time_constant_s
    if tau <= 0.0 or not env.source.startswith("simple2d"):
        return 0.0
    v0 = float(env.speeds_mps[0])
    full = float(gear_force(vehicle, 1, v0))
    if full <= 0.0:
        return 0.0
    c = min(max((vehicle.mass_kg * float(env.ax_max[0]) + resistance(vehicle, v0)) / full, 1e-3), 1.0)
    if c >= 1.0:
        return tau
    t_c = -tau * math.log(1.0 - c)
    return tau + t_c * (1.0 - 1.0 / c)


def solve_limit(
    track: Track,
    vehicle: VehicleParams,
    ds: float | None = None,
    margin_m: float | None = None,
    check_mesh: bool = True,
    max_iter: int = 3000,
    use_cache: bool = True,
    verbose: bool = False,
    envelope: Envelope | None = None,
) -> LimitEntry:
    """Compute (or read from the cache) the limit of ``vehicle`` on ``track``.

    Args:
        track: the track.
        vehicle: the car.
        ds: grid step, m (default :func:`default_ds`).
        margin_m: edge margin, m (default :func:`default_margin`).
        check_mesh: also solve at ``ds / 2`` and report how much ``T_ref`` moves.
        max_iter: IPOPT's iteration cap per solve (a solve that hits it reports no number).
        use_cache: read and write the cache (a cached entry without the mesh check is recomputed when
            ``check_mesh``).
        verbose: print IPOPT's logs.
        envelope: an envelope identified in another backend (pybullet): then only ``T_qss`` and ``T_pm`` are
            computed from it (there is no single-track model of that physics to solve), and the entry is labelled
            estimated, with ``t_est_s`` (= ``T_pm``) and ``t_est_standing_s`` as its limit.

    Returns:
        The entry (:class:`~racekit.laptime.entry.LimitEntry`): ``t_qss_s``, ``t_pm_s``, ``t_ref_s`` (flying laps;
        None where a solver did not converge), ``t_ref_standing_s`` (from rest at the start line, as evaluations drive
        it: ``T_ref`` plus the standing-start loss the QSS profile measures on the same line), checks, solver
        statistics, the racing line.
    """
    ds = float(ds if ds is not None else default_ds(track, vehicle.wheelbase_m))
    margin_m = float(margin_m if margin_m is not None else default_margin(track))
    key = cache.cache_key(track, vehicle, ds, margin_m)
    if envelope is not None:
        check_mesh = False
        digest = cache.array_hash(envelope.speeds_mps, envelope.ay_max, envelope.ax_max, envelope.ax_min)
        key = f"{key}_est{digest}"
    if not use_cache:
        return _solve_limit(track, vehicle, key, ds, margin_m, check_mesh, max_iter, False, verbose, envelope)
    # Look up, solve and store under the entry's lock: a process that needs the same limit meanwhile waits, then
    # reads this one's entry rather than solving it again beside it.
    with cache.locked(key):
        return _solve_limit(track, vehicle, key, ds, margin_m, check_mesh, max_iter, True, verbose, envelope)


def _solve_limit(
    track: Track,
    vehicle: VehicleParams,
    key: str,
    ds: float,
    margin_m: float,
    check_mesh: bool,
    max_iter: int,
    use_cache: bool,
    verbose: bool,
    envelope: Envelope | None,
) -> LimitEntry:
    """:func:`solve_limit` once its cache entry is named (``key``) and, with ``use_cache``, locked."""
    estimated = envelope is not None
    replay: dict[str, Any] = {}
    if use_cache:
        hit = cache.load(key)
        if hit is not None and hit.get("max_iter") == max_iter and (not check_mesh or "mesh" in hit["checks"]):
            if hit.get("qss_version", "1") != cache.QSS_VERSION:  # only the cheap level changed: redo it alone
                hit = _recompute_qss(hit, track, vehicle, ds, margin_m, envelope)
                cache.store(key, hit)
            hit["stats"]["cache_hit"] = True
            return hit
        if hit is not None:  # recomputed (e.g. now with the mesh check): a baseline lap on the same key still holds
            # So do the replay's plans: their problem is the same key's (track, car, grid, margin, solver). By
            # prefix, as the JSON has them (whatever replay keys an older entry has).
            replay = {k: v for k, v in dict(hit).items() if k.startswith(("t_replay", "replay_plan", "standing_plan"))}
            replay = {k: v for k, v in replay.items() if v is not None}
    t_start = time.perf_counter()
    env = envelope if envelope is not None else Envelope.from_vehicle(vehicle)
    ref = reference_line(track, ds)
    level = qss_level(track, ref, env, ds, margin_m)
    stats: LimitStats = {"cache_hit": False, "qss": level["stats"], "pm": {}, "ref": {}}
    alpha, grip_line, v_grip = level["grip"]
    v_stand = speed_profile(grip_line.kappa, grip_line.ds, env, standing_start=True, cornering_drag=False)
    standing_loss = lap_time(v_stand, grip_line.ds, closed=False) - lap_time(v_grip, grip_line.ds)
    standing_loss += launch_lag(vehicle, env)
    t_qss, line, v_line = level["t_qss_s"], level["line"], level["v_line"]
    # The point-mass problem sees the envelope without the cornering drag: its warm start is that envelope's
    # fastest line and profile (the same as before the drag, so T_pm and T_ref, warm-started from it, stay).
    guess = {
        "n": alpha,
        "xi": np.arctan(np.gradient(alpha, ref.s[1])),
        "v": resample(grip_line, ref, v_grip),
    }
    pm = solve_point_mass(ref, env, margin_m, guess, max_iter=max_iter, verbose=verbose)
    stats["pm"] = pm.stats
    t_ref = None
    st = None
    if estimated:
        stats["ref"] = {"status": "not attempted: estimated limit from an identified envelope", "success": False}
    elif pm.converged:
        st = solve_single_track(ref, vehicle, env, margin_m, {**pm.states, **pm.controls}, max_iter, verbose)
        stats["ref"] = st.stats
        t_ref = st.lap_time_s
    else:
        stats["ref"] = {"status": "not attempted: the point-mass solve did not converge", "success": False}
    checks: LimitChecks = {}
    if t_ref is not None and pm.lap_time_s is not None:
        checks["pm_below_ref"] = _pm_check(pm.lap_time_s, t_ref)
        checks["qss_within_3pct"] = _qss_check(t_qss, t_ref)
    if check_mesh and st is not None and st.converged and t_ref is not None:
        fine = reference_line(track, ds / 2.0)
        warm = {k: resample(ref, fine, v) for k, v in {**st.states, **st.controls}.items()}
        st_fine = solve_single_track(fine, vehicle, env, margin_m, warm, max_iter, verbose)
        stats["ref_half_ds"] = st_fine.stats
        if st_fine.lap_time_s is not None:
            change = st_fine.lap_time_s / t_ref - 1.0
            checks["mesh"] = {
                "value": change,
                "t_ref_half_ds_s": st_fine.lap_time_s,
                "ok": abs(change) < MESH_TOLERANCE,
            }
        else:
            checks["mesh"] = {"value": None, "ok": False, "note": "the ds/2 solve did not converge"}
    entry: LimitEntry = {
        "track": track.name,
        "track_length_m": round(track.length, 3),
        "vehicle": vehicle.name,
        "key": key,
        "solver_version": cache.SOLVER_VERSION,
        "qss_version": cache.QSS_VERSION,
        "ds_m": ds,
        "margin_m": margin_m,
        "max_iter": max_iter,
        "t_centre_qss_s": level["t_centre_qss_s"],
        "t_qss_s": t_qss,
        "t_pm_s": pm.lap_time_s,
        "t_ref_s": t_ref,
        "standing_start_loss_s": standing_loss,
        "t_ref_standing_s": (t_ref + standing_loss) if t_ref is not None else None,
        "t_replay_s": None,
        "estimated": estimated,
        "envelope_source": env.source,
        "t_est_s": pm.lap_time_s if estimated else None,
        "t_est_standing_s": (pm.lap_time_s + standing_loss) if (estimated and pm.lap_time_s is not None) else None,
        "checks": checks,
        "checks_ok": all_ok(checks),
        "stats": stats,
        "envelope": {
            "speeds_mps": env.speeds_mps.tolist(),
            "ay_max": env.ay_max.tolist(),
            "ax_max": env.ax_max.tolist(),
            "ax_min": env.ax_min.tolist(),
            "v_max": env.v_max,
        },
        "line": _line(ref, st if st is not None and st.converged else None, line, v_line),
    }
    stats["total_wall_s"] = round(time.perf_counter() - t_start, 3)
    t_standing = entry["t_ref_standing_s"]
    if replay and t_standing is not None and t_ref is not None:
        cast("dict[str, Any]", entry).update(replay)
        t_replay, t_flying = entry.get("t_replay_s"), entry.get("t_replay_flying_s")
        if t_replay is not None:
            entry["t_replay_ratio"] = t_replay / t_standing
        if t_flying is not None:
            entry["t_replay_flying_ratio"] = t_flying / t_ref
    if use_cache:
        cache.store(key, entry)
    return entry


def qss_level(track: Track, ref: Reference, env: Envelope, ds: float, margin_m: float) -> dict[str, Any]:
    """The cheap level: ``T_qss`` on the fastest of the minimum-curvature lines, and the centre line's QSS lap.

    Minimum curvature, re-centred three times (the second difference is the curvature only for small shifts), and
    lines blended towards the shortest path: the fastest under QSS (with the cornering drag) is ``T_qss``'s line.
    The fastest of the first four without the drag (the envelope the point-mass problem sees; QSS version 1's
    ``T_qss`` line) is kept too, as the point-mass problem's warm start.

    Args:
        track: the track (its edges: the lines' widths are measured to them).
        ref: the reference line.
        env: the car's envelope.
        ds: grid step, m.
        margin_m: edge margin, m.

    Returns:
        ``t_qss_s``, ``t_centre_qss_s``, ``line`` and ``v_line`` (``T_qss``'s line and speeds), ``grip``
        (``(alpha, line, speeds)`` of the fastest line without the cornering drag; ``alpha``: its offsets on
        ``ref``) and ``stats`` (``stats.qss`` of the entry).
    """
    t0 = time.perf_counter()
    v_centre = speed_profile(ref.kappa, ref.ds, env)
    best: tuple[float, float, Reference, np.ndarray] | None = None
    grip: tuple[float, np.ndarray, Reference, np.ndarray] | None = None
    warm_weights = length_weights(ref)  # the point-mass warm start's scan (QSS version 1's), kept as it was
    for weight in length_weights(ref, towards_shortest=True):
        alpha_w, line_w = min_curvature_line(ref, margin_m, ds, weight, track=track)
        v_w = speed_profile(line_w.kappa, line_w.ds, env)
        t_w = lap_time(v_w, line_w.ds)
        if best is None or t_w < best[0]:
            best = (t_w, weight, line_w, v_w)
        if weight in warm_weights:
            v_g = speed_profile(line_w.kappa, line_w.ds, env, cornering_drag=False)
            t_g = lap_time(v_g, line_w.ds)
            if grip is None or t_g < grip[0]:
                grip = (t_g, alpha_w, line_w, v_g)
    assert best is not None and grip is not None
    t_qss, length_weight, line, v_line = best
    stats: QssStats = {
        "wall_s": round(time.perf_counter() - t0, 3),
        "points": len(ref.s),
        "length_weight": length_weight,
        "qss_version": cache.QSS_VERSION,
        # QSS version 1's T_qss (no cornering drag, the first four lines): what this version changed.
        "t_qss_v1_s": grip[0],
    }
    return {
        "t_qss_s": t_qss, "t_centre_qss_s": lap_time(v_centre, ref.ds), "line": line, "v_line": v_line,
        "grip": grip[1:], "stats": stats,
    }  # fmt: skip


def _pm_check(t_pm: float, t_ref: float) -> Check:
    return {"value": t_pm / t_ref, "ok": t_pm < t_ref * (1.0 + PM_TOLERANCE)}


def _qss_check(t_qss: float, t_ref: float) -> Check:
    return {"value": t_qss / t_ref - 1.0, "ok": abs(t_qss / t_ref - 1.0) <= QSS_TOLERANCE}


def _recompute_qss(
    entry: LimitEntry,
    track: Track,
    vehicle: VehicleParams,
    ds: float,
    margin_m: float,
    envelope: Envelope | None,
) -> LimitEntry:
    """A cached entry with its QSS level computed again (``t_qss_s``, ``t_centre_qss_s``, ``stats.qss``, the
    checks; the line where it is the QSS's), everything else kept: the QSS's own version changed, not the solvers'
    (``T_pm``, ``T_ref`` and the standing-start loss, from the envelope without the cornering drag, stay)."""
    env = envelope if envelope is not None else Envelope.from_vehicle(vehicle)
    ref = reference_line(track, ds)
    level = qss_level(track, ref, env, ds, margin_m)
    old = {"t_qss_s": entry.get("t_qss_s"), "qss_version": entry.get("qss_version", "1")}
    out = entry.copy()
    out["t_qss_s"], out["t_centre_qss_s"] = level["t_qss_s"], level["t_centre_qss_s"]
    out["qss_version"] = cache.QSS_VERSION
    qss: QssStats = level["stats"].copy()
    qss["recomputed_from"] = old
    out["stats"] = {**entry["stats"], "qss": qss}
    checks = entry.get("checks", LimitChecks()).copy()
    t_ref, t_pm = out.get("t_ref_s"), out.get("t_pm_s")
    if t_ref is not None and "qss_within_3pct" in checks:
        checks["qss_within_3pct"] = _qss_check(level["t_qss_s"], t_ref)
    if t_ref is not None and t_pm is not None and "pm_below_ref" in checks:
        checks["pm_below_ref"] = _pm_check(t_pm, t_ref)  # its tolerance came with version 2
    out["checks"] = checks
    out["checks_ok"] = all_ok(checks)
    if entry.get("line", {}).get("source") == "qss":
        out["line"] = _line(ref, None, level["line"], level["v_line"])
    return out


def _line(ref: Reference, st: Any, qss_line: Reference, v_qss: np.ndarray) -> LimitLine:
    """The racing line and speed profile to drive: ``T_ref``'s solution where there is one, else the
    minimum-curvature line with its QSS speeds."""
    if st is not None:
        n = st.states["n"]
        xy = ref.xy + n[:, None] * ref.normal
        speed = np.hypot(st.states["vx"], st.states["vy"])
        sdot = (st.states["vx"] * np.cos(st.states["xi"]) - st.states["vy"] * np.sin(st.states["xi"])) / (
            1 - n * ref.kappa
        )
        dt = ref.length / len(ref.s) / sdot
        t = np.concatenate([[0.0], np.cumsum(0.5 * (dt[1:] + dt[:-1]))])
        return {
            "source": "t_ref",
            "s": ref.s.tolist(), "x": xy[:, 0].tolist(), "y": xy[:, 1].tolist(), "n": n.tolist(),
            "speed": speed.tolist(), "t": t.tolist(), "steer": st.states["delta"].tolist(),
            "yaw": (ref.heading + st.states["xi"]).tolist(), "f_drive": st.controls["f_drive"].tolist(),
            "f_brake": st.controls["f_brake"].tolist(),
            # The whole solution (states and commands on the reference grid): the replay's warm start.
            "solution": {k: np.asarray(v).tolist() for k, v in {**st.states, **st.controls}.items()},
        }  # fmt: skip
    return {
        "source": "qss",
        "s": qss_line.s.tolist(), "x": qss_line.xy[:, 0].tolist(), "y": qss_line.xy[:, 1].tolist(),
        "speed": v_qss.tolist(),
    }  # fmt: skip


def default_key(track: Track, vehicle: VehicleParams) -> str:
    """The cache key of ``vehicle``'s limit on ``track`` at the default grid step and margin: what an evaluation
    reads and what racekit ships."""
    return cache.cache_key(track, vehicle, default_ds(track, vehicle.wheelbase_m), default_margin(track))


def cached_limit(track: Track, vehicle: VehicleParams) -> LimitEntry | None:
    """The cached entry for ``vehicle`` on ``track`` at the default grid step and margin, or None."""
    return cache.load(default_key(track, vehicle))


# The backends without a closed-form limit whose envelope is identified by driving them (an estimated limit).
IDENTIFIED_BACKENDS = ("pybullet", "beamng")


def estimated_envelope(vehicle: VehicleParams, backend: str, params: Any = None) -> Envelope:
    """The g-g envelope of ``vehicle`` identified by driving it in ``backend`` (cached; see
    :mod:`racekit.laptime.identify`)."""
    table = identify_envelope(vehicle, backend, params)
    return Envelope.from_table(table, source=f"{backend}:{vehicle.name} (identified)")


def limit_for_evaluation(
    track: Track, vehicle: VehicleParams, backend: str = "simple2d", backend_params: Any = None
) -> LimitEntry | None:
    """The limit an evaluation reports: from the cache, else solved now (without the mesh check) and cached.

    On ``simple2d`` it is ``T_ref`` of the same model; on ``pybullet`` and ``beamng`` an estimated limit (``T_pm``
    inside an envelope identified in that backend's runs, :func:`estimated_envelope`); on other backends none.
    ``RACEKIT_LIMIT=cached`` only reads the cache, ``RACEKIT_LIMIT=off`` skips the limit. A solver failure never
    fails an evaluation: it reports no limit.
    """
    mode = os.environ.get("RACEKIT_LIMIT", "auto").lower()
    if mode == "off":
        return None
    if backend != "simple2d":
        if backend not in IDENTIFIED_BACKENDS or mode == "cached":
            return None
        try:
            return solve_limit(
                track, vehicle, check_mesh=False, envelope=estimated_envelope(vehicle, backend, backend_params)
            )
        except Exception as exc:  # as below: never fail an evaluation for its limit
            warnings.warn(f"estimated limit not computed for {vehicle.name} on {track.name}: {exc}", stacklevel=2)
            return None
    hit = cached_limit(track, vehicle)
    if hit is not None or mode == "cached":
        return hit
    try:
        return solve_limit(track, vehicle, check_mesh=False)
    except Exception as exc:  # an evaluation must not fail because the limit could not be computed
        warnings.warn(f"physical limit not computed for {vehicle.name} on {track.name}: {exc}", stacklevel=2)
        return None


def evaluation_reference(spec: ExperimentSpec, track: Track) -> LimitReference:
    """The limit as :mod:`racekit.run.limit_hook` asks for it: ``T_ref`` from rest (estimated on pybullet and
    beamng), and the plan that laps in it (:func:`evaluation_plan`)."""
    entry = limit_for_evaluation(track, spec.vehicle, spec.backend.type, spec.backend.params)
    if entry is None:
        return NO_LIMIT
    if entry.get("estimated"):
        standing, flying = entry["t_est_standing_s"], entry["t_est_s"]
    else:
        standing, flying = entry["t_ref_standing_s"], entry["t_ref_s"]
    plan = evaluation_plan(entry, track, flying, standing) if flying and standing else None
    return LimitReference(standing, flying, bool(entry.get("estimated")), plan)


# Steps of the launch's integration per grid step of the plan (the speed changes fastest there).
_LAUNCH_SUBSTEPS = 10


def evaluation_plan(entry: LimitEntry, track: Track, t_flying: float, t_standing: float) -> LimitPlan | None:
    """The entry's racing line as a lap from rest against distance along ``track``'s centre line, lapping in
    ``t_standing`` exactly.

    The line's points are projected onto the centre line (with a hint from point to point, so that a
    figure-of-eight's crossing keeps its order), as the env measures the car's distance. The line's flying lap is
    scaled to ``t_flying`` (``T_ref``'s own solution: by 1e-4, its time integrated on the grid; the QSS line of an
    estimated limit: to ``T_pm``'s time, whose solution is not kept). The start from rest is a launch at the
    envelope's full-throttle acceleration until it meets the flying plan's speed; what it loses against the flying
    lap is then scaled to ``t_standing - t_flying`` (the entry's standing-start loss, which adds the throttle's lag
    and was measured on the QSS line), so that the plan's time at the finish is the limit every ratio divides by.

    Args:
        entry: the limit entry (its ``line`` and ``envelope``).
        track: the track the entry was solved on.
        t_flying: the flying limit, s.
        t_standing: the limit from rest, s.

    Returns:
        The plan, or None where the line's projection does not run once round the centre line in order.
    """
    line = entry["line"]
    xy = np.stack([np.asarray(line["x"], dtype=np.float64), np.asarray(line["y"], dtype=np.float64)], axis=1)
    v = np.asarray(line["speed"], dtype=np.float64)
    closing = float(np.hypot(*(xy[0] - xy[-1])))
    if "t" in line:
        t = np.asarray(line["t"], dtype=np.float64)
    else:  # the QSS line: its time from its speeds, trapezoidal as T_ref's
        step = np.hypot(*np.diff(xy, axis=0).T)
        t = np.concatenate([[0.0], np.cumsum(2.0 * step / (v[1:] + v[:-1]))])
    t_end = float(t[-1] + 2.0 * closing / (v[-1] + v[0]))
    scale = t_flying / t_end
    length = float(track.length)
    s = np.empty(len(xy))
    index = track.project(xy[:1]).index
    for i in range(len(xy)):
        proj = track.project_xy(xy[i : i + 1, 0], xy[i : i + 1, 1], index)
        s[i], index = proj.s[0], proj.index
    s = np.unwrap(s, period=length)
    s -= s[0]  # the line's first point is the start line's
    # Inside a kink of a measured centre line a point of the line can project a little behind the one before; a
    # step back by more than the grid's is the projection on another branch of the track, not the line's order.
    back = float(np.max(-np.diff(s), initial=0.0))
    if back > length / len(s) or s[-1] >= length:
        return None
    s = np.maximum.accumulate(s)
    s = np.append(s, length)
    t_fly = np.append(t, t_end) * scale
    v_fly = np.append(v, v[0]) / scale
    launch = _launch(s, v_fly, entry["envelope"]["speeds_mps"], entry["envelope"]["ax_max"])
    v_plan = np.minimum(launch, v_fly)
    # Each step of the launch takes its flying time times the flying over the launch's mean speed: the ratio,
    # not the centre line's distance (the line is not on it).
    slower = (v_fly[1:] + v_fly[:-1]) / np.maximum(v_plan[1:] + v_plan[:-1], 1e-9) - 1.0
    loss = np.concatenate([[0.0], np.cumsum(np.diff(t_fly) * slower)])
    target = t_standing - t_flying
    loss = loss * (target / loss[-1]) if loss[-1] > 0.0 else np.full(len(s), target) * (s > 0.0)
    return LimitPlan(s=s, v=v_plan, t=t_fly + loss, v_flying=v_fly, source=line["source"])


def _launch(s: np.ndarray, v_cap: np.ndarray, speeds: list[float], ax_max: list[float]) -> np.ndarray:
    """(N,) speeds from rest at full throttle (the envelope's ``ax_max``) at the distances ``s``, integrated in
    ``v^2`` until they pass ``v_cap`` (then held there: the plan drives ``v_cap`` on)."""
    out = np.array(v_cap, dtype=np.float64)
    v2 = 0.0
    out[0] = 0.0
    for i in range(1, len(s)):
        h = (s[i] - s[i - 1]) / _LAUNCH_SUBSTEPS
        for _ in range(_LAUNCH_SUBSTEPS):
            # Midpoint rule: the acceleration falls with speed through the gears.
            mid = v2 + float(np.interp(math.sqrt(v2), speeds, ax_max)) * h
            v2 = max(v2 + 2.0 * float(np.interp(math.sqrt(max(mid, 0.0)), speeds, ax_max)) * h, 0.0)
        out[i] = math.sqrt(v2)
        if out[i] >= v_cap[i]:
            break
    return out


register_limit(evaluation_reference)


def training_start_plan(spec: ExperimentSpec, track: Track) -> StartPlan | None:
    """The racing line an evaluation's limit drove, as training starts (:mod:`racekit.envs.start_plan`): its points,
    headings and speeds (the ``T_ref`` solution's where it converged, else the QSS line's)."""
    entry = limit_for_evaluation(track, spec.vehicle, spec.backend.type, spec.backend.params)
    if entry is None:
        return None
    line = entry["line"]
    yaw = line.get("yaw")
    solution = line.get("solution")
    # The T_ref solution's own motion at each point: a settled start (random_start.settled) begins in it.
    motion = None
    if solution is not None and len(solution["r"]) == len(line["x"]):
        motion = {"vy": np.asarray(solution["vy"]), "yaw_rate": np.asarray(solution["r"]),
                  "steer": np.asarray(solution["delta"])}  # fmt: skip
    return StartPlan.from_line(
        track, np.asarray(line["x"]), np.asarray(line["y"]), np.asarray(line["speed"]),
        None if yaw is None else np.asarray(yaw), motion,
    )  # fmt: skip


register_plan(training_start_plan)
