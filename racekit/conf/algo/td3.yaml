# TD3 (stable-baselines3 defaults) with Gaussian exploration noise.
type: td3
policy: MlpPolicy
learning_rate: 0.001
buffer_size: 1000000
learning_starts: 100
batch_size: 256
tau: 0.005
gamma: 0.99
train_freq: 1
gradient_steps: 1
n_step: 1
policy_delay: 2
target_policy_noise: 0.2
target_noise_clip: 0.5
action_noise_std: 0.1
policy_kwargs: {net_arch: [400, 300], activation: relu, cnn: null}
