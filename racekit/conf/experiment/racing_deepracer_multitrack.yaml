# @package _global_
# experiment=racing_deepracer on a set of routes: PPO on 128 DeepRacer cars over the training split of the shipped
# DeepRacer routes (track_set=deepracer_train: 99 routes of 30 layouts, every variant of a layout on one side; the
# 23 routes of track_set=deepracer_test are never trained on), each car on its own route, drawing its next one when
# an episode ends. The stage is long enough for a 1 h wall budget (budget.wall_s decides). Each selection drives
# one lap on each of 6 training routes (eval.select_tracks) and keeps the model with the best median ratio.
# Evaluate it on the unseen routes: racekit evaluate RUN_DIR track_set=deepracer_test (docs/multitrack.md).
defaults:
  - racing_deepracer
  - override /track_set: deepracer_train

name: racing_deepracer_multitrack
curriculum:
  stages:
    - {fraction: 1.0, steps: 80000000}
eval:
  select_every_steps: 500000
  select_tracks: 6
