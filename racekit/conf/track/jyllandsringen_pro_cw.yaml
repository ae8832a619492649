# AWS DeepRacer route jyllandsringen_pro_cw (62.13 m, 1.07 m wide, clockwise), Apache-2.0.
type: deepracer
route: jyllandsringen_pro_cw
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
