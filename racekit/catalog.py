"""What ``racekit list`` shows: every config option and registered component, where it came from, one line each."""

from __future__ import annotations

from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

GROUPS = (
    "backend",
    "track",
    "vehicle",
    "observation",
    "action",
    "reward",
    "termination",
    "curriculum",
    "algo",
    "experiment",
)

# Config group -> the registry family its options are built from.
FAMILY_OF_GROUP = {
    "backend": "backend",
    "track": "track",
    "observation": "observation component",
    "action": "action space",
    "reward": "reward term",
    "termination": "termination",
    "algo": "algorithm",
}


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


def config_roots() -> list[tuple[str, Path]]:
    """(source, folder) of racekit's own config groups and every plugin's."""
    from racekit.plugins import load_plugins

    roots = [("racekit", Path(str(files("racekit") / "conf")))]
    roots += [(p.name, p.conf_dir) for p in load_plugins() if p.conf_dir is not None]
    return roots


def options(group: str | None = None) -> list[Option]:
    """Every config option, optionally of one group."""
    found = []
    for source, root in config_roots():
        for g in GROUPS if group is None else (group,):
            folder = root / g
            if folder.is_dir():
                found += [Option(g, p.stem, source, _first_comment(p), p) for p in sorted(folder.glob("*.yaml"))]
    return found


def registries() -> dict[str, object]:
    from racekit.actions import ACTIONS
    from racekit.algos import ALGOS
    from racekit.backends import BACKENDS
    from racekit.observations import OBSERVATIONS
    from racekit.rewards import REWARDS
    from racekit.terminations import TERMINATIONS
    from racekit.tracks import TRACKS

    return {r.family: r for r in (BACKENDS, TRACKS, OBSERVATIONS, ACTIONS, REWARDS, TERMINATIONS, ALGOS)}


def render(group: str | None = None) -> str:
    """The text of ``racekit list [GROUP]``."""
    from racekit.errors import ConfigError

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
        family = FAMILY_OF_GROUP.get(g)
        if family:
            entries = list(regs[family])  # type: ignore[call-overload]
            lines.append(f"  registered {family}s (the 'type:' an option may use):")
            w = max(len(e.name) for e in entries)
            for e in entries:
                lines.append(f"    {e.name:<{w}}  [{e.source}]  {e.doc}")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"
