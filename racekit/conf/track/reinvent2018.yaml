# AWS DeepRacer re:Invent 2018 track, current 119-waypoint version (17.71 m, 0.76 m wide), Apache-2.0.
type: deepracer
route: reinvent_base
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
