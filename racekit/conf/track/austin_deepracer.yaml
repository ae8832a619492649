# AWS DeepRacer route Austin (59.35 m, 1.43 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: Austin
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
