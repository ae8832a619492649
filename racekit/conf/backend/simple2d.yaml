# The built-in 2D dynamic single-track model: N cars per call, nothing else to install.
type: simple2d
dt: 0.01
blend_low: 1.5
blend_high: 4.0
barriers: {enabled: false, offset_m: 1.0, restitution: 0.3}
