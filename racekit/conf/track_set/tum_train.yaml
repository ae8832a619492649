# Training split of the shipped TUM circuits (docs/multitrack.md).
# Written by benchmarks/track_splits.py.
name: tum_train
tracks:
- austin
- brandshatch
- budapest
- catalunya
- hockenheim
- montreal
- moscowraceway
- norisring
- nuerburgring
- oschersleben
- saopaulo
- sepang
- shanghai
- spielberg
- yasmarina
draw: uniform
width_scales: []
width_wave_m: null
