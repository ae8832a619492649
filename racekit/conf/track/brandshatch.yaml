# Brands Hatch, UK (DTM, 3.90 km) from the TUM racetrack-database, LGPL-3.0.
type: tum
circuit: BrandsHatch
reverse: false
width_scale: 1.0
width_wave_m: null
