# AWS DeepRacer 2022 re:Invent Championship track, counter-clockwise (33.28 m, 0.95 m wide), Apache-2.0.
type: deepracer
route: 2022_reinvent_champ_ccw
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
