# @package _global_
# Example 3 of "Samples of Reward Functions for AWS DeepRacer" (2021): the re:Invent 2018 track as the console
# had it then (71 waypoints: track=reinvent2018_2020), continuous steering -30..30 deg, speed 0.5-3.5 m/s, PPO.
# Article hyperparameters: not given: the console defaults (batch 64, epochs 10, learning rate 0.0003, entropy 0.01, discount 0.999, 20 episodes per iteration).
# racekit mapping (racekit_deepracer.importer): n_steps = 20 episodes x one lap at the middle of the speed range
# at 15 Hz = 2660; no gradient clipping (max_grad_norm 1e9); Huber loss is not in SB3 (MSE kept). Budget: 3 h of
# console training at 15 steps/s = 162000 steps. racekit's LiDAR observation (observation=deepracer_camera: DeepRacer's camera).
defaults:
  - override /track: reinvent2018_2020
  - override /vehicle: deepracer
  - override /observation: deepracer
  - override /action: deepracer_continuous
  - override /reward: deepracer_ex3
  - override /termination: deepracer
  - override /curriculum: deepracer
  - override /algo: ppo

name: deepracer_ex3
env:
  action_hz: 15.0
action:
  steering_low: -30.0
  steering_high: 30.0
  speed_low: 0.5
  speed_high: 3.5
curriculum:
  stages:
    - {fraction: 1.0, steps: 162000}
algo:
  learning_rate: 0.0003
  batch_size: 64
  n_epochs: 10
  gamma: 0.999
  ent_coef: 0.01
  n_steps: 2660
  gae_lambda: 0.95
  clip_range: 0.2
  max_grad_norm: 1.0e9
