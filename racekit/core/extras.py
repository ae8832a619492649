"""Optional dependencies that explain themselves: a missing one names the ``pip install 'racekit[EXTRA]'`` to run.

Each import site of an optional package calls :func:`require` (or :func:`check` where importing would be slow),
so a user without the extra gets exit code 2 and one line saying what to install, instead of a
``ModuleNotFoundError`` traceback or Hydra's "Could not find 'hydra/launcher/joblib'".
"""

from __future__ import annotations

import importlib
import importlib.util
import shutil
from types import ModuleType

from racekit.core.errors import ConfigError

#: Hydra launcher option -> (the modules it needs, racekit's extra that installs them)
LAUNCHERS: dict[str, tuple[tuple[str, ...], str]] = {
    "joblib": (("hydra_plugins.hydra_joblib_launcher", "joblib"), "launchers"),
    "submitit_local": (("hydra_plugins.hydra_submitit_launcher", "submitit"), "launchers"),
    "submitit_slurm": (("hydra_plugins.hydra_submitit_launcher", "submitit"), "launchers"),
    # racekit's own Ray launcher (hydra_plugins/racekit_ray_launcher, shipped with racekit): it needs Ray only.
    "racekit_ray": (("hydra_plugins.racekit_ray_launcher", "ray"), "ray"),
    "ray": (("hydra_plugins.hydra_ray_launcher", "ray"), "hydra-ray"),
    "ray_aws": (("hydra_plugins.hydra_ray_launcher", "ray"), "hydra-ray"),
}


class MissingExtraError(ConfigError):
    """An optional dependency is not installed; the message names the extra that installs it."""


def install_hint(extra: str) -> str:
    """The command that installs ``extra`` (and, for a clone, its editable form)."""
    return f"pip install 'racekit[{extra}]' (in a clone of racekit: pip install -e '.[{extra}]')"


def _package(module: str) -> str:
    """The name a user knows a module by: its top package, or a Hydra plugin's distribution name."""
    parts = module.split(".")
    if parts[0] == "hydra_plugins" and len(parts) > 1:
        return parts[1].replace("_", "-")
    return parts[0]


def _missing(module: str, extra: str, what: str) -> MissingExtraError:
    return MissingExtraError(f"{what} needs '{_package(module)}', which is not installed: {install_hint(extra)}")


def require(module: str, extra: str, what: str) -> ModuleType:
    """Import ``module``; if it (or a package it imports) is not installed, raise :class:`MissingExtraError`.

    Args:
        module: the module to import (``optuna``).
        extra: racekit's extra that installs it (``tune``).
        what: what needs it, as the user asked for it (``racekit tune``, ``backend=pybullet``).
    """
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        # The missing one may be the module itself or a dependency of it (the ray launcher without ray): either way
        # the extra is what installs it.
        raise _missing(exc.name or module, extra, what) from None


def installed(module: str) -> bool:
    """Whether ``module`` can be found, without importing it (``ray`` takes seconds to import)."""
    try:
        return importlib.util.find_spec(module) is not None
    except ImportError:  # a parent package is missing (hydra_plugins itself), or an import hook refused it
        return False


def check(modules: tuple[str, ...], extra: str, what: str) -> None:
    """Raise :class:`MissingExtraError` naming the first of ``modules`` that is not installed."""
    for module in modules:
        if not installed(module):
            raise _missing(module, extra, what)


#: Hydra launcher option -> the commands it runs on this machine (submitit's SLURM executor calls them)
LAUNCHER_COMMANDS: dict[str, tuple[str, ...]] = {"submitit_slurm": ("sbatch", "srun")}


def check_launcher(option: str) -> None:
    """``hydra/launcher=OPTION``: the launcher's plugin and library must be installed (a known launcher only), and
    the commands it runs must be on ``PATH`` (submitit's SLURM executor otherwise ends in a traceback)."""
    if option in LAUNCHERS:
        modules, extra = LAUNCHERS[option]
        check(modules, extra, f"hydra/launcher={option}")
    missing = [c for c in LAUNCHER_COMMANDS.get(option, ()) if shutil.which(c) is None]
    if missing:
        raise ConfigError(
            f"hydra/launcher={option}: {' and '.join(missing)} not found on PATH: run the sweep on a SLURM login "
            "node (or a machine with SLURM's client commands and a reachable controller)"
        )
