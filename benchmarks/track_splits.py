"""Writes racekit's shipped train/test splits of tracks (racekit/conf/track_set/*.yaml); docs/multitrack.md says why.

Run from the repository root: ``.venv/bin/python benchmarks/track_splits.py`` (seconds; the files it writes are
committed, so a split changes only when this script or the shipped tracks do).

For each family (the TUM circuits, the DeepRacer routes) the tracks are grouped into layouts
(:func:`racekit.tracks.layouts.layouts`: every variant of one road together), the layouts sorted by length and cut
into blocks of ``block`` neighbours, and one layout per block, drawn with a seeded generator, goes to the test
split: the test split then spans the family's lengths as the training split does. Layouts a shipped training
preset drives (``FORCED_TRAIN``) are never drawn. The balance of length and curvature is printed.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import yaml

from racekit.core.config import load_spec
from racekit.envs.core import build_track
from racekit.tracks.layouts import layouts
from racekit.tracks.track import Track

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "racekit" / "conf"
SEED = 18  # the number: any fixed seed; changing it changes the split
# Layouts a shipped training preset trains on (experiment=thesis: oschersleben; racing_deepracer and the DeepRacer
# plugin's presets: reinvent2018 and reinvent2018_2020): never in a test split.
FORCED_TRAIN = {"oschersleben", "reinvent2018", "reinvent2018_2020"}
# Not in either split: an open route racekit closes with a made-up U-turn (its lap is not DeepRacer's).
LEFT_OUT = {"straight_track"}
# family -> (track type, layouts per block: one of them goes to the test split)
FAMILIES = {"tum": ("tum", 4), "deepracer": ("deepracer", 5)}


def family_tracks(kind: str) -> dict[str, Track]:
    """Every shipped track option of type ``kind``, built."""
    names = sorted(p.stem for p in (CONF / "track").glob("*.yaml") if yaml.safe_load(p.read_text()).get("type") == kind)
    names = [n for n in names if n not in LEFT_OUT]
    tracks: dict[str, Track] = {}
    for i in range(0, len(names), 16):
        spec = load_spec(["experiment=thesis_formulation", f"track=[{','.join(names[i : i + 16])}]"])
        tracks.update({name: build_track(alone) for name, alone in spec.per_track()})
    return tracks


def split(tracks: dict[str, Track], block: int, seed: int) -> tuple[list[str], list[str], list[list[str]]]:
    """(train, test, layouts): one layout per ``block`` neighbours by length to test, seeded."""
    groups = layouts(tracks)
    by_length = sorted(groups, key=lambda g: float(np.mean([tracks[n].length for n in g])))
    rng = np.random.default_rng(seed)
    test: list[str] = []
    for start in range(0, len(by_length), block):
        candidates = [g for g in by_length[start : start + block] if not FORCED_TRAIN & set(g)]
        if candidates:
            test += candidates[int(rng.integers(len(candidates)))]
    train = sorted(n for n in tracks if n not in test)
    return train, sorted(test), groups


def _stats(tracks: dict[str, Track], names: list[str]) -> str:
    lengths = np.array([tracks[n].length for n in names])
    curv = np.array([np.mean(np.abs(tracks[n].curvature)) * tracks[n].length for n in names])
    return (
        f"{len(names)} tracks, length median {np.median(lengths):.1f} m (range {lengths.min():.1f}-"
        f"{lengths.max():.1f}), mean |curvature| x length median {np.median(curv):.1f}"
    )


def write_set(name: str, tracks: list[str], comment: str) -> None:
    """``racekit/conf/track_set/<name>.yaml``."""
    fields = {"name": name, "tracks": tracks, "draw": "uniform", "width_scales": [], "width_wave_m": None}
    body = yaml.safe_dump(fields, sort_keys=False, width=118)
    (CONF / "track_set" / f"{name}.yaml").write_text(f"# {comment}\n# Written by benchmarks/track_splits.py.\n{body}")


def main() -> int:
    for family, (kind, block) in FAMILIES.items():
        tracks = family_tracks(kind)
        train, test, groups = split(tracks, block, SEED)
        print(f"{family}: {len(tracks)} tracks in {len(groups)} layouts")
        print(f"  train: {_stats(tracks, train)}")
        print(f"  test:  {_stats(tracks, test)}")
        print(f"  test layouts: {[g for g in groups if set(g) <= set(test)]}")
        what = "TUM circuits" if family == "tum" else "DeepRacer routes"
        write_set(f"{family}_train", train, f"Training split of the shipped {what} (docs/multitrack.md).")
        write_set(f"{family}_test", test, f"Test split of the shipped {what}: no layout of it is in {family}_train.")
        if family == "deepracer":
            season = sorted(n for n in tracks if n.startswith("2022_") or n.endswith("2022") or "2022_" in n)
            print(f"  deepracer_2022: {_stats(tracks, season)}")
            write_set(
                "deepracer_2022", season,
                "The 2022 season's DeepRacer routes (both splits: an evaluation set, not a training one).",
            )  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
