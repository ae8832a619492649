# Seeded random smooth closed track (about 1 km, 12 m wide); change seed for another layout, elevation_amplitude for hills.
type: generated
seed: 0
length: 1000.0
width: 12.0
n_points: 500
elevation_amplitude: 0.0
harmonics: 6
roughness: 0.35
min_radius_factor: 3.0
elevation_harmonics: 3
reverse: false
width_scale: 1.0
width_wave_m: null
