"""Composing configs: Hydra for the groups and overrides, then :func:`racekit.core.spec.validate_config`.

The config groups ship inside the package (``racekit/conf``), so they work from an installed wheel; a ``conf/``
folder in the directory racekit runs from (a project's own experiments and options), every plugin's ``conf/`` and
any ``--config-dir`` are added to Hydra's search path by racekit's Hydra SearchPathPlugin
(``hydra_plugins/racekit_searchpath``), Hydra's own mechanism for it, so nothing is added to the command line and
every Hydra flag works where Hydra users put it.
"""

from __future__ import annotations

import importlib.util
import re
from collections.abc import Sequence
from importlib.resources import files
from pathlib import Path
from typing import Any, NamedTuple

from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from racekit.core import trust
from racekit.core.errors import ConfigError
from racekit.core.plugins import load_plugins
from racekit.core.spec import ExperimentSpec, validate_config

CONFIG_MODULE = "racekit.conf"
PRIMARY = "train"


PROJECT_CONF = "conf"


def project_conf() -> Path | None:
    """The project's own config folder, ``./conf`` in the directory racekit runs from, if there is one."""
    folder = Path.cwd() / PROJECT_CONF
    return folder.resolve() if folder.is_dir() else None


class UnknownOptionError(ConfigError):
    """A config group option that no config folder holds (``track=nosuch``)."""


# Folders given with --config-dir on racekit's command line, for every command (train's included: racekit's plugin
# adds them where Hydra's own --config-dir would, after the other folders).
_config_dirs: list[Path] = []


def add_config_dir(folder: str) -> Path:
    """``--config-dir FOLDER``: one more config folder, searched after the project's and the plugins'."""
    path = Path(folder).expanduser().resolve()
    if not path.is_dir():
        raise ConfigError(f"--config-dir {folder}: not a folder")
    if path not in _config_dirs:
        _config_dirs.append(path)
    return path


def config_dirs() -> list[Path]:
    """The ``--config-dir`` folders given so far."""
    return list(_config_dirs)


def clear_config_dirs() -> None:
    """Forget the ``--config-dir`` folders (each command line starts without any)."""
    _config_dirs.clear()


def search_entries() -> list[tuple[str, str]]:
    """(provider, ``file://`` path) of every folder racekit adds to Hydra's search path, in the order searched.

    The project's ``./conf`` first, then every plugin's config folder, then ``--config-dir`` folders. Hydra looks in
    racekit's own groups before these, so they add options and presets; an option a project names like a shipped
    one is not used.
    """
    own = project_conf()
    entries = [("racekit project ./conf", f"file://{own}")] if own is not None else []
    entries += [(f"racekit plugin {p.name}", f"file://{p.conf_dir.resolve()}") for p in load_plugins() if p.conf_dir]
    entries += [("racekit --config-dir", f"file://{path}") for path in _config_dirs]
    return entries


def _searchpath_plugin() -> type:
    """racekit's SearchPathPlugin class, from ``hydra_plugins.racekit_searchpath``.

    An editable install made before the plugin existed maps only the ``racekit`` package, so the module is then
    loaded from the checkout beside it (reinstalling makes it importable, and visible to Hydra's own scan).
    """
    try:
        from hydra_plugins.racekit_searchpath import RacekitSearchPathPlugin

        return RacekitSearchPathPlugin
    except ImportError:
        pass
    path = Path(__file__).resolve().parents[2] / "hydra_plugins" / "racekit_searchpath" / "__init__.py"
    spec = importlib.util.spec_from_file_location("racekit_searchpath_checkout", path)
    if not path.is_file() or spec is None or spec.loader is None:
        raise ConfigError(
            "racekit's Hydra plugin (hydra_plugins.racekit_searchpath) is not installed: reinstall racekit "
            "(in a clone: pip install -e .)"
        )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.RacekitSearchPathPlugin  # type: ignore[no-any-return]


_registered: list[type] = []


def register_search_path() -> None:
    """Register racekit's SearchPathPlugin with Hydra (idempotent); Hydra calls it whenever it builds a search path."""
    from hydra.core.plugins import Plugins

    if not _registered:
        _registered.append(_searchpath_plugin())
    Plugins.instance().register(_registered[0])


class HydraArgs(NamedTuple):
    """A command line split into Hydra's flags (``--cfg job``, ``-m``, ...) and the overrides, in their order."""

    flags: list[str]
    overrides: list[str]


def split_hydra_args(args: Sequence[str]) -> HydraArgs:
    """Take Hydra's own flags out of ``args``, wherever they stand, with their values.

    Hydra's parser takes its flags only before the overrides, or after them with nothing following; Hydra users
    write them anywhere. The flags and their arities are read from Hydra's parser itself, so a flag Hydra adds is
    known here too. Anything else (``key=value``, an unknown ``--flag``) is left for Hydra to judge.
    """
    from hydra._internal.utils import get_args_parser  # Hydra's parser: the flags racekit passes on unchanged

    actions = {s: a for a in get_args_parser()._actions for s in a.option_strings}
    flags: list[str] = []
    overrides: list[str] = []
    i = 0
    while i < len(args):
        arg = args[i]
        name, equals, _ = arg.partition("=")
        action = actions.get(name) if arg.startswith("-") else None
        i += 1
        if action is None:
            overrides.append(arg)
            continue
        if action.nargs == "?" and not equals:  # --info [WHAT]: the next word only if it is one of the choices
            if i < len(args) and action.choices is not None and args[i] in action.choices:
                flags += [arg, args[i]]
                i += 1
            else:  # spelled out (--info=all), so that an override after it is not read as its value
                flags.append(f"{arg}={action.const}" if action.const is not None else arg)
            continue
        flags.append(arg)
        if equals or action.nargs == 0:
            continue
        if i < len(args):
            flags.append(args[i])
            i += 1
    return HydraArgs(flags, expand_track_list(overrides))


def missing_option_message(exc: Exception) -> str:
    """Hydra's "Could not find 'track/nosuch'" (which goes on to dump the search path) as racekit's one line.

    The same line as :func:`racekit.core.catalog.check_choices` gives ``racekit train``: the override, the group and
    its options. A missing option named by a defaults list (an experiment's) keeps Hydra's "In 'FILE':".
    """
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else "a config option is missing"
    missing = getattr(exc, "missing_cfg_file", None)
    options = getattr(exc, "options", None)
    if not options or not missing or "/" not in missing:
        return first
    group, name = missing.rsplit("/", 1)
    where = first[: first.index("Could not find")] if "Could not find" in first else ""
    where = "" if where == f"In '{PRIMARY}': " else where  # the command line's own override: nothing to add
    return (
        f"{where}{group}={name}: unknown {group} option '{name}'. Options: {', '.join(options)} (racekit list {group})"
    )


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
    return resolve_track_set(container)  # type: ignore[arg-type]


# ``track=[a,b,...]``: a list where the track group takes one option. Hydra would merge the options into one track
# (the last one's circuit on the first one's keys), so racekit reads the list as a track set.
_TRACK_LIST = re.compile(r"^track=\[(.*)\]$")


def expand_track_list(overrides: Sequence[str]) -> list[str]:
    """``track=[spielberg,budapest,file:PATH]`` as the track set it means (``track_set.tracks=[...]``).

    Args:
        overrides: Hydra overrides as the user gave them; every other override is kept as it is.
    """
    expanded = []
    for override in overrides:
        match = _TRACK_LIST.match(override)
        if match is None:
            expanded.append(override)
        else:
            expanded += [f"track_set.tracks=[{match.group(1)}]", "track_set.name=null"]
    return expanded


FILE_PREFIX = "file:"


def config_roots() -> list[tuple[str, Path]]:
    """(source, folder) of racekit's own config groups, the project's ``./conf`` and every plugin's."""
    roots = [("racekit", Path(str(files("racekit") / "conf")))]
    own = project_conf()
    roots += [("project", own)] if own is not None else []
    roots += [(p.name, p.conf_dir) for p in load_plugins() if p.conf_dir is not None]
    roots += [("--config-dir", folder) for folder in config_dirs()]
    return roots


def resolve_track_set(container: dict[str, Any]) -> dict[str, Any]:
    """Fill ``track_set.members`` with each named track's config section (its option's YAML, or a track file's).

    Args:
        container: a composed, resolved config; changed in place and returned.
    """
    track_set = container.get("track_set")
    if not isinstance(track_set, dict) or not track_set.get("tracks"):
        return container
    names = track_set["tracks"]
    if not isinstance(names, list) or not all(isinstance(n, str) and n for n in names):
        raise ConfigError(f"track_set.tracks: expected a list of track names or file:PATH (got {names!r})")
    found: dict[str, Path] = {}
    for _, root in config_roots():  # the first of a name wins, as in Hydra
        for path in sorted((root / "track").glob("*.yaml")):
            found.setdefault(path.stem, path)
    problems: list[str] = []
    members: list[Any] = []
    for i, name in enumerate(names):
        if names.index(name) != i:
            problems.append(f"track_set.tracks[{i}]: '{name}' is listed twice (each track once; draw= weights them)")
        elif name.startswith(FILE_PREFIX):
            file_track = OmegaConf.to_container(OmegaConf.load(found["file"]))
            assert isinstance(file_track, dict)
            members.append({**file_track, "path": name[len(FILE_PREFIX) :]})
        elif name in found:
            members.append(OmegaConf.to_container(OmegaConf.load(found[name])))
        else:
            problems.append(
                f"track_set.tracks[{i}]: unknown track option '{name}' (a track option, racekit list track, or "
                f"file:PATH)"
            )
    if problems:
        raise ConfigError("invalid config:\n" + "\n".join(problems))
    scales = track_set.get("width_scales") or []
    if not isinstance(scales, list) or not all(isinstance(v, int | float) and 0.0 < v < 1.0 for v in scales):
        raise ConfigError(f"track_set.width_scales: expected a list of numbers in (0, 1) (got {scales!r})")
    wave = track_set.get("width_wave_m")
    if wave is not None and not (isinstance(wave, int | float) and wave > 0.0):
        raise ConfigError(f"track_set.width_wave_m: expected a positive length in metres or null (got {wave!r})")
    named = list(names)
    for scale in scales:
        # A narrowed copy is a member like any other (its own name, limit and results); a member narrowed already
        # (track.width_scale in its option) is narrowed further.
        named += [f"{name}_w{scale:g}" + (f"_{wave:g}m" if wave is not None else "") for name in names]
        members += [
            {**m, "width_scale": float(m.get("width_scale", 1.0)) * scale}
            | ({"width_wave_m": float(wave)} if wave is not None else {})
            for m in members[: len(names)]
        ]
    track_set["tracks"], track_set["members"] = named, members
    return container


def compose(overrides: Sequence[str] = ()) -> DictConfig:
    """Compose ``train.yaml`` with ``overrides`` exactly as ``racekit train`` would (no run directory)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException, MissingConfigException

    register_search_path()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
            cfg = hydra_compose(config_name=PRIMARY, overrides=expand_track_list(overrides), return_hydra_config=True)
    except MissingConfigException as exc:
        raise UnknownOptionError(missing_option_message(exc)) from None
    except (HydraException, OmegaConfBaseException) as exc:
        raise ConfigError(f"cannot compose the config: {exc}") from None
    finally:
        GlobalHydra.instance().clear()
    trust.check_data(cfg)  # before anything reads it: a shared config is data (racekit.core.trust)
    with open_dict(cfg):
        del cfg["hydra"]  # what Hydra gives a job as its config, and what racekit validated before
    return cfg


def check_run_config(overrides: Sequence[str], multirun: bool) -> str | None:
    """Compose as Hydra is about to (the sweep's master config for ``-m``) and refuse code in it.

    Hydra instantiates ``hydra.callbacks`` before racekit's job starts, so they are checked here, before Hydra runs.

    Returns:
        ``hydra.sweep.dir`` as this composition resolves it (a sweep's members are found there), or None where the
        config does not compose or has no sweep folder.
    """
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException
    from hydra.types import RunMode

    register_search_path()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
            hydra = GlobalHydra.instance().hydra
            assert hydra is not None
            cfg = hydra.compose_config(
                config_name=PRIMARY, overrides=list(overrides), run_mode=RunMode.MULTIRUN if multirun else RunMode.RUN
            )
    except (HydraException, OmegaConfBaseException):
        return None  # a config that does not compose is Hydra's to report, as it always has
    finally:
        GlobalHydra.instance().clear()
    trust.check_data(cfg)
    try:
        sweep_dir = OmegaConf.select(cfg, "hydra.sweep.dir")
    except OmegaConfBaseException:
        return None  # an interpolation only Hydra's job can resolve: the sweep folder stays Hydra's
    return str(sweep_dir) if sweep_dir else None


def check_options(overrides: Sequence[str] = ()) -> None:
    """Compose once to find a missing option wherever it is named (an experiment's defaults list included).

    Only that mistake is raised here (as racekit's one line); every other one is left to the composition that
    follows, which reports it as it always has.
    """
    try:
        compose(overrides)
    except (UnknownOptionError, trust.CodeInConfigError):
        raise
    except ConfigError:
        pass


def load_spec(overrides: Sequence[str] = (), named: bool = True) -> ExperimentSpec:
    """Compose and validate: the :class:`ExperimentSpec` of ``racekit train <overrides>``.

    Args:
        overrides: Hydra overrides.
        named: the overrides are the caller's own (a program's list, as the command line is a user's): the code
            files they name (``reward.file=x.py``) may run (racekit.core.trust). False for a run's saved overrides.
    """
    if named:
        trust.allow(trust.named_files(overrides))
    return validate_config(to_container(compose(overrides)))
