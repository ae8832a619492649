# AWS DeepRacer route Mexico_track (20.51 m, 0.79 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: Mexico_track
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
