# Circuit of the Americas, Austin, USA (F1, 5.51 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Austin
reverse: false
width_scale: 1.0
width_wave_m: null
