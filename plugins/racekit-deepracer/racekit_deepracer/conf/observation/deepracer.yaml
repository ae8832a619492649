# racekit's observation for DeepRacer-sized tracks (DeepRacer's camera: observation=deepracer_camera): heading error, speed,
# steering and wheel speed, 31 LiDAR rays over 270 degrees reaching 5 m, speed along the centre line.
heading_error: {type: heading_error}
speed: {type: speed}
electrics: {type: electrics, fields: [steering, wheel_speed]}
lidar: {type: lidar, rays: 31, fov_deg: 270.0, range_m: 5.0, noise_std_m: 0.0, source: geometry}
centreline_speed: {type: centreline_speed}
