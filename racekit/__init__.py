"""racekit: declarative experiments for training RL race-car agents.

``gymnasium.make("racekit/Race-v0", overrides=["track=oval"])`` builds the same environment ``racekit train``
trains on, composed from the same config groups.
"""

from __future__ import annotations

import os

# numba's parallel kernels run on GNU OpenMP here, whose threads spin at every barrier by default: beside a busy
# neighbour (a sweep's other member) a spinning thread holds a core the late thread needs. Passive waiting sleeps
# instead: 256 cars in RaceVecEnv beside one busy process, 57k car-steps/s against 28k spinning; with no busy
# neighbour 80k against 86k (docs/results/2026-12-17-threads.md). Set before libgomp loads; the user's setting wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import gymnasium

__version__ = "0.1.0"

if "racekit/Race-v0" not in gymnasium.registry:
    gymnasium.register(id="racekit/Race-v0", entry_point="racekit.envs.race_env:RaceEnv")

from racekit import _moved

_moved.install()
