# @package _global_
# Residual RL on the racing formulation (not pure RL): the classical baseline (the LQR tracker on the limit's plan,
# `racekit evaluate controller=baseline`, 1.01 of T_ref) drives, and the policy adds a bounded correction to its
# pedal and steering command (action=residual: 0.3 of the pedal axis, 0.1 of full lock), seeing the baseline's
# command in its observation. The learner is experiment=racing_batched's: PPO on 128 cars. A zero correction
# drives the baseline's lap exactly; the policy has to find what the baseline leaves on the table.
defaults:
  - racing_batched
  - override /action: residual

name: racing_residual
