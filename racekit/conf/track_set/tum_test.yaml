# Test split of the shipped TUM circuits: no layout of it is in tum_train.
# Written by benchmarks/track_splits.py.
name: tum_test
tracks:
- ims
- melbourne
- mexicocity
- sochi
- zandvoort
draw: uniform
width_scales: []
width_wave_m: null
