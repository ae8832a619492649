# AWS DeepRacer route penbay_open (68.68 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: penbay_open
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
