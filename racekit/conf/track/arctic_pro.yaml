# AWS DeepRacer route arctic_pro (59.52 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: arctic_pro
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
