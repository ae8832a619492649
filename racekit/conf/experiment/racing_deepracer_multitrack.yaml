# @package _global_
# experiment=racing_deepracer on a set of routes: PPO on 128 DeepRacer cars over the training split of the shipped
# DeepRacer routes (track_set=deepracer_train: 99 routes of 30 layouts, every variant of a layout on one side; the
# 23 routes of track_set=deepracer_test are never trained on), each car on its own route, drawing its next one when
# an episode ends. The stage is long enough for a 1 h wall budget (budget.wall_s decides). Each selection drives
# one lap on each of 6 training routes (eval.select_tracks) and keeps the model with the best median ratio.
# Evaluate it on the unseen routes: racekit evaluate RUN_DIR track_set=deepracer_test (docs/multitrack.md).
# reward=racing_smooth (the default's price on steering swings, scaled as progress is: 8.0 per metre): without it the
# policies sawed at the wheel, 3-10 reversals a second, growing on a long straight until the car left the road;
# with it 1.2-4.1, and the 1 h benchmark's medians a little better (unseen 1.110 against 1.116, 47 of 69 unseen laps
# against 45): docs/results/learning/2026-12-18-deepracer-multitrack-clip/.
defaults:
  - racing_deepracer
  - override /track_set: deepracer_train
  - override /reward: racing_smooth

name: racing_deepracer_multitrack
curriculum:
  stages:
    - {fraction: 1.0, steps: 80000000}
reward:
  steering: {per_metre: 8.0}  # racing_deepracer's progress is 40x racing's per metre; the price keeps its 2:1
eval:
  select_every_steps: 500000
  select_tracks: 6
