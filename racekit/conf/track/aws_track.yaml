# AWS DeepRacer route AWS_track (69.25 m, 0.84 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: AWS_track
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
