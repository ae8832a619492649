# PPO (stable-baselines3 defaults); pair it with n_envs=16..256 on the batched backend.
type: ppo
policy: MlpPolicy
learning_rate: 0.0003
n_steps: 2048
batch_size: 64
n_epochs: 10
gamma: 0.99
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
normalize_advantage: true
policy_kwargs: {net_arch: [64, 64], activation: tanh, cnn: null}
