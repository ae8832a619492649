# Norisring street circuit, Nuremberg, Germany (DTM, 2.30 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Norisring
reverse: false
width_scale: 1.0
width_wave_m: null
