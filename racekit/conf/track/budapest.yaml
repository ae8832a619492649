# Hungaroring, Budapest, Hungary (F1, 4.38 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Budapest
reverse: false
width_scale: 1.0
width_wave_m: null
