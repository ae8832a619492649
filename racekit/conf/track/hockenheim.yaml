# Hockenheimring, Germany (F1/DTM, 4.57 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Hockenheim
reverse: false
width_scale: 1.0
width_wave_m: null
