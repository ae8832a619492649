# @package _global_
# AWS example 1 (experiment=deepracer_ex1) seen through DeepRacer's front camera (observation=deepracer_camera:
# 160 x 120 grayscale, docs/camera.md), fast enough to train on a laptop core. SB3's NatureCNN with DeepRacer's ten
# epochs spends ~25 ms of a core per env step: one car trained at 2.4x DeepRacer's real time (15 steps/s). The
# compact CNN (racekit/components/cnn.py: a 2x pool, two convolutions, ~20x fewer multiply-adds) and 3 epochs
# (the console's lowest setting) train at ~20x (`racekit bench camera`), and lapped re:Invent 2018 after 18,000
# steps, 83 s of wall time beside other work (docs/camera.md, "Training speed").
defaults:
  - deepracer_ex1
  - override /observation: deepracer_camera

name: deepracer_camera
algo:
  n_epochs: 3
  policy_kwargs: {cnn: compact}
