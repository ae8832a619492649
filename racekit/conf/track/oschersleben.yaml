# Motorsport Arena Oschersleben, Germany (DTM, 3.69 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Oschersleben
reverse: false
width_scale: 1.0
width_wave_m: null
