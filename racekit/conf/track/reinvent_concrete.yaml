# AWS DeepRacer route reinvent_concrete (17.71 m, 0.76 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: reinvent_concrete
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
