# @package _global_
# The racing formulation: the best pure-RL preset measured so far (no demonstrations). SAC sees the road ahead
# (curvature and widths over the next 3 s), starts its episodes on the physical limit's plan at 70-100 % of the
# plan's speed (a tenth from rest at the start line, as the evaluation lap), and is paid for metres of centre line
# with a time cost, a finishing bonus that grows with the average speed, and a kinetic-energy price for leaving
# the road. Every choice and the ablation behind it: docs/results/learning/README.md.
defaults:
  - override /observation: track_ahead
  - override /action: direct
  - override /reward: racing
  - override /termination: racing
  - override /curriculum: racing
  - override /algo: sac

name: racing
env:
  action_hz: 5.0
algo:
  policy_kwargs: {net_arch: [128, 128], activation: relu}
