# Interlagos, Sao Paulo, Brazil (F1, 4.30 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: SaoPaulo
reverse: false
width_scale: 1.0
width_wave_m: null
