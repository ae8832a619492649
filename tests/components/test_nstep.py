"""``algo.n_step``: SAC's critic targets sum n rewards before bootstrapping (SB3's NStepReplayBuffer)."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.buffers import NStepReplayBuffer

from racekit.components.algos import ALGOS
from racekit.core.config import load_spec
from racekit.envs.vec_env import RaceVecEnv
from racekit.run.demo_buffer import NStepDemoReplayBuffer
from racekit.run.demo_hook import Demonstrations
from racekit.run.runner import make_model


def test_three_step_targets_sum_three_discounted_rewards() -> None:
    spec = load_spec(["experiment=racing", "n_envs=1", "seed=5", "algo.n_step=3", "algo.learning_starts=10000"])
    env = RaceVecEnv(spec, 1, seed=5)
    model = make_model(spec, ALGOS.get(spec.algo.type).factory(spec.algo.params), env, 400)
    model.learn(400)  # all of it before learning_starts: the buffer fills, no gradient step
    buffer = model.replay_buffer
    assert isinstance(buffer, NStepReplayBuffer) and buffer.n_steps == 3
    gamma = spec.algo.params.gamma
    inds = np.arange(0, 150)  # rows far from the buffer's write position: three steps of future always stored
    batch = buffer._get_samples(inds)
    discounts = batch.discounts.numpy().ravel()
    assert np.all(np.isclose(discounts[:, None], [gamma, gamma**2, gamma**3], rtol=1e-6).any(axis=1))
    assert np.mean(np.isclose(discounts, gamma**3)) > 0.5  # most rows are three steps from an episode's end
    rewards, ends = buffer.rewards[:, 0], np.logical_or(buffer.dones[:, 0], buffer.timeouts[:, 0])
    for row, i in enumerate(inds):
        total, k = 0.0, 0
        while k < 3:
            total += gamma**k * rewards[i + k]
            k += 1
            if ends[i + k - 1]:
                break
        assert batch.rewards[row, 0].item() == pytest.approx(total, rel=1e-5, abs=1e-6)
        assert discounts[row] == pytest.approx(gamma**k, rel=1e-6)
    env.close()


def test_demonstrations_mix_one_step_rows_into_n_step_batches() -> None:
    spec = load_spec(["experiment=racing", "demo=baseline", "algo.n_step=3", "algo.learning_starts=10000"])
    env = RaceVecEnv(spec, 1, seed=2)
    dim, act = env.observation_space.shape[0], env.action_space.shape[0]
    demos = Demonstrations(
        np.ones((4, dim), np.float32), np.zeros((4, act), np.float32), np.full(4, 7.0), np.ones((4, dim), np.float32),
        np.zeros(4, bool), (),
    )  # fmt: skip
    model = make_model(spec, ALGOS.get(spec.algo.type).factory(spec.algo.params), env, 400, demos=demos)
    model.learn(200)
    assert isinstance(model.replay_buffer, NStepDemoReplayBuffer) and model.replay_buffer.n_steps == 3
    batch = model.replay_buffer.sample(64)
    gamma = spec.algo.params.gamma
    demo_rows = batch.rewards[:, 0] == 7.0  # the demonstrations' reward, which no env step pays
    assert int(demo_rows.sum()) == round(64 * spec.demo.share)
    assert np.allclose(batch.discounts[demo_rows].numpy(), gamma)  # one step, bootstrapped once
    assert np.isclose(batch.discounts[~demo_rows].numpy(), gamma**3).mean() > 0.5
    env.close()
