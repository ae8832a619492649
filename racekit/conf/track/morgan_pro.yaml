# AWS DeepRacer route morgan_pro (59.27 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: morgan_pro
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
