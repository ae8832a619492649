# Sepang International Circuit, Malaysia (F1, 5.54 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Sepang
reverse: false
width_scale: 1.0
width_wave_m: null
