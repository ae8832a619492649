# AWS DeepRacer Forever Raceway, 2024 Championship track, counter-clockwise (25.11 m, 0.76 m wide), Apache-2.0.
type: deepracer
route: 2024_reinvent_champ_ccw
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
