"""How many threads a run takes, chosen once at its start and printed.

Two cores are easily oversubscribed: a sweep's members run side by side, and a thread that waits for a core held
by a neighbour stalls its whole team at every parallel region (torch at 2 threads beside one busy process: 7 SAC
steps/s against 39 at 1; numba's parallel kernels on 256 cars: 5k car-steps/s against 45k at 1 thread). A run
therefore takes one torch thread, and numba's threads only where a batch is big enough to pay for them
(:class:`~racekit.core.spec.ThreadSettings`).
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass

import numba
import torch

from racekit.core.spec import ExperimentSpec

# From this many cars a step's kernels run in parallel (below, thread start-up costs more than it saves).
PARALLEL_FROM_CARS = 64


@dataclass(frozen=True)
class ThreadReport:
    """The threads a run took.

    Args:
        torch: torch's intra-op threads.
        numba: numba's threads for the parallel kernels.
        cores: cores this process may run on.
    """

    torch: int
    numba: int
    cores: int

    def line(self) -> str:
        return (
            f"racekit: threads: torch {self.torch}, numba {self.numba}, of {self.cores} cores "
            "(threads.torch, threads.numba)"
        )


def available_cores() -> int:
    """Cores this process may run on (its affinity mask, which a cluster's scheduler narrows)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def numba_threads(spec: ExperimentSpec, cores: int) -> int:
    """numba's threads for ``spec``: as configured, else every core for big batches and 1 otherwise."""
    if spec.threads.numba is not None:
        return spec.threads.numba
    return cores if spec.n_envs >= PARALLEL_FROM_CARS else 1


def configure_threads(spec: ExperimentSpec) -> ThreadReport:
    """Set torch's and numba's thread counts for ``spec`` (capped by the cores available) and say what was set."""
    cores = available_cores()
    n_torch = min(spec.threads.torch, cores)
    torch.set_num_threads(n_torch)
    n_numba = min(numba_threads(spec, cores), numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
    numba.set_num_threads(n_numba)
    if n_torch == 1 and "jax" not in sys.modules:
        # sbx's JAX runs XLA's CPU kernels on every core unless told before it is first imported.
        os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
    return ThreadReport(torch=n_torch, numba=n_numba, cores=cores)
