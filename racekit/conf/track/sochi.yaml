# Sochi Autodrom, Russia (F1, 5.84 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Sochi
reverse: false
width_scale: 1.0
width_wave_m: null
