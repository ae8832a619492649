# AWS DeepRacer route caecer_loop (35.09 m, 1.28 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: caecer_loop
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
