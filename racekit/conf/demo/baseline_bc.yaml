# Demonstrations as a behaviour-cloning warm start, for any learner (the only way they reach PPO,
# experiment=racing_batched): the classical baseline (LQR on the limit's replay plan, ~1.01 x T_ref) drives 2 laps
# from rest and 30 episodes from the training's own random starts (on the plan, off its line and speed), and the
# new policy is fitted to its actions (an actor-critic's value to its returns) before training starts. Not pure RL:
# summaries and the learning benchmark say so.
source: baseline
laps: 2
flying_laps: 0
random_laps: 30
share: 0.0
bc_steps: 1000
dagger_rounds: 4
