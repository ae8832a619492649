"""The replay driver: the optimal solution's own commands as feedforward, plus LQR feedback on the same model.

:class:`LqrTracker` drives a :class:`ReplayPlan` (a drivable optimum of :mod:`racekit.laptime.singletrack`, usually
solved with a little less friction than the car has, so the feedback has grip to work with) through the env. At each
action step it projects the car onto the plan's reference line (arc position ``s``, lateral offset ``n``, heading
against the line ``xi``), reads the other states the plan has (body velocities, yaw rate, the actuators' positions:
a tracking controller is given its localisation) and commands

    u = u_plan(s) + K(s) (x - x_plan(s)),

where ``u = (steering command, throttle command, brake command)``, one pedal axis to the env (throttle minus brake),
and ``K`` is the periodic time-varying LQR gain of the model linearised along the plan in arc length (exact
discretisation of each grid step, the Riccati recursion run round the lap until it repeats). Indexing by arc length,
not time, means a car that falls behind does not chase the clock: it drives the plan's speed where it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from scipy.linalg import expm, solve

from racekit.core.errors import ConfigError
from racekit.envs.race_env import RaceEnv
from racekit.laptime.drivers.stanley import LineFollower
from racekit.laptime.gearbox import gear_force
from racekit.laptime.singletrack import CONTROLS, STATES, node_model
from racekit.tracks.angles import wrap_angle

# The action types whose box the tracker's command is in: direct's, and the residual's (it adds a correction).
STEERING_ANGLE_ACTIONS = ("throttle_steer", "throttle_steer_residual")
_N_X, _N_U = len(STATES), 3  # feedback acts on the three commands; the load-transfer acceleration is held


@dataclass
class ReplayPlan:
    """A drivable optimal lap on a reference line, everything on the reference grid (N points).

    Args:
        xy: (N, 2) reference line points, m.
        heading: (N,) its tangent heading, rad.
        kappa: (N,) its curvature, 1/m.
        length: its length, m.
        states: ``STATES`` -> (N,) the plan's states.
        controls: ``CONTROLS`` -> (N,) its commands, plus ``gear`` and ``f_full`` (the full-throttle force there).
    """

    xy: np.ndarray
    heading: np.ndarray
    kappa: np.ndarray
    length: float
    states: dict[str, np.ndarray]
    controls: dict[str, np.ndarray]

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ReplayPlan:
        """From the JSON form :meth:`to_dict` writes (a limit entry's ``replay_plan``)."""
        return cls(
            xy=np.stack([np.asarray(d["ref_x"]), np.asarray(d["ref_y"])], axis=1),
            heading=np.asarray(d["ref_heading"]), kappa=np.asarray(d["ref_kappa"]), length=float(d["ref_length"]),
            states={k: np.asarray(d[k]) for k in STATES},
            controls={k: np.asarray(d[k]) for k in (*CONTROLS, "gear", "f_full")},
        )  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        """Plain lists, for the cache's JSON."""
        out: dict[str, Any] = {
            "ref_x": self.xy[:, 0].tolist(), "ref_y": self.xy[:, 1].tolist(), "ref_heading": self.heading.tolist(),
            "ref_kappa": self.kappa.tolist(), "ref_length": self.length,
        }  # fmt: skip
        out.update({k: np.asarray(v).tolist() for k, v in {**self.states, **self.controls}.items()})
        return out


def periodic_lqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, laps: int = 6) -> np.ndarray:
    """Gains ``K_k`` (N, m, n) of the periodic discrete LQR ``x_{k+1} = A_k x_k + B_k u_k``, ``u_k = K_k x_k``,
    minimising the sum of ``x'Qx + u'Ru``: the Riccati recursion run backwards round the loop ``laps`` times (it
    forgets its start within a lap or two).

    Args:
        a: (N, n, n) state matrices.
        b: (N, n, m) input matrices.
        q: (n, n) state weight.
        r: (m, m) input weight.
        laps: rounds of the recursion.
    """
    n_pts = a.shape[0]
    p = q.copy()
    gains = np.zeros((n_pts, b.shape[2], a.shape[1]))
    for _ in range(laps):
        for k in range(n_pts - 1, -1, -1):
            bp = b[k].T @ p
            gains[k] = -solve(r + bp @ b[k], bp @ a[k], assume_a="pos")
            p = q + a[k].T @ p @ (a[k] + b[k] @ gains[k])
            p = 0.5 * (p + p.T)
    return gains


class LqrTracker:
    """Feedforward of a plan's commands plus periodic LQR feedback, as an env policy (``obs -> action``).

    Args:
        env: the env to drive (its car 0), with ``action=direct`` (throttle/brake axis and steering angle).
        plan: the plan to drive.
        lateral_tolerance_m: the lateral error the LQR weighs as much as the others' tolerances, m (default: 2 % of
            the road's median width).
        heading_tolerance: likewise the heading error against the plan, rad.
        speed_tolerance: likewise the forward speed error, share of the plan's median speed.
        steer_tolerance: likewise the steering command's correction, share of full lock.
        pedal_tolerance: likewise the pedal commands' correction.
    """

    def __init__(
        self,
        env: RaceEnv,
        plan: ReplayPlan,
        lateral_tolerance_m: float | None = None,
        heading_tolerance: float = 0.05,
        speed_tolerance: float = 0.01,
        steer_tolerance: float = 0.1,
        pedal_tolerance: float = 0.1,
    ) -> None:
        if env.core.spec.action.type not in STEERING_ANGLE_ACTIONS:
            raise ConfigError(
                f"the LQR replay commands a steering angle: action=direct, not action={env.core.spec.action.type}"
            )
        self.env = env
        self.plan = plan
        self.vehicle = env.core.world.vehicle
        self.dt = 1.0 / env.core.spec.env.action_hz
        n_pts = len(plan.heading)
        self.n_pts = n_pts
        self.h = plan.length / n_pts
        self.s_nodes = np.arange(n_pts) * self.h
        self.x_plan = np.stack([plan.states[k] for k in STATES], axis=1)  # (N, 8)
        self.u_plan = np.stack([plan.controls[k] for k in CONTROLS[:_N_U]], axis=1)  # (N, 3)
        track = env.core.track
        width = float(np.median(np.asarray(track.w_left) + np.asarray(track.w_right)))
        lat = lateral_tolerance_m if lateral_tolerance_m is not None else 0.02 * width
        v_med = float(np.median(plan.states["vx"]))
        q = np.zeros(_N_X)
        q[:3] = 1.0 / np.array([lat, heading_tolerance, speed_tolerance * v_med]) ** 2
        q[3:] = 1e-6  # the internal states are weighed only through what they do to the others
        r = 1.0 / np.array([steer_tolerance * self.vehicle.max_steer_rad, pedal_tolerance, pedal_tolerance]) ** 2
        a, b = self._linearise()
        self.gains = periodic_lqr(a, b, np.diag(q), np.diag(r))
        seg = np.roll(plan.xy, -1, axis=0) - plan.xy
        self.seg = seg
        self.seg_len2 = np.maximum(np.sum(seg**2, axis=1), 1e-12)
        self._index: int | None = None
        self.error_n = 0.0  # the last step's lateral error against the plan, m

    def _linearise(self) -> tuple[np.ndarray, np.ndarray]:
        """(A_k, B_k): the model's arc-length dynamics linearised at each plan point, discretised exactly over a grid
        step (the actuator lags are faster than a step of a saloon at speed: an Euler step would be unstable)."""
        node = node_model(self.vehicle)
        x = ca.SX.sym("x", _N_X)
        u = ca.SX.sym("u", _N_U)
        p = ca.SX.sym("p", 4)  # kappa, ax, f_full at the plan's speed, its slope in speed
        v0 = ca.SX.sym("v0")
        f_full = p[2] + p[3] * (x[2] - v0)
        dxds = node(x, ca.vertcat(u, p[1]), p[0], f_full)[0]
        jac = ca.Function("linearised", [x, u, p, v0], [ca.jacobian(dxds, x), ca.jacobian(dxds, u)])
        veh = self.vehicle
        a_out = np.zeros((self.n_pts, _N_X, _N_X))
        b_out = np.zeros((self.n_pts, _N_X, _N_U))
        block = np.zeros((_N_X + _N_U, _N_X + _N_U))
        for k in range(self.n_pts):
            vx = float(self.x_plan[k, 2])
            gear = int(self.plan.controls["gear"][k])
            f0 = float(gear_force(veh, gear, vx))
            # One-sided, from below: at a governor or the redline the force drops to zero just above the plan's speed.
            slope = float((f0 - gear_force(veh, gear, vx * 0.98)) / (0.02 * vx))
            params = [self.plan.kappa[k], self.plan.controls["ax"][k], f0, slope]
            ja, jb = jac(self.x_plan[k], self.u_plan[k], params, vx)
            block[:_N_X, :_N_X] = np.asarray(ja)
            block[:_N_X, _N_X:] = np.asarray(jb)
            e = expm(block * self.h)
            a_out[k], b_out[k] = e[:_N_X, :_N_X], e[:_N_X, _N_X:]
        return a_out, b_out

    def reset(self) -> None:
        """Forget the position (a new episode)."""
        self._index = None

    def _project(self, px: float, py: float) -> tuple[float, float, int]:
        """(s, n, segment) of the point on the reference line: the nearest chord, corrected for the arc's sagitta
        (``kappa t (1 - t) ds^2 / 2``; 1 cm on a saloon's 2.5 m grid in a 60 m bend)."""
        xy = self.plan.xy
        if self._index is None:
            k0 = int(np.argmin(np.sum((xy - [px, py]) ** 2, axis=1)))
            window = (k0 + np.arange(-3, 4)) % self.n_pts
        else:
            window = (self._index + np.arange(-3, 12)) % self.n_pts
        d = np.array([px, py]) - xy[window]
        t = np.clip(np.sum(d * self.seg[window], axis=1) / self.seg_len2[window], 0.0, 1.0)
        foot = xy[window] + t[:, None] * self.seg[window]
        j = int(np.argmin(np.sum((foot - [px, py]) ** 2, axis=1)))
        k, tk = int(window[j]), float(t[j])
        self._index = k
        seg = self.seg[k]
        length = math.sqrt(self.seg_len2[k])
        n = (seg[0] * d[j, 1] - seg[1] * d[j, 0]) / length
        kap = (1 - tk) * self.plan.kappa[k] + tk * self.plan.kappa[(k + 1) % self.n_pts]
        n += kap * tk * (1 - tk) * length * length / 2.0
        return (k + tk) * self.h, n, k

    def locate(self, px: float, py: float, yaw: float) -> tuple[float, float, float]:
        """(s, n, xi): a pose's arc position on the plan's reference line, its lateral offset and its heading
        against the line, rad."""
        s, n, _ = self._project(px, py)
        return s, n, wrap_angle(yaw - self._at(s)[3])

    def _at(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """(x_plan, u_plan, K, heading of the line) at arc position ``s``, linear between grid points."""
        pos = (s / self.h) % self.n_pts
        k = int(pos)
        w = pos - k
        k1 = (k + 1) % self.n_pts
        x = (1 - w) * self.x_plan[k] + w * self.x_plan[k1]
        u = (1 - w) * self.u_plan[k] + w * self.u_plan[k1]
        gain = (1 - w) * self.gains[k] + w * self.gains[k1]
        hd = self.plan.heading[k] + w * wrap_angle(self.plan.heading[k1] - self.plan.heading[k])
        return x, u, gain, hd

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """The action for the car's current state (``obs`` is not used: the controller localises itself)."""
        st = self.env.core.backend.state
        x, y, yaw = float(st.x[0]), float(st.y[0]), float(st.yaw[0])
        s, n, _ = self._project(x, y)
        x_ref, _, gain, hd = self._at(s)
        state = np.array([
            n, wrap_angle(yaw - hd), float(st.vx[0]), float(st.vy[0]), float(st.yaw_rate[0]), float(st.steer[0]),
            float(st.throttle[0]), float(st.brake[0]),
        ])  # fmt: skip
        err = state - x_ref
        self.error_n = float(err[0])
        err[1] = wrap_angle(err[1])
        # The command holds for an action period: take the plan's commands at its middle.
        u_ff = self._at(s + max(state[2], 0.0) * 0.5 * self.dt)[1]
        cmd = u_ff + gain @ err
        # The plan's throttle is a share of the force in its gear; the box may hold another (it shifts on rpm with
        # hysteresis): ask for the same force.
        gear = int(st.gear[0])
        k = int((s / self.h) % self.n_pts)
        plan_gear = int(self.plan.controls["gear"][k])
        if gear != plan_gear and cmd[1] > 0:
            mine = float(gear_force(self.vehicle, gear, state[2]))
            theirs = float(gear_force(self.vehicle, plan_gear, state[2]))
            if mine > 1e-9:
                cmd[1] *= theirs / mine
        pedal = min(max(cmd[1], 0.0), 1.0) - min(max(cmd[2], 0.0), 1.0)
        steer = min(max(cmd[0] / self.vehicle.max_steer_rad, -1.0), 1.0)
        return np.array([pedal, steer], dtype=np.float32)


class LaunchThenTrack:
    """A lap from rest: the Stanley-type :class:`~racekit.laptime.drivers.stanley.LineFollower` launches the car on the
    plan's line until it has reached ``handover`` of the plan's speed where it is (or ``handover_speed``), within
    5 % of the road's width of the plan's line and 0.3 rad/s of its yaw rate, then :class:`LqrTracker` drives, its
    throttle held to the follower's grip cap until the car has caught up with the plan's speed; with ``then``, a
    second tracker (the flying plan's) takes over half way round.

    The LQR is linearised along the plan at the plan's speeds; from rest the car is far from that (at a few m/s the
    car turns as its wheels point and the plan's steering, which includes the slip of a car at the limit, is too
    much), and a standing start is not what a flying plan describes. The follower caps its pedals to the tyres'
    grip.

    Args:
        follower: the launch controller (same env).
        tracker: the tracking controller.
        handover: share of the plan's speed at which the tracker takes over.
        handover_speed: the speed at which it takes over instead, m/s (a standing plan's start: before it, the
            plan holds the launch's speeds, which the follower drives, and the LQR spins a car below ~3 m/s).
        then: the tracker for the second half of the lap (a standing plan's tracker hands over to the flying one's
            before the lap's end, where the standing plan stops and the flying one goes on round).
    """

    def __init__(
        self,
        follower: LineFollower,
        tracker: LqrTracker,
        handover: float = 0.97,
        handover_speed: float | None = None,
        then: LqrTracker | None = None,
    ) -> None:
        self.follower = follower
        self.tracker = tracker
        self.handover = handover
        self.handover_speed = handover_speed
        self.then = then
        track = tracker.env.core.track
        self.settle_m = 0.05 * float(np.median(np.asarray(track.w_left) + np.asarray(track.w_right)))
        self.phase = 0  # 0: launch, 1: tracker, 2: then
        self.launching = True  # the car has not yet caught up with the plan's speed

    @property
    def tracking(self) -> bool:
        """Whether a tracker (not the launch controller) drives."""
        return self.phase > 0

    def reset(self) -> None:
        """A new episode: launch again."""
        self.follower.reset()
        self.tracker.reset()
        if self.then is not None:
            self.then.reset()
        self.phase = 0
        self.launching = True

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """The follower's action until the handover, then the tracker's (then ``then``'s)."""
        if int(self.tracker.env.core.steps[0]) == 0:  # a new episode (the evaluation loop resets only the env)
            self.reset()
        st = self.tracker.env.core.backend.state
        if self.phase < 2:
            s, n, _ = self.tracker._project(float(st.x[0]), float(st.y[0]))
            if self.phase == 0:
                x_ref = self.tracker._at(s)[0]
                target = self.handover_speed
                if target is None:
                    target = self.handover * float(x_ref[2])
                # And only with the car settled on the plan: at a few m/s a small car's follower still weaves,
                # and the LQR, handed a yaw rate it does not expect, spun the MIT racecar.
                settled = abs(n - x_ref[0]) <= self.settle_m and abs(float(st.yaw_rate[0]) - x_ref[4]) <= 0.3
                self.phase = int(float(st.vx[0]) >= target and settled)
            # Half way round, and not just behind the start line (which projects onto the lap's end).
            if self.phase == 1 and self.then is not None and 0.5 <= s / self.tracker.plan.length < 0.9:
                self.phase = 2
        driver = (self.follower, self.tracker, self.then)[self.phase]
        assert driver is not None
        action = driver(obs)
        if self.phase == 1 and self.launching:
            # Until the car has caught up with the plan's launch (at the traction limit), the LQR's speed feedback
            # asks for more throttle than the driven tyres take, and a saturated axle has no side force left:
            # the follower's grip cap holds the throttle (the MIT racecar spun at 4 m/s without it).
            vx = float(st.vx[0])
            self.launching = vx < self.handover * float(self.tracker._at(s)[0][2])
            throttle_cap = self.follower.pedal_caps(vx, vx * float(st.yaw_rate[0]))[0]
            action[0] = min(float(action[0]), throttle_cap)
        return action
