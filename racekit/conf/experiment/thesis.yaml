# @package _global_
# The thesis's pipeline: SAC, LiDAR + state observation, speed^2 reward, 8-stage curriculum, 5 Hz actions, ETK 800.
# The BeamNG West Coast USA circuit is not available; a real circuit of similar length and character stands in.
defaults:
  - override /track: spielberg
  - override /vehicle: etk800
  - override /observation: thesis
  - override /action: thesis
  - override /reward: thesis_speed2
  - override /termination: thesis
  - override /curriculum: stages8
  - override /algo: sac

name: thesis
seed: 42
env:
  action_hz: 5.0
