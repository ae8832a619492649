"""The compiled step (racekit.components.fused) against the generic one, component by component, on the shipped
specs: the same observations, rewards, terminations, reasons and lap times, bit for bit, through resets."""

from __future__ import annotations

import numpy as np
import pytest

from racekit.components import fused as fz
from racekit.core.config import load_spec
from racekit.envs import RaceCore
from racekit.envs.core import StepResult

SHORT = ["termination.timeout.base_s=4.0", "termination.timeout.per_lap_s=0.0"]  # timeouts within the run
THESIS_BASE = "experiment=thesis_formulation"  # the groups the specs below override (the default before racing)
SPECS = {
    # The thesis's observation, reward and terminations on a 4.3 km circuit; laps of 0.5 % end in success.
    "thesis": ["track=spielberg", "experiment=thesis", *SHORT, "curriculum.stages=[{fraction: 0.005, steps: 9}]"],
    # racekit train's default (experiment=racing_batched: the road ahead, the racing reward, starts on the limit's
    # plan at its speeds), short laps.
    "default": [*SHORT, "curriculum.stages=[{fraction: 0.03, steps: 9}]"],
    # The thesis formulation (thesis components plus `stalled`), raw SI observations, extra reward terms of every kind.
    "default_raw": [
        THESIS_BASE,
        *SHORT,
        "curriculum.stages=[{fraction: 0.03, steps: 9}]",
        "+observation.speed.normalize=false",
        "+observation.lidar.normalize=false",
        "+observation.electrics.normalize=false",
        "reward.steer.absolute=false",
        "+reward.offset={type: centre_offset, per_metre: 0.3, weight: 2.0}",
        "+reward.always_crash={type: crash, weight: 0.5, when: always}",
        "+reward.progress={type: progress, per_metre: 1.5}",
        "+reward.time={type: constant, value: -0.1, weight: 3.0}",
    ],
    # Walls: damage ends episodes; the progress reward.
    "walls": [THESIS_BASE, "termination=walls", "backend.barriers.enabled=true", "reward=progress", *SHORT],
    # The racing formulation: the road ahead (raw SI here), lap-finish and kinetic-energy terms, short laps.
    "racing": [
        THESIS_BASE,
        "observation=track_ahead",
        "reward=racing",
        "termination=racing",
        "action=direct",
        *SHORT,
        "observation.track_ahead.normalize=false",
        "curriculum.stages=[{fraction: 0.03, steps: 9}]",
        "+reward.smooth={type: steering_change, per_metre: 2.0}",
    ],
}


def _drive(core: RaceCore, rng: np.random.Generator) -> np.ndarray:
    """Mostly forward with noisy steering; the first two cars brake (they stall), the last turns hard."""
    n = core.n
    actions = np.stack([rng.uniform(0.2, 1.0, n), rng.normal(0.0, 0.15, n)], axis=1)
    actions[:2, 0] = -0.5
    actions[-1, 1] = 1.0
    return actions


def _same(a: StepResult, b: StepResult) -> None:
    for name in ("obs", "reward", "terminated", "truncated", "reason", "completion"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    np.testing.assert_array_equal(a.lap_time, b.lap_time)  # NaN where none, in the same places
    assert a.obs.dtype == b.obs.dtype == np.float32


def _compare(overrides: list[str], n: int, steps: int) -> set[str]:
    """Step a compiled and a generic core side by side; return the termination reasons seen."""
    spec = load_spec(overrides)
    fused, generic = RaceCore(spec, n=n, seed=7), RaceCore(spec, n=n, seed=7, compiled=False)
    assert fused.fused is not None and generic.fused is None
    np.testing.assert_array_equal(fused.reset(), generic.reset())
    rng = np.random.default_rng(7)
    reasons: set[str] = set()
    for _ in range(steps):
        actions = _drive(fused, rng)
        a, b = fused.step(actions), generic.step(actions)
        _same(a, b)
        reasons |= set(a.reason[a.reason != ""])
        done = np.flatnonzero(a.terminated | a.truncated)
        if done.size:
            np.testing.assert_array_equal(fused.reset(done), generic.reset(done))
    return reasons


def test_compiled_step_equals_generic_step_on_shipped_specs() -> None:
    reasons: set[str] = set()
    for overrides in SPECS.values():
        reasons |= _compare(overrides, n=8, steps=100)
    # Every termination kind and every built-in termination fired somewhere along the way.
    assert reasons >= {"off_road", "lap_done", "timeout", "stalled", "damage"}, reasons


@pytest.mark.slow
def test_compiled_step_across_the_cores_equals_generic_step() -> None:
    """From 67 cars (x 31 rays) the compiled step runs in parallel; it gives the same arrays."""
    assert _compare(SPECS["thesis"], n=80, steps=30)


def test_components_without_a_compiled_form_take_the_generic_path() -> None:
    # LiDAR noise comes from the env's numpy generator: the generic path, still reproducible from the seed.
    noisy = load_spec([THESIS_BASE, "observation.lidar.noise_std_m=0.2"])
    cores = [RaceCore(noisy, n=2, seed=3) for _ in range(2)]
    assert all(core.fused is None for core in cores)
    np.testing.assert_array_equal(cores[0].reset(), cores[1].reset())
    # A plugin's reward term (racekit-smooth) has no compiled form either.
    smooth = load_spec([THESIS_BASE, "reward=smooth_speed2"])
    assert RaceCore(smooth, n=1, seed=0).fused is None
    assert RaceCore(load_spec([THESIS_BASE]), n=1, seed=0).fused is not None
    assert RaceCore(load_spec([]), n=1, seed=0).fused is not None  # the default (the racing formulation)


def test_each_family_of_row_names_numbers_its_packed_tuple() -> None:
    """The CAR_*, ELECTRIC_*, LIDAR_* and TABLE_* names number the rows of the tuples the kernels receive: 0 ... n-1,
    and the plan packs exactly n entries, each the kind of value its name says."""
    core = RaceCore(load_spec(SPECS["default_raw"]), n=3, seed=0)
    core.reset()
    plan = core.fused
    assert plan is not None and core.snap is not None
    packed = {
        "CAR_": fz._pack_cars(core.snap),
        "ELECTRIC_": fz._pack_electrics(core.backend.state),
        "LIDAR_": plan._lidar,
        "AHEAD_": plan._ahead,
        "TABLE_": plan._tables,
    }
    for prefix, values in packed.items():
        rows = sorted(getattr(fz, name) for name in dir(fz) if name.startswith(prefix))
        assert rows == list(range(len(values))), prefix
    # The written-out packers agree with the row -> attribute tables.
    for values, source, fields in [
        (packed["CAR_"], core.snap, fz._CAR_FIELDS),
        (packed["ELECTRIC_"], core.backend.state, fz._ELECTRIC_FIELDS),
    ]:
        assert all(value is getattr(source, field) for value, field in zip(values, fields, strict=True)), fields
    assert all(array.shape == (3,) for array in packed["CAR_"] + packed["ELECTRIC_"])
    lidar = packed["LIDAR_"]
    assert lidar[fz.LIDAR_SEGMENTS] is plan.grid.segments and lidar[fz.LIDAR_COS].shape == (31,)
    tables = packed["TABLE_"]
    assert tables[fz.TABLE_OPS] is plan.ops and tables[fz.TABLE_PARAMS] is plan.params
    assert tables[fz.TABLE_BOUNDS] is plan.bounds and tables[fz.TABLE_COUNTS] is plan.counts
    d, n_rewards, k = tables[fz.TABLE_N_COLUMNS], tables[fz.TABLE_N_REWARDS], tables[fz.TABLE_N_TERMINATIONS]
    assert (d, n_rewards, k) == (plan.bounds.shape[1], len(core.rewards), len(core.terminations))
    assert plan.params.shape == (d + n_rewards + k, fz.MAX_ARGS + 1) and fz.PARAM_WEIGHT == fz.MAX_ARGS


def test_the_shipped_specs_compare_every_op_code() -> None:
    """Every op code is packed by a built-in in the specs the compiled step is compared on, so its branch is."""
    seen: dict[int, set[int]] = {fz.OPS_SOURCE: set(), fz.OPS_REWARD: set(), fz.OPS_TERMINATION: set()}
    for overrides in SPECS.values():
        plan = RaceCore(load_spec(overrides), n=1, seed=0).fused
        assert plan is not None
        for row, codes in seen.items():
            codes |= set(plan.ops[row][plan.ops[row] >= 0].tolist())
    assert seen[fz.OPS_SOURCE] == set(fz.Source)
    assert seen[fz.OPS_REWARD] == set(fz.RewardOp)
    assert seen[fz.OPS_TERMINATION] == set(fz.TerminationOp)


def test_an_op_with_too_many_args_is_refused() -> None:
    with pytest.raises(ValueError, match="at most 3 args"):
        fz._args((1.0, 2.0, 3.0, 4.0))
