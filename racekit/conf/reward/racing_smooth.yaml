# reward=racing and a price on steering swings per metre driven (steering_change: -0.2 x rate^2 per metre, rate the
# change of steering between actions as a share of the lock-to-lock range). Without it PPO's policies learned to saw
# at the wheel between actions, +-15 deg at 160 km/h, scrubbing speed on every straight; priced per metre, neither
# stopping nor driving slower makes it cheaper. docs/results/learning/2026-12-18-steering/.
defaults:
  - racing
  - _self_

steering: {type: steering_change, weight: 1.0, per_metre: 0.2}
