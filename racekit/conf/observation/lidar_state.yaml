# LiDAR + car state (the thesis's observation, table 1): heading error, elevation angle, speed, electrics,
# 31 LiDAR rays over -135..+135 degrees (500 m), speed along the centre line. Values scaled to about [-1, 1]
# (normalize: false = raw SI).
heading_error: {type: heading_error}
elevation_angle: {type: elevation_angle}
speed: {type: speed}
electrics: {type: electrics, fields: [rpm, throttle, brake, steering, gear, wheel_speed]}
lidar: {type: lidar, rays: 31, fov_deg: 270.0, range_m: 500.0, noise_std_m: 0.0, source: geometry}
centreline_speed: {type: centreline_speed}
