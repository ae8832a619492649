# AWS DeepRacer RL Speedway, 2022 Summit track (25.17 m, 1.07 m wide), Apache-2.0.
type: deepracer
route: 2022_summit_speedway
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
