# Circuit de Barcelona-Catalunya, Spain (F1, 4.65 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Catalunya
reverse: false
width_scale: 1.0
width_wave_m: null
