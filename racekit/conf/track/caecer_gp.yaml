# AWS DeepRacer route caecer_gp (73.16 m, 1.08 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: caecer_gp
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
