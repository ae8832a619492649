"""The launcher class Hydra instantiates from ``hydra/launcher=racekit_ray`` (racekit/conf/hydra/launcher/)."""

from __future__ import annotations

from collections.abc import Sequence

from hydra.core.utils import JobReturn
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig


class RacekitRayLauncher(Launcher):
    """Submit every member of a sweep as one Ray task and wait for them all.

    Args:
        address: the cluster to join (``HEAD_IP:PORT``, ``auto`` for the one this node belongs to); None joins
            ``RAY_ADDRESS`` if set, else starts a Ray on this machine for the sweep.
        num_cpus: CPUs Ray reserves per member (members run side by side as the cluster's CPUs allow).
        num_gpus: GPUs per member.
        max_retries: how often Ray reruns a member whose worker process died (0: a dead member fails; a rerun would
            start in the same run directory).

    No other ``ray.init`` or task options: a ``runtime_env`` (environment variables, pip packages, code folders)
    named in a config would run code a shared config chose (docs/trust.md).
    """

    def __init__(self, address: str | None, num_cpus: float, num_gpus: float, max_retries: int) -> None:
        self.address = address
        self.num_cpus = num_cpus
        self.num_gpus = num_gpus
        self.max_retries = max_retries
        self.config: DictConfig | None = None
        self.hydra_context: HydraContext | None = None
        self.task_function: TaskFunction | None = None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        self.config = config
        self.hydra_context = hydra_context
        self.task_function = task_function

    def launch(self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> Sequence[JobReturn]:
        from ._core import launch  # imports Ray: only a sweep on this launcher pays for it

        return launch(self, job_overrides, initial_job_idx)
