# ETK K-Series (BeamNG), transfer car: a sports coupe, "kc6x trackday" (turbo straight six, rear drive, DCT, track tyres).
name: k_series
description: "Sports coupe in trackday trim (BeamNG ETK K-Series Kc6x Trackday): rear drive, DCT, semi-slick tyres, small wing"
based_on: "BMW M4 CS (F82, 2017, comparable real car): S55 3.0 L twin-turbo I6 338 kW (460 hp) @ 6,250 rpm / 600 N m @ 4,000-5,380, 7-speed M DCT 4.806/2.593/1.701/1.277/1.000/0.844/0.671, final drive 3.462, ~1,580 kg, 2,812 mm wheelbase, 4,671 x 1,870 mm body, 265/35 R19 front / 285/30 R20 rear Cup 2 tyres (0.34 m unloaded), Cd ~0.34 x ~2.2 m^2 (+ trackday aero)"
beamng_model: etkc          # backend=beamng drives this BeamNG.tech model (its default parts; beamng_config: a .pc path)
mass_kg: 1600.0            # ~1,530 kg DIN + driver
yaw_inertia_kgm2: 3000.0   # unpublished: ~0.95 x m*lf*lr (3,160)
wheelbase_m: 2.812
cg_to_front_m: 1.350       # ~52/48 front/rear static load
cg_height_m: 0.46          # chosen: low coupe, carbon roof
track_m: 1.59
length_m: 4.67
width_m: 1.87
wheel_radius_m: 0.33       # 285/30 R20 loaded
drive: rear
rolling_resistance: 0.012
tyres: {mu: 1.25, stiffness_b: 11.0, shape_c: 1.9, curvature_e: 0.95}   # chosen: Michelin Pilot Sport Cup 2-class semi-slicks
engine:
  max_power_kw: 338.0
  max_torque_nm: 600.0
  idle_rpm: 750.0
  redline_rpm: 7600.0
  torque_curve: [[750, 0.45], [1850, 0.85], [4000, 1.0], [5380, 1.0], [6250, 0.86], [7600, 0.66]]
gearbox:
  ratios: [4.806, 2.593, 1.701, 1.277, 1.000, 0.844, 0.671]
  final_drive: 3.462
  efficiency: 0.92         # dual-clutch, no converter
  shift_up_rpm: 7300.0
  shift_down_rpm: 3500.0
brakes: {max_force_n: 20000.0, front_share: 0.62}   # chosen: ~1.3 g x m on semi-slicks
steering: {max_angle_deg: 32.0, max_rate_deg_s: 420.0, time_constant_s: 0.04}   # chosen: quick rack
aero: {drag_area_m2: 0.80, lift_area_m2: 0.3}   # chosen: road car 0.75 + splitter and wing
throttle_time_constant_s: 0.06
brake_time_constant_s: 0.04
