# racekit's primary config: `racekit train` composes this with the groups below and your overrides. The groups
# below are the base every preset starts from (the thesis's formulation); the default preset, experiment=racing_batched
# (the racing formulation, PPO on 128 cars), is the fastest pure-RL agent measured (docs/results/learning/).
# `experiment=thesis_formulation` is the thesis's formulation alone (the default until 2026-12-17).
defaults:
  - backend: simple2d
  - track: oval
  - vehicle: etk800
  - observation: lidar_state
  - action: steer_rate
  - reward: speed2_steer_crash
  - termination: default
  - curriculum: quick
  - algo: sac
  - demo: none
  - objects: none
  - track_set: none
  - _self_
  # after _self_: an experiment preset's values (name, n_envs, ...) override this file's defaults
  - experiment: racing_batched

name: default
# reference results `racekit report` sets beside this run's (racekit/data/NAME.yaml, package:path or a path)
references: []
seed: 42
n_envs: 1
device: cpu
resume: null

budget:
  steps: null
  wall_s: null  # stop training after this many seconds (the learning benchmark's budget)

env:
  action_hz: 5.0

eval:
  episodes: 1
  deterministic: true
  select_every_steps: 2000  # keep the model that drives the best evaluation lap (whole-lap stages); null: off
  select_tracks: 4  # on a track set: the tracks each selection drives at once (spread over the set), or all

checkpoint:
  every_steps: 10000

threads:
  torch: 1      # torch's threads: small MLPs gain nothing from more, and stall when a neighbour holds a core
  numba: null   # the simulator's parallel kernels: all cores for n_envs >= 64, else 1 (sweeps side by side: 1)

log:
  tensorboard: true
  csv: true
  progress_bar: true

hydra:
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra:job.num}
  job:
    name: train
    chdir: false
