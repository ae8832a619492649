# Box(2) in [-1, 1]: throttle (negative = brake) and steering angle as a fraction of full lock.
type: throttle_steer
