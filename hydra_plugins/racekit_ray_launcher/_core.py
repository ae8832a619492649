"""Submitting a sweep's members as Ray tasks (imported only when a sweep runs on ``hydra/launcher=racekit_ray``)."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import ray
from hydra.core.hydra_config import HydraConfig
from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, configure_log, filter_overrides, run_job, setup_globals
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, open_dict

from .ray_launcher import RacekitRayLauncher

log = logging.getLogger(__name__)


def _run_job(
    hydra_context: HydraContext, sweep_config: DictConfig, task_function: TaskFunction, singleton_state: Any
) -> JobReturn:
    """One member, in a Ray worker process: Hydra's state as the driver had it, then Hydra's own ``run_job``."""
    setup_globals()
    Singleton.set_state(singleton_state)
    with open_dict(sweep_config):
        # The job's id is the Ray task's (as SLURM's job id is under submitit): the member's .hydra/hydra.yaml
        # says where it ran.
        context = ray.get_runtime_context()
        sweep_config.hydra.job.id = f"ray:{context.get_task_id()}@{context.get_node_id()}"
    HydraConfig.instance().set_config(sweep_config)
    return run_job(
        hydra_context=hydra_context,
        task_function=task_function,
        config=sweep_config,
        job_dir_key="hydra.sweep.dir",
        job_subdir_key="hydra.sweep.subdir",
    )


def launch(
    launcher: RacekitRayLauncher, job_overrides: Sequence[Sequence[str]], initial_job_idx: int
) -> Sequence[JobReturn]:
    setup_globals()
    assert launcher.config is not None and launcher.hydra_context is not None and launcher.task_function is not None
    configure_log(launcher.config.hydra.hydra_logging, launcher.config.hydra.verbose)
    sweep_dir = Path(str(launcher.config.hydra.sweep.dir))
    sweep_dir.mkdir(parents=True, exist_ok=True)
    if not ray.is_initialized():
        ray.init(address=launcher.address)
    log.info(f"racekit_ray: launching {len(job_overrides)} jobs on Ray {ray.get_runtime_context().gcs_address}")
    remote = ray.remote(num_cpus=launcher.num_cpus, num_gpus=launcher.num_gpus, max_retries=launcher.max_retries)(
        _run_job
    )
    refs = []
    for number, overrides in enumerate(job_overrides, start=initial_job_idx):
        log.info(f"\t#{number} : {' '.join(filter_overrides(overrides))}")
        sweep_config = launcher.hydra_context.config_loader.load_sweep_config(launcher.config, list(overrides))
        with open_dict(sweep_config):
            sweep_config.hydra.job.num = number
        refs.append(remote.remote(launcher.hydra_context, sweep_config, launcher.task_function, Singleton.get_state()))
    return [ray.get(ref) for ref in refs]
