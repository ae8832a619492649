# AWS DeepRacer route Spain_track (60.00 m, 0.91 m wide, clockwise), Apache-2.0.
type: deepracer
route: Spain_track
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
