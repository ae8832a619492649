# @package _global_
# Example 2 of "Samples of Reward Functions for AWS DeepRacer" (2021): the re:Invent 2018 track as the console
# had it then (71 waypoints: track=reinvent2018_2020), continuous steering -30..30 deg, speed 1.0-2.2 m/s, PPO.
# Article hyperparameters: epochs 6, Huber, learning rate 0.0003, 16 episodes per iteration, the rest default (batch 64, entropy 0.01, discount 0.999).
# racekit mapping (racekit_deepracer.importer): n_steps = 16 episodes x one lap at the middle of the speed range
# at 15 Hz = 2656; no gradient clipping (max_grad_norm 1e9); Huber loss is not in SB3 (MSE kept). Budget: 1 h of
# console training at 15 steps/s = 54000 steps. racekit's LiDAR observation (observation=deepracer_camera: DeepRacer's camera).
defaults:
  - override /track: reinvent2018_2020
  - override /vehicle: deepracer
  - override /observation: deepracer
  - override /action: deepracer_continuous
  - override /reward: deepracer_ex2
  - override /termination: deepracer
  - override /curriculum: deepracer
  - override /algo: ppo

name: deepracer_ex2
env:
  action_hz: 15.0
action:
  steering_low: -30.0
  steering_high: 30.0
  speed_low: 1.0
  speed_high: 2.2
curriculum:
  stages:
    - {fraction: 1.0, steps: 54000}
algo:
  learning_rate: 0.0003
  batch_size: 64
  n_epochs: 6
  gamma: 0.999
  ent_coef: 0.01
  n_steps: 2656
  gae_lambda: 0.95
  clip_range: 0.2
  max_grad_norm: 1.0e9
reward:
  episodes_per_iteration: 16  # the sim trace's iterations: hyperparameters.json's num_episodes_between_training
