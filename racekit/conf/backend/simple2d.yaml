# The built-in 2D dynamic single-track model: N cars per call, nothing else to install.
type: simple2d
dt: 0.01
blend_low: null   # null: from dt and the tyres (1.5x the explicit-step stability speed)
blend_high: null  # null: 3x that speed
barriers: {enabled: false, offset_m: 1.0, restitution: 0.3}
