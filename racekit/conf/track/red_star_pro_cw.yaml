# AWS DeepRacer route red_star_pro_cw (68.85 m, 1.07 m wide, clockwise), Apache-2.0.
type: deepracer
route: red_star_pro_cw
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
