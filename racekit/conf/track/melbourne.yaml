# Albert Park, Melbourne, Australia (F1, 5.30 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Melbourne
reverse: false
width_scale: 1.0
width_wave_m: null
