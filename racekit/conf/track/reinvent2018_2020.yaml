# AWS DeepRacer re:Invent 2018 track, older 71-waypoint version used by 2019-2021 reward functions (0.60 m wide), Apache-2.0.
type: deepracer
route: reinvent_base_2020
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
