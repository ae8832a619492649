# @package _global_
# Example 1 of "Samples of Reward Functions for AWS DeepRacer" (2021): the re:Invent 2018 track as the console
# had it then (71 waypoints: track=reinvent2018_2020), continuous steering -30..30 deg, speed 0.5-4.0 m/s, PPO.
# Article hyperparameters: batch 128, entropy 0.01 (default), discount 'reduced' (no value given; racekit 0.99 against the console default 0.999), Huber, learning rate 0.0003 for the first hour then 0.0008 on a clone (racekit: 0.0003 throughout).
# racekit mapping (racekit_deepracer.importer): n_steps = 20 episodes x one lap at the middle of the speed range
# at 15 Hz = 2360; no gradient clipping (max_grad_norm 1e9); Huber loss is not in SB3 (MSE kept). Budget: 2 h of
# console training at 15 steps/s = 108000 steps. racekit's LiDAR observation (observation=deepracer_camera: DeepRacer's camera).
defaults:
  - override /track: reinvent2018_2020
  - override /vehicle: deepracer
  - override /observation: deepracer
  - override /action: deepracer_continuous
  - override /reward: deepracer_ex1
  - override /termination: deepracer
  - override /curriculum: deepracer
  - override /algo: ppo

name: deepracer_ex1
env:
  action_hz: 15.0
action:
  steering_low: -30.0
  steering_high: 30.0
  speed_low: 0.5
  speed_high: 4.0
curriculum:
  stages:
    - {fraction: 1.0, steps: 108000}
algo:
  learning_rate: 0.0003
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  ent_coef: 0.01
  n_steps: 2360
  gae_lambda: 0.95
  clip_range: 0.2
  max_grad_norm: 1.0e9
