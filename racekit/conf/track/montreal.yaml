# Circuit Gilles Villeneuve, Montreal, Canada (F1, 4.36 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: Montreal
reverse: false
width_scale: 1.0
width_wave_m: null
