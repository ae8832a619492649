# AWS DeepRacer route 2022_july_pro_cw (57.86 m, 1.07 m wide, clockwise), Apache-2.0.
type: deepracer
route: 2022_july_pro_cw
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
