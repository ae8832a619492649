# Yas Marina Circuit, Abu Dhabi (F1, 5.55 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: YasMarina
reverse: false
width_scale: 1.0
width_wave_m: null
