# @package _global_
# The racing formulation (experiment=racing: the road ahead, plan starts, progress with a time cost) learned by PPO
# on 128 cars at once instead of SAC on 8.
defaults:
  - racing
  - override /algo: ppo_racing

name: racing_batched
n_envs: 128
eval:
  select_every_steps: 200000
