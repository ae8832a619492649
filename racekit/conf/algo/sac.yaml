# Soft Actor-Critic (stable-baselines3 defaults; the thesis: MlpPolicy, learning_starts=100, seed 42).
type: sac
policy: MlpPolicy
learning_rate: 0.0003
buffer_size: 1000000
learning_starts: 100
batch_size: 256
tau: 0.005
gamma: 0.99
train_freq: 1
gradient_steps: 1
n_step: 1
ent_coef: auto
target_entropy: auto
target_update_interval: 1
use_sde: false
policy_kwargs: {net_arch: [256, 256], activation: relu, cnn: null}
