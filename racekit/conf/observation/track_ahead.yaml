# The road ahead and the car on it: the centre line's curvature and the road's widths at 10 points over the next
# 3 s at the current speed (at least 20 m), the car's offset and heading from the centre line, its body-frame
# velocities and yaw rate (elevation ahead where the track has it); plus speed and the driver's last inputs.
# Values scaled to about [-1, 1] (normalize: false = raw SI).
track_ahead:
  type: track_ahead
  points: 10
  horizon_m: 0.0
  horizon_s: 3.0
  min_m: 20.0
  widths: true
  elevation: auto
  smooth_m: null
  scale_m: null
  normalize: true
speed: {type: speed}
electrics: {type: electrics, fields: [throttle, brake, steering]}
