"""The checks of racekit's own ``key=value`` arguments (``racekit bench``, ``racekit optimal``'s ``out=``, a run
directory): a number that is not one, a boolean that is neither, a place that cannot be written. Each is a
:class:`~racekit.core.errors.ConfigError` naming the argument (exit 2), raised before any work starts."""

from __future__ import annotations

import math
import os
from pathlib import Path

from racekit.core.errors import ConfigError


def positive(key: str, value: str, kind: type[int] | type[float]) -> float:
    """``value`` as a finite number of ``kind`` above 0.

    Args:
        key: the argument's name (for the message).
        value: its text.
        kind: ``int`` (a whole number) or ``float``.
    """
    try:
        number = kind(value)
    except ValueError:
        raise ConfigError(f"{key}={value}: {'not a whole number' if kind is int else 'not a number'}") from None
    if not math.isfinite(number) or number <= 0:
        raise ConfigError(f"{key}={value}: must be a finite number above 0")
    return number


def writable_folder(key: str, value: str) -> Path:
    """The folder ``value``, created if missing, that this user can write into.

    Raises:
        ConfigError: it cannot be made (under a regular file, in ``/proc``, a missing parent it cannot create) or
            written.
    """
    path = Path(value).expanduser()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{key}={value}: cannot create this folder ({exc.strerror or type(exc).__name__})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ConfigError(f"{key}={value}: this folder is not writable")
    return path


def writable_file(key: str, value: str) -> Path:
    """The file ``value``, whose folder exists and can be written (the file is written once the work is done).

    Raises:
        ConfigError: its folder is missing, not a folder, or not writable; or the path is a folder.
    """
    path = Path(value).expanduser()
    folder = path.parent
    if path.is_dir():
        raise ConfigError(f"{key}={value}: is a folder; give a file name")
    if not folder.is_dir():
        raise ConfigError(f"{key}={value}: the folder {folder} does not exist (create it first)")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ConfigError(f"{key}={value}: the folder {folder} is not writable")
    return path
