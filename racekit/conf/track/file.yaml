# Your own track file: a DeepRacer route .npy or a TUM-format .csv (set track.path=...).
type: file
path: ???
format: auto
name: null
reverse: false
width_scale: 1.0
width_wave_m: null
