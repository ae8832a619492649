# Test split of the shipped DeepRacer routes: no layout of it is in deepracer_train.
# Written by benchmarks/track_splits.py.
name: deepracer_test
tracks:
- 2022_october_open
- 2022_october_open_ccw
- 2022_october_open_cw
- 2022_october_pro
- 2022_october_pro_ccw
- 2022_october_pro_cw
- 2022_summit_speedway_ccw
- 2022_summit_speedway_cw
- 2022_summit_speedway_mini
- 2024_reinvent_champ_cw
- austin_deepracer
- aws_track
- china_track
- dubai_open
- dubai_open_ccw
- dubai_open_cw
- dubai_pro
- hamption_open
- hamption_pro
- monaco
- monaco_building
- reinvent2024_champ
- summit_speedway2022
draw: uniform
width_scales: []
width_wave_m: null
