# AWS DeepRacer route Singapore_building (60.47 m, 1.45 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: Singapore_building
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
