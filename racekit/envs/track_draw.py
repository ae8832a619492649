"""Which track of a set a car drives next (``track_set.draw``), and what a set cannot drive yet.

A car of a track set's batch draws its track at every episode start, with the env's random generator (so a seed
reproduces the draws), from probabilities ``p_k = w_k / sum(w)`` over the set's tracks ``k``:

- ``uniform``: ``w_k = 1``.
- ``length``: ``w_k = L_k``, the track's lap length: every metre of the set is driven about as often.
- ``hardness``: ``w_k = max(1 - c_k, HARDNESS_FLOOR)``, where ``c_k`` is the recent completion on track ``k``: an
  exponential average over the episodes that ended there, ``c_k <- c_k + (c - c_k) / HARDNESS_MEMORY``, of each
  episode's share of its target distance driven, ``c = clip(distance / target_distance, 0, 1)`` (1: the stage's
  lap fraction was completed). A track nobody has finished yet starts at ``c_k = 0``, the hardest; the floor keeps
  a track the policy has mastered from starving (it is still drawn at least ``HARDNESS_FLOOR / sum(w)`` of the time).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from racekit.core.errors import ConfigError
from racekit.core.spec import ExperimentSpec

#: ``hardness``: the smallest weight of a track, however well it is driven.
HARDNESS_FLOOR = 0.1
#: ``hardness``: episodes over which the recent completion of a track averages (the exponential average's span).
HARDNESS_MEMORY = 20.0

Draw = Literal["uniform", "length", "hardness"]


class TrackDraw:
    """The draw of a set's tracks at episode starts, and the per-track record ``hardness`` weighs by.

    Args:
        draw: ``uniform``, ``length`` or ``hardness`` (see the module's docstring for the formulas).
        lengths: ``(T,)`` each track's lap length, m.
    """

    def __init__(self, draw: Draw, lengths: np.ndarray) -> None:
        self.draw = draw
        self.lengths = np.asarray(lengths, dtype=np.float64)
        #: ``(T,)`` the recent completion of each track (``hardness``'s ``c_k``), 0 before any episode ended there.
        self.completion = np.zeros(self.lengths.shape[0])
        #: ``(T,)`` episodes ended on each track so far.
        self.episodes = np.zeros(self.lengths.shape[0], dtype=np.int64)
        self._cdf: np.ndarray | None = None  # the cumulative probabilities, until the weights move

    def probabilities(self) -> np.ndarray:
        """``(T,)`` the probability of each track at the next draw."""
        if self.draw == "length":
            weights = self.lengths
        elif self.draw == "hardness":
            weights = np.maximum(1.0 - self.completion, HARDNESS_FLOOR)
        else:
            weights = np.ones_like(self.lengths)
        return np.asarray(weights / weights.sum())

    def sample(self, rng: np.random.Generator, k: int) -> np.ndarray:
        """``(k,)`` int64 tracks for ``k`` episode starts: one uniform draw each, looked up in the cumulative
        probabilities (as ``rng.choice(T, k, p=...)`` draws them, without its per-call checks)."""
        if self._cdf is None:
            cdf = np.cumsum(self.probabilities())
            self._cdf = cdf / cdf[-1]
        return np.searchsorted(self._cdf, rng.random(k), side="right").astype(np.int64)

    def record(self, tracks: np.ndarray, shares: np.ndarray) -> None:
        """Episodes ended on ``tracks`` having driven ``shares`` of their target distance (clipped to 0..1)."""
        for k, share in zip(np.asarray(tracks).tolist(), np.clip(shares, 0.0, 1.0).tolist(), strict=True):
            self.completion[k] += (share - self.completion[k]) / HARDNESS_MEMORY
            self.episodes[k] += 1
        if self.draw == "hardness":
            self._cdf = None  # the weights moved


def check_set_support(spec: ExperimentSpec, sources: dict[str, str]) -> None:
    """Refuse what a track set's batch cannot drive yet, naming the key (exit 2).

    Args:
        spec: the experiment, with a track set of two tracks or more.
        sources: each configured component's key (``reward.speed``) -> where its type was registered (``racekit``
            or a plugin's name): a plugin's component reads ``world.track``, the set's first track only.
    """
    tracks = ", ".join(spec.track_set.tracks)
    problems: list[str] = []
    if spec.objects.enabled:
        problems.append("objects: obstacles and bot cars are laid out on one track; drop objects=")
    if spec.backend.type != "simple2d":
        problems.append(f"backend: {spec.backend.type} builds one track's world; a track set runs on backend=simple2d")
    for key, source in sources.items():
        if source != "racekit":
            problems.append(f"{key}: {source}'s component reads one track (world.track); a track set runs built-ins")
    for name, component in spec.observation.items():
        if component.type == "camera":
            problems.append(f"observation.{name}: the camera renders one track's texture")
    if problems:
        raise ConfigError(f"track set [{tracks}]: not supported yet with several tracks:\n" + "\n".join(problems))
