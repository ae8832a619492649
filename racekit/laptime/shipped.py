"""Limits shipped with racekit: the solves of the shipped tracks, read where the user's cache has no entry.

A limit on a full-size circuit is minutes to an hour of IPOPT on a laptop core (Sochi took 64 minutes; the 20 TUM
circuits 6.7 core-hours, the 123 DeepRacer routes two), and every user would solve the same problems to the same
numbers before their first run on a set could start. The entries of the tracks the shipped presets drive, with the
cars they drive them with, ship in ``racekit/data/limits/`` instead, under the cache's own names
(:func:`racekit.laptime.cache.cache_key`: the track's geometry, every vehicle parameter, the grid step, the margin
and the solver version), so an entry answers only the problem it solved: an edited track or car, another grid or a
new solver version misses it and is solved as before. Every user then compares with the same ``T_ref``.

An entry is what :func:`racekit.laptime.limit.solve_limit` stored, less what later baseline laps added (the replay's
plans: the first baseline run computes its own), with its arrays (the racing line, the envelope) at 7 significant
digits (a position to 0.1 mm on a 1 km circuit) and its lap times as solved; one xz-compressed JSON file each.
``benchmarks/ship_limits.py`` writes them from a cache that holds the solves (which ones:
:mod:`racekit.laptime.shipping`); ``RACEKIT_SHIPPED_LIMITS=off`` stops racekit from reading them (the solver's own
tests run so).
"""

from __future__ import annotations

import json
import lzma
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from racekit.laptime.entry import LimitEntry

SHIPPED_DIR = Path(__file__).resolve().parents[1] / "data" / "limits"
SUFFIX = ".json.xz"
# "off" (or "0", "false", "no"): read no shipped entry.
SWITCH = "RACEKIT_SHIPPED_LIMITS"
DIGITS = 7
# What baseline laps add to an entry after its solve (racekit.laptime.drivers): not shipped.
_REPLAY_PREFIXES = ("t_replay", "replay_plan", "standing_plan")


def enabled() -> bool:
    """Whether shipped entries are read (``RACEKIT_SHIPPED_LIMITS`` is not off)."""
    return os.environ.get(SWITCH, "on").strip().lower() not in ("off", "0", "false", "no")


def path_of(name: str, folder: Path | None = None) -> Path:
    """The shipped file of the entry whose cache file is ``<name>.json``.

    Args:
        name: the entry's cache file name without ``.json``.
        folder: where shipped entries live (None: :data:`SHIPPED_DIR`).
    """
    return (folder or SHIPPED_DIR) / f"{name}{SUFFIX}"


def names(folder: Path | None = None) -> list[str]:
    """The cache file names (without ``.json``) of every shipped entry.

    Args:
        folder: where shipped entries live (None: :data:`SHIPPED_DIR`).
    """
    return sorted(p.name[: -len(SUFFIX)] for p in (folder or SHIPPED_DIR).glob(f"*{SUFFIX}"))


def load(name: str, folder: Path | None = None) -> dict[str, Any] | None:
    """The shipped entry stored as ``<name>.json.xz``, or None (none shipped, unreadable, or switched off).

    Args:
        name: the entry's cache file name without ``.json``.
        folder: where shipped entries live (None: :data:`SHIPPED_DIR`).
    """
    if not enabled():
        return None
    try:
        data = dict(json.loads(lzma.decompress(path_of(name, folder).read_bytes())))
    except (OSError, ValueError, lzma.LZMAError):
        return None
    data["stats"]["shipped"] = True
    return data


def _rounded(value: Any) -> Any:
    """``value`` with the floats of its lists at ``DIGITS`` significant digits (scalars as they are)."""
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list):
        return [float(f"{v:.{DIGITS}g}") if isinstance(v, float) else _rounded(v) for v in value]
    return value


def compact(entry: LimitEntry) -> dict[str, Any]:
    """The shipped form of a solved entry: its solve's keys alone, arrays rounded.

    Args:
        entry: the entry as the cache holds it.
    """
    out: dict[str, Any] = {k: v for k, v in dict(entry).items() if not k.startswith(_REPLAY_PREFIXES)}
    out["t_replay_s"] = None
    out["stats"] = {k: v for k, v in out["stats"].items() if k != "shipped"} | {"cache_hit": False}
    out["line"] = _rounded(out["line"])
    out["envelope"] = _rounded(out["envelope"])
    return out


def write(entry: LimitEntry, name: str, folder: Path | None = None) -> Path:
    """Write ``entry`` compacted as ``<folder>/<name>.json.xz``; return its path.

    Args:
        entry: the solved entry.
        name: its cache file name without ``.json``.
        folder: where shipped entries live (None: :data:`SHIPPED_DIR`).
    """
    path = path_of(name, folder)
    path.parent.mkdir(parents=True, exist_ok=True)
    body = json.dumps(compact(entry), separators=(",", ":"), sort_keys=True).encode()
    path.write_bytes(lzma.compress(body, preset=9 | lzma.PRESET_EXTREME))
    return path
