# curriculum=racing for PPO's 128 cars (experiment=racing_batched): the same plan starts, one stage of 15M env steps
# (about 12 minutes on one core of the project's machine).
defaults:
  - racing
  - _self_

stages:
  - {fraction: 1.0, steps: 15000000}
