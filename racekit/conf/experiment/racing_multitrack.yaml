# @package _global_
# experiment=racing_batched on a set of circuits: PPO on 128 ETK 800s over the training split of the shipped TUM
# circuits (track_set=tum_train: 15 circuits of 2.3-5.5 km; the 5 of track_set=tum_test are never trained on), each
# car on its own circuit, drawing its next one when an episode ends. The stage is long enough for a 2 h wall budget
# (budget.wall_s decides). Each selection drives one lap on each of 4 training circuits (eval.select_tracks) and
# keeps the model with the best median ratio; the evaluation at the end drives every training circuit.
# Evaluate it on the unseen circuits: racekit evaluate RUN_DIR track_set=tum_test (docs/multitrack.md). The first
# run solves each circuit's limit (minutes each, cached): the plan starts and T_ref need it. Solve them beforehand,
# two at a time: racekit optimal track_set=tum_train check_mesh=false jobs=2.
defaults:
  - racing_batched
  - override /track_set: tum_train

name: racing_multitrack
curriculum:
  stages:
    - {fraction: 1.0, steps: 150000000}
eval:
  select_every_steps: 1000000  # four circuit laps every ~1 min of training
  select_tracks: 4
