# AWS DeepRacer route reInvent2019_wide (16.64 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: reInvent2019_wide
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
