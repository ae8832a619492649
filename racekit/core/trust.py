"""What racekit runs: a shared config or run directory is data, and code runs only where the user said so.

Three rules (docs/trust.md):

- **Configs hold no code.** A composed config with a ``_target_`` key anywhere, Hydra callbacks
  (``hydra.callbacks``), a logging factory outside :mod:`logging` (``()`` or ``class`` in ``hydra.job_logging``),
  ``hydra.job.env_set`` of racekit's or Python's own variables, or a launcher's shell lines
  (``hydra.launcher.setup``) the user did not give on the command line is refused (:func:`check_data`).
- **Code named by a config runs only when the user named it**: a reward file (``reward.file=PATH``) runs when the
  path is on the command line (an override, or the overrides given to ``gymnasium.make``), is listed in
  ``trust=PATH[,PATH]``, or its content is recorded in the run being resumed or evaluated (:func:`check_code`).
- **Pickles load only when trusted**: a model ``.zip`` or replay buffer is trusted when its SHA-256 is in the run's
  ``trust.json``, signed (HMAC) with this user's key (``~/.config/racekit/trust.key``), i.e. racekit wrote it here;
  or when the user gives ``trust=true``. An untrusted model loads its weights only; an untrusted buffer is refused.

The allowed paths and the run whose record counts travel to a launcher's worker processes in environment variables
(``RACEKIT_ALLOW_CODE``, ``RACEKIT_TRUST_RUN``), which a config cannot set: ``hydra.job.env_set.RACEKIT_*`` is refused.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import secrets
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from racekit.core.errors import ConfigError

KEY_ENV = "RACEKIT_TRUST_KEY"  # the key file (default ~/.config/racekit/trust.key)
ALLOW_ENV = "RACEKIT_ALLOW_CODE"  # code files the user allowed, os.pathsep-separated absolute paths
RUN_ENV = "RACEKIT_TRUST_RUN"  # "true" (trust=true: everything) or a run directory whose record counts
RECORD_NAME = "trust.json"
# hydra.job.env_set names a config may not set: racekit's own switches, and what makes Python or the loader run
# other code in the job and its subprocesses.
_ENV_REFUSED = ("RACEKIT_", "PYTHON", "LD_", "DYLD_", "NUMBA_", "OMP_")
# Logging factories a config may name (Hydra's own job_logging uses logging's handlers and formatters).
_LOGGING_MODULES = ("logging", "logging.handlers", "colorlog")
SHELL_ENV = "RACEKIT_ALLOW_SHELL"  # the shell-line keys the user gave on the command line, os.pathsep-separated
# Keys under hydra.launcher whose values are shell lines a launcher runs before (or around) the job: submitit's
# `setup` (written into the SLURM job script), the Ray autoscaler's setup and start commands. A config may hold them
# only when the user gave that key on the command line.
_SHELL_LEAVES = (
    "setup", "setup_commands", "head_setup_commands", "worker_setup_commands", "initialization_commands",
    "head_start_ray_commands", "worker_start_ray_commands",
)  # fmt: skip


class CodeInConfigError(ConfigError):
    """A config names code to run (``_target_``, Hydra callbacks, ...): refused, exit code 2."""


# -- configs ----------------------------------------------------------------------------------------------------


def check_data(cfg: Any) -> None:
    """Refuse a composed config that would make Hydra or racekit run code it names.

    Args:
        cfg: the composed config (an OmegaConf container or plain mapping), with or without its ``hydra`` section.

    Raises:
        ConfigError: naming each offending key path and why (exit code 2).
    """
    from omegaconf import DictConfig, ListConfig, OmegaConf

    if isinstance(cfg, (DictConfig, ListConfig)):
        cfg = OmegaConf.to_container(cfg, resolve=False)
    problems: list[str] = []
    hydra = cfg.get("hydra") if isinstance(cfg, Mapping) else None
    for path, value in _walk({k: v for k, v in cfg.items() if k != "hydra"} if isinstance(cfg, Mapping) else cfg):
        if path.rsplit(".", 1)[-1] == "_target_":
            problems.append(
                f"{path}: _target_ names Python to instantiate ({value}); racekit builds only registered "
                "components by name (type: NAME), so a config cannot run code"
            )
    if isinstance(hydra, Mapping):
        if hydra.get("callbacks"):
            callbacks = hydra["callbacks"]
            names = ", ".join(
                f"{name}: {c.get('_target_', '?') if isinstance(c, Mapping) else c}" for name, c in callbacks.items()
            ) if isinstance(callbacks, Mapping) else str(callbacks)  # fmt: skip
            problems.append(
                f"hydra.callbacks: Hydra callbacks run code named by the config ({names}); "
                "racekit refuses them (a shared config or run must stay data)"
            )
        allowed = set(filter(None, os.environ.get(SHELL_ENV, "").split(os.pathsep)))
        for path, value in _walk(hydra.get("launcher") or {}, "hydra.launcher"):
            if path.rsplit(".", 1)[-1] in _SHELL_LEAVES and value and path not in allowed:
                problems.append(
                    f"{path}: {value}: shell lines the launcher runs before the job; racekit runs them only when "
                    f"you give {path}=... on the command line (a shared config or run must stay data)"
                )
        job = hydra.get("job") or {}
        for name in (job.get("env_set") or {}) if isinstance(job, Mapping) else {}:
            if str(name).upper().startswith(_ENV_REFUSED):
                problems.append(
                    f"hydra.job.env_set.{name}: a config may not set racekit's or Python's environment "
                    "(it could load code); set it in your shell"
                )
        for section in ("job_logging", "hydra_logging"):
            for path, value in _walk(hydra.get(section) or {}, f"hydra.{section}"):
                leaf = path.rsplit(".", 1)[-1]
                if leaf in ("()", "class") and not _logging_class(str(value)):
                    problems.append(
                        f"{path}: {value}: a logging factory outside {', '.join(_LOGGING_MODULES)} runs code; refused"
                    )
    if problems:
        raise CodeInConfigError("the config names code to run:\n  " + "\n  ".join(problems))


def _walk(node: Any, prefix: str = "") -> Iterable[tuple[str, Any]]:
    """(dotted key path, value) of every leaf and every mapping key, depth first."""
    if isinstance(node, Mapping):
        for key, value in node.items():
            path = f"{prefix}.{key}" if prefix else str(key)
            yield path, value
            yield from _walk(value, path)
    elif isinstance(node, (list, tuple)):
        for i, value in enumerate(node):
            yield from _walk(value, f"{prefix}.{i}" if prefix else str(i))


def _logging_class(name: str) -> bool:
    """A handler/formatter/filter class of :mod:`logging` (or colorlog's), named as module.Class, nothing deeper."""
    import logging
    import logging.handlers

    module, _, attr = name.rpartition(".")
    if module not in _LOGGING_MODULES or not attr.isidentifier():
        return False
    if module == "colorlog":
        return attr in ("ColoredFormatter", "StreamHandler", "LevelFormatter", "TTYColoredFormatter")
    found = getattr(logging.handlers if module == "logging.handlers" else logging, attr, None)
    return isinstance(found, type) and issubclass(found, (logging.Handler, logging.Formatter, logging.Filter))


# -- who allowed what ---------------------------------------------------------------------------------------------


def split_trust(args: Sequence[str]) -> tuple[list[str], list[str], bool]:
    """Take ``trust=...`` out of a command line: (the rest, the code files it allows, whether it trusts the run).

    ``trust=true`` trusts the run being resumed or evaluated (its pickles and the code its config names);
    ``trust=PATH[,PATH]`` allows those code files. ``trust=`` is racekit's, never a config key, so a config cannot
    give it.
    """
    rest: list[str] = []
    files: list[str] = []
    whole = False
    for arg in args:
        key, sep, value = arg.partition("=")
        if not sep or key != "trust":
            rest.append(arg)
            continue
        for item in filter(None, value.split(",")):
            if item.lower() in ("true", "yes", "1", "on"):
                whole = True
            elif item.lower() in ("false", "no", "0", "off"):
                continue
            elif not Path(item).expanduser().is_file():
                raise ConfigError(f"trust={item}: no such file (give trust=true, or trust=PATH of a code file)")
            else:
                files.append(str(Path(item).expanduser().resolve()))
    return rest, files, whole


def unquoted(value: str) -> str:
    """An override's value as Hydra reads it: without the quotes around a quoted value (``hydra.run.dir='a=b/c'``,
    ``reward.file="my reward.py"``), which would otherwise be part of a path.

    Args:
        value: the text after the override's ``=``.
    """
    if len(value) >= 2 and value[0] == value[-1] and value[0] in "'\"":
        return value[1:-1]
    return value


def named_files(overrides: Sequence[str]) -> list[str]:
    """The files the user's own overrides name (``reward.file=x.py``): the code they name on the command line."""
    found = []
    for arg in overrides:
        key, sep, value = arg.partition("=")
        path = Path(unquoted(value)).expanduser() if sep and value else None
        if path is not None and not key.startswith(("hydra.", "hydra/")) and _is_file(path):
            found.append(str(path.resolve()))
    return found


def _is_file(path: Path) -> bool:
    """Whether ``path`` is a file; False for a value no file can have (``track=[...]`` of 40 names is longer than a
    file name may be, which ``Path.is_file`` raises for)."""
    try:
        return path.is_file()
    except OSError:
        return False


def named_shell_keys(overrides: Sequence[str]) -> list[str]:
    """The keys of shell lines (``hydra.launcher.setup``, ...) that the user's own overrides give."""
    found = []
    for arg in overrides:
        key, sep, _ = arg.partition("=")
        key = key.lstrip("+~")
        if sep and key.startswith("hydra.launcher.") and key.rsplit(".", 1)[-1] in _SHELL_LEAVES:
            found.append(key)
    return found


def allow(files: Iterable[str], run: str | Path | None = None, whole: bool = False, shell: Iterable[str] = ()) -> None:
    """Allow ``files`` for this process and the processes it starts; ``run``: the run whose record counts;
    ``shell``: the shell-line keys the user gave on the command line (:func:`named_shell_keys`)."""
    current = [p for p in os.environ.get(ALLOW_ENV, "").split(os.pathsep) if p]
    os.environ[ALLOW_ENV] = os.pathsep.join(dict.fromkeys([*current, *files]))
    keys = [k for k in os.environ.get(SHELL_ENV, "").split(os.pathsep) if k]
    os.environ[SHELL_ENV] = os.pathsep.join(dict.fromkeys([*keys, *shell]))
    if whole:
        os.environ[RUN_ENV] = "true"
    elif run is not None and os.environ.get(RUN_ENV) != "true":
        os.environ[RUN_ENV] = str(Path(run).resolve())


def reset() -> None:
    """Forget what was allowed (one command line's permissions end with it)."""
    os.environ.pop(ALLOW_ENV, None)
    os.environ.pop(RUN_ENV, None)
    os.environ.pop(SHELL_ENV, None)


def run_trusted() -> bool:
    """Whether the user gave ``trust=true``."""
    return os.environ.get(RUN_ENV) == "true"


def check_code(path: Path, key: str, run: Path | None = None) -> None:
    """Say which file racekit is about to run, or refuse it (exit 2) when nobody allowed it.

    Args:
        path: the code file a config names.
        key: the config key that names it (for the messages).
        run: the run directory being trained, resumed or evaluated: a file whose content its record holds is
            allowed, and a file allowed now is added to the record (so that resuming it needs no flag).
    """
    resolved = str(path.expanduser().resolve())
    allowed = resolved in os.environ.get(ALLOW_ENV, "").split(os.pathsep)
    run = run if run is not None else _env_run()
    why = "named on the command line or in trust=" if allowed else ""
    if not why and run_trusted():
        why = "trust=true"
    if not why and run is not None and path.is_file() and is_recorded(run, path):
        why = f"recorded by this user's run {run}"
    if not why:
        raise ConfigError(
            f"{key}: {path}: this code file is named by a config, not by you: racekit runs code only when you name "
            f"it on the command line ({key.split('.')[0]}.file={path}, or trust={path}), or trust the run (trust=true)"
        )
    print(f"racekit: running {key}: {resolved} ({why})", flush=True)
    if run is not None and path.is_file():
        record(run, [path])


def _env_run() -> Path | None:
    value = os.environ.get(RUN_ENV)
    return Path(value) if value and value != "true" else None


# -- the run's record of what racekit wrote -----------------------------------------------------------------------


def _key_files() -> list[Path]:
    """Where this user's key is kept: ``RACEKIT_TRUST_KEY``, else the config folder, else a per-user temp folder
    (a home that cannot be written, as on some CI runners: runs then stay trusted until the machine is cleaned)."""
    explicit = os.environ.get(KEY_ENV)
    if explicit:
        return [Path(explicit)]
    base = Path(os.environ.get("XDG_CONFIG_HOME") or Path.home() / ".config")
    uid = os.getuid() if hasattr(os, "getuid") else 0
    return [base / "racekit" / "trust.key", Path(tempfile.gettempdir()) / f"racekit-{uid}" / "trust.key"]


def _key() -> bytes | None:
    """This user's secret key, made on first use (None where none can be written: nothing is then recorded)."""
    for path in _key_files():
        found = _key_at(path)
        if found is not None:
            return found
    return None


def _key_at(path: Path) -> bytes | None:
    if path.is_file():
        return path.read_bytes()
    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".trust.key.")
        with os.fdopen(fd, "wb") as handle:
            handle.write(secrets.token_bytes(32))
        try:
            os.link(tmp, path)  # atomic and exclusive: two first runs at once agree on one key
        except FileExistsError:
            pass
        finally:
            os.unlink(tmp)
        return path.read_bytes()
    except OSError:
        return None


def digest(path: Path) -> str:
    """SHA-256 of a file's content."""
    h = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _mac(key: bytes, content: str) -> str:
    return hmac.new(key, content.encode(), hashlib.sha256).hexdigest()


def _read(run: Path) -> list[tuple[str, str]]:
    """The run's record: (HMAC of a file's SHA-256, the file's name in models/ or a code file's path) pairs."""
    try:
        data = json.loads((run / RECORD_NAME).read_text())
    except (OSError, ValueError):
        return []
    entries = data.get("files") if isinstance(data, dict) else None
    if not isinstance(entries, list):
        return []
    return [(str(e["mac"]), str(e["name"])) for e in entries if isinstance(e, dict) and {"mac", "name"} <= set(e)]


def record(run: Path, files: Iterable[Path], names: Mapping[Path, str] | None = None) -> None:
    """Add ``files``' contents to the run's ``trust.json`` (signed with this user's key); entries of files that are
    gone are dropped. Called on a temporary file before it is renamed into place, so a kill leaves no model
    unrecorded.

    Args:
        run: the run directory.
        files: the files whose content to record.
        names: the name each is recorded under (a temporary file's final name); default its resolved path.
    """
    key = _key()
    if key is None or not run.is_dir():
        return
    # Keep what still exists (by name in models/, or a code file's path): stale checkpoints go after each save.
    entries = [(m, n) for m, n in _read(run) if (run / "models" / n).exists() or Path(n).is_file()]
    for path in files:
        entry = (_mac(key, digest(path)), (names or {}).get(path, str(path.resolve())))
        if entry not in entries:
            entries.append(entry)
    fd, tmp = tempfile.mkstemp(dir=run, prefix=f".{RECORD_NAME}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as handle:
            about = "HMACs (this user's key) of the SHA-256 of files racekit wrote or ran for this run; docs/trust.md"
            json.dump({"about": about, "files": [{"name": n, "mac": m} for m, n in entries]}, handle, indent=1)
        os.replace(tmp, run / RECORD_NAME)
    finally:  # Ctrl-C while writing leaves no temporary file (a kill -9's is removed by the resume)
        if os.path.exists(tmp):
            os.unlink(tmp)


def is_recorded(run: Path, path: Path) -> bool:
    """Whether ``path``'s content is in the run's record under this user's key."""
    key = _key()
    return key is not None and _mac(key, digest(path)) in {m for m, _ in _read(run)}


def is_trusted(run: Path, path: Path) -> bool:
    """A pickle of ``run`` may be unpickled: the user gave ``trust=true``, or racekit wrote it here."""
    return run_trusted() or is_recorded(run, path)
