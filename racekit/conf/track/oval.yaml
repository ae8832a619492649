# Oval: two 200 m straights and two 60 m-radius semicircles, 12 m wide (about 777 m a lap), counter-clockwise.
type: oval
straight: 200.0
radius: 60.0
width: 12.0
spacing: 2.0
reverse: false
width_scale: 1.0
width_wave_m: null
