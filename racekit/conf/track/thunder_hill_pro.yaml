# AWS DeepRacer route thunder_hill_pro (59.15 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: thunder_hill_pro
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
