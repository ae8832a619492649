# AWS DeepRacer route Aragon (59.92 m, 1.07 m wide, clockwise), Apache-2.0.
type: deepracer
route: Aragon
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
