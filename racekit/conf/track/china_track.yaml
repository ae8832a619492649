# AWS DeepRacer route China_track (22.92 m, 0.79 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: China_track
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
