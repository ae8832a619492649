# AWS DeepRacer route Belille (60.06 m, 1.07 m wide, clockwise), Apache-2.0.
type: deepracer
route: Belille
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
