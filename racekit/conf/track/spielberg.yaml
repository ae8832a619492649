# Red Bull Ring, Spielberg, Austria (F1, 4.32 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Spielberg
reverse: false
width_scale: 1.0
width_wave_m: null
