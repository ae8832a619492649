# AWS DeepRacer route hamption_open (45.93 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: hamption_open
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
