# Circuit Zandvoort, Netherlands (DTM, 4.32 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Zandvoort
reverse: false
width_scale: 1.0
width_wave_m: null
