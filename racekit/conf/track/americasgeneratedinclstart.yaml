# AWS DeepRacer route AmericasGeneratedInclStart (39.07 m, 1.07 m wide, counter-clockwise), Apache-2.0.
type: deepracer
route: AmericasGeneratedInclStart
reverse: false
width_scale: 1.0
width_wave_m: null
dedupe: true
