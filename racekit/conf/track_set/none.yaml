# One track: the run drives `track` alone. A set: track_set=NAME, or track=[spielberg,budapest,file:PATH].
name: null
tracks: []
draw: uniform
width_scales: []
width_wave_m: null
