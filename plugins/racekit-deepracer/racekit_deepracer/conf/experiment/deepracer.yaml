# @package _global_
# The DeepRacer console's setup on its own: the DeepRacer car at 15 Hz on re:Invent 2018, its observation, the
# continuous action space, DeepRacer's reset rules and PPO on one car (a DeepRacer worker), with AWS's first example
# reward (reward=deepracer reward.file=PATH for your own). The base of `racekit-deepracer train` and of any
# DeepRacer reward function run, whatever racekit's own default experiment is.
defaults:
  - override /track: reinvent2018
  - override /vehicle: deepracer
  - override /observation: deepracer
  - override /action: deepracer_continuous
  - override /reward: deepracer_centerline
  - override /termination: deepracer
  - override /curriculum: deepracer
  - override /algo: ppo

name: deepracer
env:
  action_hz: 15.0
