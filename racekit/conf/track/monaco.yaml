# AWS DeepRacer route Monaco (60.27 m, 1.45 m wide, clockwise), Apache-2.0.
type: deepracer
route: Monaco
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
