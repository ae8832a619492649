# @package _global_
# experiment=racing_batched for the DeepRacer car on re:Invent 2018 (the article's track): the same learner and plan
# starts, rescaled to a 1/18 car on a 17.7 m lap. At the ETK 800's scale (5 Hz, 20 m of road ahead at least, 0.1 per
# metre) the car moved 0.8 m per action on a 1.07 m road and saw one bend ahead as a single point: 1.25 of T_ref
# after 900 s. Here it acts at DeepRacer's own 15 Hz, sees 1.5 s (at least 2 m) of road ahead, and its return keeps
# the oval's proportions (about 70 for a lap's progress, a finishing bonus of ~40 at the limit's speed): 1.050 after
# 900 s (one seed), 1.039 after 1800 s (median of 3). The runs: docs/results/learning/2026-12-17-deepracer.md.
# With plan starts clipped to the road (2026-12-18): 1.052 after its 15M steps, 11 min (2026-12-18-deepracer-clip/).
defaults:
  - racing_batched
  - override /vehicle: deepracer
  - override /track: reinvent2018
  # racing_batched's price on steering swings (reward=racing_smooth) is not measured on this car: its results above
  # are without it.
  - override /reward: racing

name: racing_deepracer
env:
  action_hz: 15.0
observation:
  track_ahead: {min_m: 2.0, horizon_s: 1.5}
reward:
  progress: {per_metre: 4.0}
  finish: {per_mps: 10.0}
