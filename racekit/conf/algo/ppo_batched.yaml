# PPO sized for many cars at once (n_envs=64..256): short rollouts, large minibatches, few epochs, as used with
# massively parallel simulators; with the batched backend the simulator is no longer the bottleneck.
type: ppo
policy: MlpPolicy
learning_rate: 0.0003
n_steps: 128
batch_size: 4096
n_epochs: 5
gamma: 0.99
gae_lambda: 0.95
clip_range: 0.2
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
normalize_advantage: true
policy_kwargs: {net_arch: [64, 64], activation: tanh, cnn: null}
