# Box(2) in [-1, 1]: throttle (negative = brake) and lateral acceleration as a share of the tyres' grip at the
# current speed (full scale: the cornering limit, steered kinematically; full lock below 1 m/s).
type: throttle_grip
grip_share: 1.0
min_speed_mps: 1.0
