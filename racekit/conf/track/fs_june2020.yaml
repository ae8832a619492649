# AWS DeepRacer route FS_June2020 (52.87 m, 0.91 m wide, clockwise), Apache-2.0.
type: deepracer
route: FS_June2020
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
