# AWS DeepRacer route 2022_march_pro (76.76 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: 2022_march_pro
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
