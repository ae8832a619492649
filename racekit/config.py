"""Composing configs: Hydra for the groups and overrides, then :func:`racekit.spec.validate_config`.

The config groups ship inside the package (``racekit/conf``), so they work from an installed wheel; plugins add
their ``conf/`` folders to Hydra's search path.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from racekit.errors import ConfigError
from racekit.spec import ExperimentSpec, validate_config

CONFIG_MODULE = "racekit.conf"
PRIMARY = "train"


def searchpath_override(extra: Sequence[str] = ()) -> list[str]:
    """The ``hydra.searchpath=[...]`` override that adds the plugins' config folders (empty list if none)."""
    from racekit.plugins import search_path

    paths = [*search_path(), *extra]
    return [f"hydra.searchpath=[{','.join(paths)}]"] if paths else []


def to_container(cfg: DictConfig) -> dict[str, Any]:
    """Resolve interpolations; a missing value (``???``) or a broken interpolation names its key."""
    try:
        container = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
    except OmegaConfBaseException as exc:
        key = getattr(exc, "full_key", None) or "?"
        message = str(getattr(exc, "msg", exc)).splitlines()[0]
        raise ConfigError(f"{key}: {message} (set it with {key}=VALUE)") from None
    assert isinstance(container, dict)
    container.pop("hydra", None)
    return container  # type: ignore[return-value]


def compose(overrides: Sequence[str] = ()) -> DictConfig:
    """Compose ``train.yaml`` with ``overrides`` exactly as ``racekit train`` would (no run directory)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException

    GlobalHydra.instance().clear()
    try:
        with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
            return hydra_compose(config_name=PRIMARY, overrides=[*searchpath_override(), *overrides])
    except (HydraException, OmegaConfBaseException) as exc:
        raise ConfigError(f"cannot compose the config: {exc}") from None
    finally:
        GlobalHydra.instance().clear()


def load_spec(overrides: Sequence[str] = ()) -> ExperimentSpec:
    """Compose and validate: the :class:`ExperimentSpec` of ``racekit train <overrides>``."""
    return validate_config(to_container(compose(overrides)))
