# AWS DeepRacer route Vegas_track (22.55 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: Vegas_track
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
