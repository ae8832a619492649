# SAC for the racing formulation (experiment=racing): two gradient steps per vector step of 8 cars (a quarter per
# transition) and 128x128 networks, which learned faster per second of wall time than SB3's one per transition
# (docs/results/learning/2026-12-17-ablations.md), and 3-step critic targets, which carry a corner's outcome back to
# the braking point sooner (1.46 against 1.56 after 300 s on the oval); otherwise SB3's defaults.
type: sac
policy: MlpPolicy
learning_rate: 0.0003
buffer_size: 1000000
learning_starts: 100
batch_size: 256
tau: 0.005
gamma: 0.99
train_freq: 1
gradient_steps: 2
n_step: 3
ent_coef: auto
target_entropy: auto
target_update_interval: 1
use_sde: false
policy_kwargs: {net_arch: [128, 128], activation: relu, cnn: null}
