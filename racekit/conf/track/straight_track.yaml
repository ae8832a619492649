# AWS DeepRacer route Straight_track: a 5.71 m open line, closed into a 15.22 m loop on load (see the plugin README), Apache-2.0.
type: deepracer
route: Straight_track
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
