# AWS DeepRacer route 2022_june_open (41.28 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: 2022_june_open
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
