# AWS DeepRacer route 2022_may_open_ccw (46.12 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: 2022_may_open_ccw
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
