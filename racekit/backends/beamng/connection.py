"""The connection to BeamNG.tech: importing beamngpy, connecting or launching, time-outs on every socket, and the
errors a user can fix, each turned into a :class:`BeamNGError` (exit 2) that says what to install or set.

Time-outs: beamngpy 1.36 puts ``socket_timeout`` on the simulator's socket only; a vehicle's socket (sensor polls,
controls) is opened without one, so :func:`bound_vehicle` sets it there too. Launching is bounded by beamngpy's
own retry loop (60 connection attempts 2 s apart, ending early when the process dies); loading the level and the
scenario by ``launch_timeout_s``; every later call (a step, a poll, a teleport) by ``timeout_s``.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import os
import socket
from collections.abc import Callable, Iterator
from types import ModuleType
from typing import Any, TypeVar

from racekit.backends.beamng.params import BeamNGParams
from racekit.core.errors import RacekitError

# The beamngpy release this backend is written and tested against (``racekit[beamng]`` pins it).
BEAMNGPY_VERSION = "1.36"
INSTALL_HINT = "pip install 'racekit[beamng]'"

T = TypeVar("T")


class BeamNGError(RacekitError):
    """BeamNG.tech cannot be used as configured: beamngpy missing, the simulator not reachable, a version mismatch,
    a model or level the install lacks, a call that timed out. The CLI exits with code 2."""


class _InfoToRoot(logging.Handler):
    """Hands beamngpy's records from INFO up to the root logger's handlers (Hydra's console and its job log)."""

    def __init__(self) -> None:
        super().__init__(level=logging.INFO)

    def emit(self, record: logging.LogRecord) -> None:
        for handler in logging.getLogger().handlers:
            if record.levelno >= handler.level:
                handler.handle(record)


def quiet_beamngpy_logging() -> None:
    """Keep beamngpy's DEBUG records out of racekit's console and log file, and its INFO and above in them.

    beamngpy sets its module and object loggers to DEBUG and leaves the filtering to the root's handlers, which
    have no level under Hydra: every socket message of a run would reach the console. Its records stop at the
    ``beamngpy`` logger instead, whose one handler passes INFO and above on to the root's.
    """
    top = logging.getLogger("beamngpy")
    if not any(isinstance(h, _InfoToRoot) for h in top.handlers):
        top.addHandler(_InfoToRoot())
    top.propagate = False


def import_beamngpy() -> ModuleType:
    """beamngpy, or a :class:`BeamNGError` saying how to install it."""
    try:
        module = importlib.import_module("beamngpy")
        importlib.import_module("beamngpy.sensors")  # the scenario's sensors, as an attribute of the module
        quiet_beamngpy_logging()
        return module
    except ImportError as exc:
        raise BeamNGError(
            f"backend=beamng needs beamngpy {BEAMNGPY_VERSION}, which is not installed ({exc}): {INSTALL_HINT}"
        ) from None


def launch_home(params: BeamNGParams) -> str | None:
    """The install to launch when nothing listens: ``backend.home``, else ``BNG_HOME``, else None (connect only)."""
    if not params.launch:
        return None
    return params.home or os.environ.get("BNG_HOME") or None


def _where(params: BeamNGParams) -> str:
    return f"{params.host}:{params.port}"


def _unreachable(params: BeamNGParams, detail: str) -> BeamNGError:
    return BeamNGError(
        f"BeamNG.tech is not reachable at {_where(params)} ({detail}): start BeamNG.tech with the API enabled "
        f"('BeamNG.tech.exe -tcom -tport {params.port}', or 'BinLinux/BeamNG.tech.x64 -tcom -tport {params.port}' "
        "on Linux) and set backend.host / backend.port to it, or set backend.home (or BNG_HOME) to a BeamNG.tech "
        "install for racekit to launch; see docs/beamng.md"
    )


def explain(exc: BaseException, params: BeamNGParams, doing: str) -> BeamNGError:
    """The :class:`BeamNGError` for an exception beamngpy or its socket raised while ``doing`` something.

    Args:
        exc: what was raised.
        params: the backend's parameters (host, port, time-outs).
        doing: what was being done, for the message ("stepping", "loading the scenario").
    """
    text = str(exc)
    if isinstance(exc, TimeoutError | socket.timeout):
        return BeamNGError(
            f"BeamNG.tech at {_where(params)} did not answer within {params.timeout_s:g} s while {doing}: is it "
            "paused in a menu, or overloaded? Raise backend.timeout_s (or backend.launch_timeout_s for loading)"
        )
    if "protocol version" in text.lower():
        return BeamNGError(
            f"BeamNG.tech at {_where(params)} speaks another API version than beamngpy {BEAMNGPY_VERSION} "
            f"({text.strip()}): install the BeamNG.tech build that beamngpy {BEAMNGPY_VERSION} supports (its "
            "changelog names it), or point backend.port at one"
        )
    if "No BeamNG binary found" in text:
        return BeamNGError(f"backend.home / BNG_HOME is not a BeamNG.tech install: {text}")
    if isinstance(exc, ConnectionError | OSError) or type(exc).__name__ == "BNGDisconnectedError":
        return _unreachable(params, f"{type(exc).__name__}: {text}" if text else type(exc).__name__)
    return BeamNGError(f"BeamNG.tech at {_where(params)} failed while {doing}: {type(exc).__name__}: {text}")


@contextlib.contextmanager
def translated(params: BeamNGParams, doing: str) -> Iterator[None]:
    """Turn what beamngpy and its sockets raise into a :class:`BeamNGError` (a RacekitError passes through)."""
    try:
        yield
    except RacekitError:
        raise
    except Exception as exc:  # beamngpy raises BNGError, BNGValueError, OSError, socket.timeout, KeyError...
        raise explain(exc, params, doing) from exc


def call(params: BeamNGParams, doing: str, fn: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """``fn(*args, **kwargs)`` with beamngpy's errors translated (:func:`translated`)."""
    with translated(params, doing):
        return fn(*args, **kwargs)


def _set_timeout(connection: Any, seconds: float) -> None:
    """Bound a beamngpy ``Connection``'s socket (and the one it reconnects with) to ``seconds``."""
    if connection is None:
        return
    connection.timeout = seconds
    wrapped = getattr(connection, "skt", None)
    if wrapped is not None:
        wrapped.timeout = seconds  # PrefixedLengthSocket reconnects with this
        wrapped.skt.settimeout(seconds)


def bound_simulator(bng: Any, seconds: float) -> None:
    """Every later call on the simulator's socket times out after ``seconds``."""
    bng.socket_timeout = seconds
    _set_timeout(bng.connection, seconds)


def bound_vehicle(vehicle: Any, seconds: float) -> None:
    """Every later call on a vehicle's socket times out after ``seconds`` (beamngpy 1.36 opens it without one)."""
    _set_timeout(vehicle.connection, seconds)


def open_simulator(params: BeamNGParams) -> Any:
    """A connected ``BeamNGpy``: to the instance at ``host:port``, else one launched from :func:`launch_home`.

    Connecting (and each of a launch's connection attempts) times out after ``timeout_s``; once connected the
    socket's time-out is ``launch_timeout_s``, for loading the level and the scenario, until the backend lowers it
    with :func:`bound_simulator`.

    Raises:
        BeamNGError: beamngpy missing, nothing reachable and nothing to launch, a launch that failed or timed out,
            a protocol mismatch, BeamNG.drive instead of BeamNG.tech.
    """
    bngpy = import_beamngpy()
    home = launch_home(params)
    bng = bngpy.BeamNGpy(
        params.host,
        params.port,
        home=home,
        user=params.user,
        # Launched: quit it with the run. Connected to a user's instance: leave it running.
        quit_on_close=home is not None,
        headless=params.headless,
        socket_timeout=params.timeout_s,
    )
    try:
        bng.open(launch=home is not None)
    except RacekitError:
        raise
    except Exception as exc:
        with contextlib.suppress(Exception):
            bng.close()
        if home is None and type(exc).__name__ == "BNGDisconnectedError":
            raise _unreachable(params, "nothing answered, and there is no backend.home or BNG_HOME to launch") from None
        raise explain(exc, params, "connecting") from None
    bound_simulator(bng, params.launch_timeout_s)
    if bng.tech_enabled() is False:
        with contextlib.suppress(Exception):
            bng.disconnect()
        raise BeamNGError(
            f"the simulator at {_where(params)} is BeamNG.drive, not BeamNG.tech: the API racekit drives needs "
            "BeamNG.tech (free for research with a licence from BeamNG GmbH; see docs/beamng.md)"
        )
    return bng


def check_install(bng: Any, params: BeamNGParams, model: str, vehicle_name: str) -> None:
    """The level and the vehicle model exist in the install, else a :class:`BeamNGError` naming the key to set.

    Args:
        bng: a connected ``BeamNGpy``.
        params: the backend's parameters (its ``level``).
        model: the BeamNG model to drive.
        vehicle_name: the racekit vehicle (for the message).
    """
    levels = call(params, "listing the levels", bng.scenario.get_levels)
    if params.level not in levels:
        raise BeamNGError(
            f"backend.level={params.level}: this BeamNG.tech install has no such level (it has: "
            f"{', '.join(sorted(levels)[:20])}{', ...' if len(levels) > 20 else ''}); install the level's content "
            "or set backend.level"
        )
    available = call(params, "listing the vehicles", bng.vehicles.get_available)
    if model not in available:
        raise BeamNGError(
            f"vehicle {vehicle_name}: beamng_model={model} is not in this BeamNG.tech install (it has: "
            f"{', '.join(sorted(available)[:30])}{', ...' if len(available) > 30 else ''}); set beamng_model in "
            f"the vehicle's file (racekit/conf/vehicle/{vehicle_name}.yaml) or vehicle.beamng_model=MODEL"
        )
