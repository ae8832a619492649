# DeepRacer's front camera as its policy sees it (docs/camera.md): 160 x 120, grayscale, one frame, 1.13 rad
# horizontal field of view, pitched 15 degrees down, 0.126 m above the ground and 0.145 m ahead of the car's centre
# (deepracer-simapp's URDF and Gazebo sensor). The whole observation: SB3's CnnPolicy is chosen for it.
# channels: 3 for RGB, stack: 2-4 for stacked frames.
camera:
  type: camera
  width: 160
  height: 120
  channels: 1
  stack: 1
  fov_deg: 64.74
  pitch_deg: 15.0
  height_m: 0.126
  forward_m: 0.145
  supersample: 2
