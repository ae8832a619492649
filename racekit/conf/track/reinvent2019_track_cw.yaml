# AWS DeepRacer route reInvent2019_track_cw (23.09 m, 1.06 m wide, clockwise), Apache-2.0.
type: deepracer
route: reInvent2019_track_cw
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
