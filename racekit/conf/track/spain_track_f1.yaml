# AWS DeepRacer route Spain_track_f1 (60.00 m, 0.91 m wide, clockwise), Apache-2.0.
type: deepracer
route: Spain_track_f1
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
