# CrossQ in JAX (sbx, optional extra racekit[sbx]): SAC without target networks, batch renormalisation in the
# critic (Bhatt et al., ICLR 2024); sbx's defaults.
type: sbx_crossq
policy: MlpPolicy
learning_rate: 0.001
buffer_size: 1000000
learning_starts: 100
batch_size: 256
gamma: 0.99
train_freq: 1
gradient_steps: 1
n_step: 1
ent_coef: auto
target_entropy: auto
policy_delay: 3
policy_kwargs: {net_arch: [256, 256], activation: relu}
