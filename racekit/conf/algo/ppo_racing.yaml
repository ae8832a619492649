# PPO for the racing formulation on 128-256 cars (experiment=racing_batched): short rollouts of every car, large
# minibatches, few epochs, as used with massively parallel simulators. With the compiled batched step the simulator
# is no longer the bottleneck: 128 cars make ~16,000 env steps/s on one core of the project's machine, where SAC's
# gradient steps hold it to ~300. Choices and the ablations behind them: docs/results/learning/.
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
