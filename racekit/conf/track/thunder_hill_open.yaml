# AWS DeepRacer route thunder_hill_open (40.91 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: thunder_hill_open
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
