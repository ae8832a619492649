# Indianapolis Motor Speedway oval, USA (IndyCar, 4.02 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: IMS
reverse: false
width_scale: 1.0
width_wave_m: null
