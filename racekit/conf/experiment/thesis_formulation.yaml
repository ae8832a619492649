# @package _global_
# The thesis's formulation (its LiDAR + state observation, steering-rate action, speed^2 reward and terminations,
# SAC at 5 Hz) on the two-stage `quick` schedule of the default track: `racekit train`'s default until 2026-12-17,
# and the learning benchmark's reference curve. `experiment=thesis` is the thesis's whole pipeline.
defaults:
  - override /observation: lidar_state
  - override /action: steer_rate
  - override /reward: speed2_steer_crash
  - override /termination: default
  - override /curriculum: quick
  - override /algo: sac

name: thesis_formulation
