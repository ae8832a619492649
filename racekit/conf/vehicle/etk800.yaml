# ETK 800 (BeamNG), the thesis's training car: a mid-size rear-drive executive saloon.
name: etk800
description: "Mid-size rear-drive saloon (BeamNG ETK 800, 856x 3.0 petrol, automatic), the thesis's training car"
based_on: "BMW 5 Series F10 535i (comparable real car): 1,700 kg, 225 kW / 400 N m, 8-speed ZF 8HP, 2,968 mm wheelbase, Cd 0.29 x 2.34 m^2"
beamng_model: etk800          # backend=beamng drives this BeamNG.tech model (its default parts; beamng_config: a .pc path)
mass_kg: 1700.0
yaw_inertia_kgm2: 2900.0
wheelbase_m: 2.968
cg_to_front_m: 1.45
cg_height_m: 0.52
track_m: 1.60
length_m: 4.90
width_m: 1.86
wheel_radius_m: 0.33
drive: rear
rolling_resistance: 0.012
tyres: {mu: 1.0, stiffness_b: 10.0, shape_c: 1.9, curvature_e: 0.97}
engine:
  max_power_kw: 225.0
  max_torque_nm: 400.0
  idle_rpm: 750.0
  redline_rpm: 7000.0
  torque_curve: [[750, 0.55], [1300, 1.0], [4500, 1.0], [7000, 0.72]]
gearbox:
  ratios: [4.71, 3.14, 2.11, 1.67, 1.29, 1.0, 0.84, 0.67]
  final_drive: 3.15
  efficiency: 0.9
  shift_up_rpm: 6500.0
  shift_down_rpm: 2500.0
brakes: {max_force_n: 17000.0, front_share: 0.65}
steering: {max_angle_deg: 35.0, max_rate_deg_s: 360.0, time_constant_s: 0.05}
aero: {drag_area_m2: 0.68}
throttle_time_constant_s: 0.08
brake_time_constant_s: 0.05
