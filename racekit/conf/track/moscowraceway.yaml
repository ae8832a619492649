# Moscow Raceway, Russia (DTM, 4.06 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: MoscowRaceway
reverse: false
width_scale: 1.0
width_wave_m: null
