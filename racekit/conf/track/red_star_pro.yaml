# AWS DeepRacer route red_star_pro (68.90 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: red_star_pro
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
