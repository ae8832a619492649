# The thesis's action space: Box(2) in [-1, 1], throttle (negative = brake) and steering rate x0.2 per step.
type: throttle_steer_rate
steer_rate_per_step: 0.2
