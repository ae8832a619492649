"""racekit's Hydra config groups (a package, so ``pkg://racekit.conf`` works from an installed wheel)."""
