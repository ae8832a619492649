# Box(2) in [-1, 1]: a bounded correction of the classical baseline's command (the LQR tracker on the T_ref plan,
# as `racekit evaluate controller=baseline` drives it): pedal axis + scale_throttle * a0, steering share of full
# lock + scale_steer * a1, clipped to action=direct's box. The observation gets the baseline's command appended.
# simple2d only (the plan is its model's). Not pure RL: the baseline drives, the policy corrects.
type: throttle_steer_residual
scale_throttle: 0.3
scale_steer: 0.1
observe_baseline: true
