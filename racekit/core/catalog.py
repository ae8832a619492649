"""What ``racekit list`` shows: every config option and registered component, where it came from, one line each."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from racekit.core.config import UnknownOptionError, config_roots
from racekit.core.errors import ConfigError
from racekit.core.extras import check_launcher
from racekit.core.families import GROUPS, registries


@dataclass(frozen=True)
class Option:
    group: str
    name: str
    source: str
    doc: str
    path: Path


def _first_comment(path: Path) -> str:
    for line in path.read_text().splitlines():
        stripped = line.strip()
        if stripped.startswith("#") and not stripped.startswith("# @package"):
            return stripped.lstrip("# ").strip()
        if stripped and not stripped.startswith("#"):
            break
    return ""


def options(group: str | None = None) -> list[Option]:
    """Every config option, optionally of one group, in the order Hydra searches them.

    A later option with the name of an earlier one in its group is never composed (Hydra takes the first it
    finds): its doc says so, so a project's ``conf/`` learns why its file is not used.
    """
    found: list[Option] = []
    for source, root in config_roots():
        for g in GROUPS if group is None else (group,):
            folder = root / g
            if not folder.is_dir():
                continue
            for p in sorted(folder.glob("*.yaml")):
                first = next((o for o in found if (o.group, o.name) == (g, p.stem)), None)
                doc = _first_comment(p)
                if first is not None:
                    doc = f"(not used: {first.source}'s {g}={p.stem} comes first; rename this file) {doc}".rstrip()
                found.append(Option(g, p.stem, source, doc, p))
    return found


def render(group: str | None = None) -> str:
    """The text of ``racekit list [GROUP]``."""
    if group is not None and group not in GROUPS:
        raise ConfigError(f"racekit list: unknown group '{group}'. Groups: {', '.join(GROUPS)}")
    lines: list[str] = []
    regs = registries()
    for g in GROUPS if group is None else (group,):
        opts = [o for o in options(g)]
        lines.append(f"{g}  (choose with {g}=NAME)")
        width = max((len(o.name) for o in opts), default=0)
        for o in opts:
            lines.append(f"  {o.name:<{width}}  [{o.source}]  {o.doc}")
        if g in regs:
            entries = list(regs[g])
            lines.append(f"  registered {regs[g].family}s (the 'type:' an option may use):")
            w = max(len(e.name) for e in entries)
            for e in entries:
                lines.append(f"    {e.name:<{w}}  [{e.source}]  {e.doc}")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def _chosen(override: Any) -> list[str]:
    """The option names a parsed group override selects: one, a list (``[a,b]``), or each of a sweep ``a,b``."""
    from hydra.core.override_parser.types import ValueType

    if override.is_sweep_override():
        if override.value_type in (ValueType.CHOICE_SWEEP, ValueType.SIMPLE_CHOICE_SWEEP):
            return [str(v) for v in override.sweep_string_iterator()]
        return []  # glob(), range(), interval(): Hydra expands and judges them
    value = override.value()
    if isinstance(value, list):
        return [str(v) for v in value]
    return [] if value is None else [str(value)]


def check_keys(args: Sequence[str]) -> None:
    """Every ``=`` argument has a key (``=5`` is Hydra's ``ValueError`` traceback, from every command)."""
    for given in args:
        key, sep, _ = given.partition("=")
        if sep and not key.strip().lstrip("+~"):
            raise ConfigError(f"'{given}': an override needs a key before '=' (KEY=VALUE, e.g. seed=5)")


def check_choices(overrides: Sequence[str]) -> None:
    """Every ``GROUP=NAME`` override names an option of its group, and ``hydra/launcher=NAME`` an installed one.

    Hydra's own answer to an unknown option is its whole search path; this is racekit's one line naming the group and
    its options (raised before Hydra composes, as a :class:`ConfigError`: exit 2).
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    check_keys(overrides)
    try:
        parsed = OverridesParser.create().parse_overrides(list(overrides))
    except HydraException:
        return  # a malformed override: Hydra's parser names it when it composes
    for override in parsed:
        group = override.key_or_group
        if override.is_delete():
            continue
        if group == "hydra/launcher":
            for name in _chosen(override):
                check_launcher(name)
            continue
        if group not in GROUPS:
            continue
        names = list(dict.fromkeys(o.name for o in options(group)))
        for name in _chosen(override):
            if name not in names and "/" not in name:
                raise UnknownOptionError(
                    f"{override.input_line}: unknown {group} option '{name}'. Options: {', '.join(names)} "
                    f"(racekit list {group})"
                )
