"""Checks of ``racekit evaluate``'s own options (``gif=``, ``model=``): pure functions, one per kind of value.

The command line hands these over as text; a value that is not what the option takes is a
:class:`~racekit.core.errors.ConfigError` naming the option (exit 2), never a silent default: ``gif=maybe`` used
to mean "no GIF", and ``model=../../x`` loaded a file outside the run.
"""

from __future__ import annotations

from pathlib import Path

from racekit.core.errors import ConfigError
from racekit.run.rundir import RunDir

#: The spellings of a boolean option, as YAML 1.1 and most command lines take them (any letter case).
TRUE_WORDS = ("true", "yes", "on", "1")
FALSE_WORDS = ("false", "no", "off", "0")


def parse_bool(key: str, value: str) -> bool:
    """The boolean an option's text means.

    Args:
        key: the option's name, for the message (``gif``).
        value: its text as given (``true``, ``No``, ``1``...).

    Raises:
        ConfigError: the text is none of :data:`TRUE_WORDS` or :data:`FALSE_WORDS`.
    """
    word = value.strip().lower()
    if word in TRUE_WORDS:
        return True
    if word in FALSE_WORDS:
        return False
    raise ConfigError(f"{key}={value}: not a boolean; give {key}=true or {key}=false")


def model_path(run: RunDir, name: str) -> Path:
    """``models/<name>.zip`` of the run, for a model's name (``best``, ``final``, ``stage_2``...).

    A name is a file name inside the run's ``models/``, never a path: one with a separator, ``..`` or a drive would
    load (and unpickle) a file from elsewhere, so it is refused. Whether the model exists is left to the caller.

    Args:
        run: the run directory.
        name: the ``model=`` value.

    Raises:
        ConfigError: the name is empty or leaves ``models/``.
    """
    candidate = run.model(name)
    inside = candidate.resolve().parent == run.models.resolve()
    if not name or "/" in name or "\\" in name or name.startswith(".") or Path(name).drive or not inside:
        available = ", ".join(run.saved_models()) if run.models.is_dir() else ""
        raise ConfigError(
            f"model={name}: give the name of a model in {run.models} (without .zip), not a path"
            + (f"; there: {available}, or stages" if available else "")
        )
    return candidate
