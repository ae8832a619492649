# @package _global_
# The racing formulation (experiment=racing: the road ahead, starts on the limit's plan, progress with a time cost)
# learned by PPO on 128 cars at once instead of SAC on 8: the compiled batched step makes ~20,000 env steps/s on one
# core, where SAC's gradient steps hold a run to ~300, and PPO turns that throughput into laps: 1.23 of T_ref after
# 300 s on the oval against SAC's 1.46, 1.08 after 840 s. The ablations: docs/results/learning/2026-12-17-batched.md.
# reward=racing_smooth: racing's terms and a price on steering swings per metre. Without it the policy learned to
# saw at the wheel between actions, +-15 deg at 160 km/h, scrubbing speed on every straight. With it: 1.069 on the
# oval after 15M steps against 1.089 (3 seeds each), 1.197 on Spielberg after 20 minutes against 1.240 and 1.068
# after 2 hours against 1.123; priced per step instead, the cars learned to stall.
# docs/results/learning/2026-12-18-steering/ and 2026-12-18-spielberg-smooth/.
defaults:
  - racing
  - override /algo: ppo_racing
  - override /curriculum: racing_batched
  - override /reward: racing_smooth

name: racing_batched
n_envs: 128
eval:
  select_every_steps: 200000  # a selection lap every ~10 s of training
checkpoint:
  every_steps: 1000000  # a resumable checkpoint every ~50 s, not every half second
