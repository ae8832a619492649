# AWS DeepRacer route Albert (51.39 m, 1.07 m wide, clockwise), Apache-2.0.
type: deepracer
route: Albert
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
