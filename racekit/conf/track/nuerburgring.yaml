# Nuerburgring GP circuit, Germany (DTM, 5.14 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Nuerburgring
reverse: false
width_scale: 1.0
width_wave_m: null
