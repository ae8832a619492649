# AWS DeepRacer route July_2020 (59.91 m, 0.91 m wide, clockwise), Apache-2.0.
type: deepracer
route: July_2020
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
