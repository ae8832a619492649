# AWS DeepRacer route Virtual_May19_Train_track (19.45 m, 0.74 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: Virtual_May19_Train_track
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
