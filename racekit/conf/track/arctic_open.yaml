# AWS DeepRacer route arctic_open (42.22 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: arctic_open
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
