# @package _global_
# DeepRacer's object-avoidance race on re:Invent 2018 (track=reinvent2018, the 119-waypoint route of today's
# simulator): 6 boxes evenly spaced from 2 % of the lap, alternately in the inner and outer lane (DeepRacer for
# Cloud's template-run.env; objects.obstacles.randomize=true moves them every episode), AWS's example-4 reward
# function, continuous steering -30..30 deg and speed 1-2 m/s (DeepRacer for Cloud's model_metadata_cont.json),
# PPO with its hyperparameters.json (batch 64, 5 epochs, discount 0.99, entropy 0.01, lr 0.0003; Huber not in SB3).
# n_steps = 20 episodes x one lap at 1.5 m/s at 15 Hz = 3540. Budget: 1 h of console training at 15 steps/s.
# A crash (a corner of the car inside a box) ends the episode, as DeepRacer's does. The policy sees racekit's
# LiDAR, which sees the boxes (observation=deepracer_camera: DeepRacer's camera, which sees them too).
defaults:
  - override /track: reinvent2018
  - override /vehicle: deepracer
  - override /observation: deepracer
  - override /action: deepracer_continuous
  - override /reward: deepracer_object_avoidance
  - override /termination: deepracer
  - override /curriculum: deepracer
  - override /algo: ppo
  - override /objects: deepracer_boxes

name: deepracer_object_avoidance
env:
  action_hz: 15.0
action:
  steering_low: -30.0
  steering_high: 30.0
  speed_low: 1.0
  speed_high: 2.0
curriculum:
  stages:
    - {fraction: 1.0, steps: 54000}
algo:
  learning_rate: 0.0003
  batch_size: 64
  n_epochs: 5
  gamma: 0.99
  ent_coef: 0.01
  n_steps: 3540
  gae_lambda: 0.95
  clip_range: 0.2
  max_grad_norm: 1.0e9
