# Shanghai International Circuit, China (F1, 5.45 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Shanghai
reverse: false
width_scale: 1.0
width_wave_m: null
