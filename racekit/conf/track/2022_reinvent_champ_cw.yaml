# AWS DeepRacer route 2022_reinvent_champ_cw (33.28 m, 0.95 m wide, clockwise), Apache-2.0.
type: deepracer
route: 2022_reinvent_champ_cw
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
