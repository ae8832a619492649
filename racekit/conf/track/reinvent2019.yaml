# AWS DeepRacer Smile Speedway, 2019 Championship Cup track (23.12 m, 1.07 m wide), Apache-2.0.
type: deepracer
route: reInvent2019_track
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
