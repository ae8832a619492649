"""Loading a run's models and replay buffers without running pickled code they may carry (docs/trust.md).

An SB3 ``.zip`` holds the weights (``policy.pth`` and the optimisers', which SB3 2.9 reads with
``torch.load(weights_only=True)``) and a ``data`` JSON whose non-JSON entries (``observation_space``,
``action_space``, ``policy_class``, ``lr_schedule``, ``replay_buffer_class``, ...) are cloudpickled: unpickling them
can run any code. A replay buffer is a whole pickle. So:

- a file the run's trust record holds (racekit wrote it here) or of a run the user trusts (``trust=true``) loads
  as SB3 saved it;
- any other model loads its weights and its plain JSON entries (step counts, hyperparameters), with every
  pickled entry taken from a fresh model built from the run's own validated config instead (SB3's
  ``custom_objects``, which SB3 then never unpickles);
- any other replay buffer is refused: there is no weights-only form of a pickle.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm

from racekit.components.algos import AlgoEntry
from racekit.core import trust
from racekit.core.errors import CheckpointError

# Entries SB3's data JSON may hold that racekit takes from the config, pickled or not: they decide which classes
# SB3 builds, and the config, not the file, says what the run is.
_FROM_CONFIG = ("policy_class", "policy_kwargs", "replay_buffer_class", "replay_buffer_kwargs")


def pickled_entries(path: Path) -> list[str]:
    """The keys of a model zip's ``data`` JSON that SB3 would unpickle (cloudpickle) on load."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data").decode())
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
        raise CheckpointError(f"{path}: not an SB3 model file ({type(exc).__name__}: {exc})") from None
    if not isinstance(data, dict):
        raise CheckpointError(f"{path}: not an SB3 model file (its data is not a mapping)")
    return [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]


def load_model(
    entry: AlgoEntry,
    path: Path,
    env: Any,
    device: str,
    run: Path | None = None,
    fresh: Callable[[], BaseAlgorithm] | None = None,
) -> BaseAlgorithm:
    """A saved model, or a :class:`CheckpointError` naming the file.

    Args:
        entry: the algorithm's registry entry.
        path: the model's ``.zip``.
        env: the env to attach (None: none, for prediction only).
        device: the torch device.
        run: the run directory whose trust record decides (None: the file is racekit's own, just written).
        fresh: builds a new model from the run's config, for the pickled entries of a file not trusted; without
            it such a file is refused.
    """
    custom: dict[str, Any] | None = None
    if run is not None and path.exists() and not trust.is_trusted(run, path):
        if fresh is None:
            raise CheckpointError(
                f"{path}: not written by racekit for this user (no matching hash in {run / trust.RECORD_NAME}); "
                "it is a pickle and may run code: give trust=true to load it"
            )
        model = fresh()
        keys = set(pickled_entries(path)) | set(_FROM_CONFIG)
        unknown = sorted(k for k in keys if not hasattr(model, k) and k in pickled_entries(path))
        if unknown:
            raise CheckpointError(
                f"{path}: not written by racekit for this user, and its pickled entries {', '.join(unknown)} have "
                "nothing in the config to stand for them: give trust=true to load it (it may run code)"
            )
        custom = {k: getattr(model, k) for k in keys if hasattr(model, k)}
        print(
            f"racekit: {path} was not written by racekit for this user: loading its weights only "
            f"({', '.join(sorted(custom))} from the run's config; trust=true loads it whole)",
            flush=True,
        )
    try:
        return entry.cls.load(path, env=env, device=device, custom_objects=custom)
    except ValueError as exc:
        for kind in ("observation", "action"):
            if env is not None and f"{kind.capitalize()} spaces do not match" in str(exc):
                raise CheckpointError(
                    f"{path}: the model was trained with another {kind} space than this config's "
                    f"({describe_space(getattr(env, f'{kind}_space'))}): {_use_its_own}"
                ) from None
        raise CheckpointError(f"{path}: cannot load the model ({type(exc).__name__}: {exc})") from None
    except Exception as exc:
        raise CheckpointError(f"{path}: cannot load the model ({type(exc).__name__}: {exc})") from None


_use_its_own = "resume or evaluate a run with the observation and action it trained with (its .hydra/overrides.yaml)"


def describe_space(space: Any) -> str:
    """A gymnasium space in a few words: its type and shape (or ``n``)."""
    n = getattr(space, "n", None)
    return f"{type(space).__name__}({n})" if n is not None else f"{type(space).__name__} {tuple(space.shape or ())}"


def check_spaces(model: BaseAlgorithm, env: Any) -> None:
    """Refuse to drive ``env`` with a model trained on other observation or action spaces (another LiDAR ray count,
    a discrete action space): SB3 would fail deep in ``predict`` with a traceback.

    Raises:
        CheckpointError: naming the space, the model's and this config's.
    """
    for kind in ("observation", "action"):
        ours, theirs = getattr(env, f"{kind}_space"), getattr(model, f"{kind}_space")
        if type(ours) is not type(theirs) or describe_space(ours) != describe_space(theirs):
            raise CheckpointError(
                f"the model was trained on the {kind} space {describe_space(theirs)}, this config gives "
                f"{describe_space(ours)}: {_use_its_own}"
            )


def load_replay_buffer(model: BaseAlgorithm, path: Path, run: Path) -> None:
    """Load a replay buffer (a pickle) into ``model`` if the run's record or ``trust=true`` vouches for it."""
    if not path.is_file():
        raise CheckpointError(
            f"{path}: the replay buffer models/progress.json names is missing: the run cannot go on from this "
            "checkpoint without it (restore the file)"
        )
    if not trust.is_trusted(run, path):
        raise CheckpointError(
            f"{path}: this replay buffer was not written by racekit for this user (no matching hash in "
            f"{run / trust.RECORD_NAME}: changed since, cut short, or someone else's); a buffer is a pickle and may "
            "run code: give trust=true to load it"
        )
    try:
        model.load_replay_buffer(path)  # type: ignore[attr-defined]
    except Exception as exc:
        raise CheckpointError(f"{path}: cannot load the replay buffer ({type(exc).__name__}: {exc})") from None
