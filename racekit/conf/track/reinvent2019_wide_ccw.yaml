# AWS DeepRacer route reInvent2019_wide_ccw (16.60 m, 1.06 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: reInvent2019_wide_ccw
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
