# @package _global_
# The racing formulation learned by SAC, the design card's learner (experiment=racing_batched, the default, learns
# it with PPO on 128 cars: faster on 2 cores). SAC sees the road ahead (the centre line's curvature and the road's
# widths over the next 3 s), starts its episodes on the physical limit's plan at 70-100 % of the plan's speed (a
# tenth from rest at the start line, as the evaluation lap), commands steering angle and pedals at 5 Hz, and is paid
# for metres of centre line with a time cost, a finishing bonus that grows with the average speed, and a kinetic-
# energy price for leaving the road. Eight cars feed each pair of gradient steps (a quarter of a gradient step per
# transition), which learned faster per second of wall time than one car per gradient step (SB3's default) or 16.
# Every choice and the ablation behind it: docs/results/learning/2026-12-17-ablations.md.
defaults:
  - override /observation: track_ahead
  - override /action: direct
  - override /reward: racing
  - override /termination: racing
  - override /curriculum: racing
  - override /algo: sac_racing

name: racing
n_envs: 8
env:
  action_hz: 5.0
eval:
  select_every_steps: 5000
