# @package _global_
# Example 4 of "Samples of Reward Functions for AWS DeepRacer" (2021): the re:Invent 2018 track as the console
# had it then (71 waypoints: track=reinvent2018_2020), continuous steering -30..30 deg, speed 1.1-2.0 m/s, PPO.
# Article hyperparameters: epochs 4, discount 0.88, Huber, 18 episodes per iteration, the rest default (batch 64, learning rate 0.0003, entropy 0.01).
# racekit mapping (racekit_deepracer.importer): n_steps = 18 episodes x one lap at the middle of the speed range
# at 15 Hz = 3096; no gradient clipping (max_grad_norm 1e9); Huber loss is not in SB3 (MSE kept). Budget: 1.67 h of
# console training at 15 steps/s = 90000 steps. racekit's LiDAR observation (observation=deepracer_camera: DeepRacer's camera).
defaults:
  - override /track: reinvent2018_2020
  - override /vehicle: deepracer
  - override /observation: deepracer
  - override /action: deepracer_continuous
  - override /reward: deepracer_ex4
  - override /termination: deepracer
  - override /curriculum: deepracer
  - override /algo: ppo

name: deepracer_ex4
env:
  action_hz: 15.0
action:
  steering_low: -30.0
  steering_high: 30.0
  speed_low: 1.1
  speed_high: 2.0
curriculum:
  stages:
    - {fraction: 1.0, steps: 90000}
algo:
  learning_rate: 0.0003
  batch_size: 64
  n_epochs: 4
  gamma: 0.88
  ent_coef: 0.01
  n_steps: 3096
  gae_lambda: 0.95
  clip_range: 0.2
  max_grad_norm: 1.0e9
reward:
  episodes_per_iteration: 18  # the sim trace's iterations: hyperparameters.json's num_episodes_between_training
