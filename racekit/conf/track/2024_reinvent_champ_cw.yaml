# AWS DeepRacer route 2024_reinvent_champ_cw (25.11 m, 0.76 m wide, clockwise), Apache-2.0.
type: deepracer
route: 2024_reinvent_champ_cw
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
