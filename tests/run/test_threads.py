"""Thread settings: one torch thread, numba's threads by batch size, as configured, printed."""

from __future__ import annotations

import numba
import torch

from racekit.core.config import load_spec
from racekit.run.threads import available_cores, configure_threads


def test_a_run_takes_one_torch_thread_and_numba_threads_only_for_big_batches() -> None:
    cores = available_cores()
    before = torch.get_num_threads(), numba.get_num_threads()
    try:
        small = configure_threads(load_spec(["n_envs=8"]))
        assert (small.torch, small.numba) == (1, 1)
        assert (torch.get_num_threads(), numba.get_num_threads()) == (1, 1)
        big = configure_threads(load_spec(["n_envs=256"]))
        assert big.numba == min(cores, numba.config.NUMBA_NUM_THREADS) and numba.get_num_threads() == big.numba
        chosen = configure_threads(load_spec(["n_envs=256", "threads.numba=1", "threads.torch=64"]))
        assert chosen.numba == 1 and chosen.torch == min(64, cores) == torch.get_num_threads()
        assert "torch 1, numba 1" in small.line() and f"of {cores} cores" in small.line()
    finally:
        torch.set_num_threads(before[0])
        numba.set_num_threads(before[1])
