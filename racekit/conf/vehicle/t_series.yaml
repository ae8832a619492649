# Gavril T-Series (BeamNG), transfer car: a semi-truck tractor carrying a cargo box (diesel, 18-speed manual).
name: t_series
description: "Class 8 conventional truck with a cargo box (BeamNG Gavril T-Series box truck): very heavy, diesel, 18 gears"
based_on: "Kenworth T800 / Peterbilt 567 class tractor (comparable real truck): Cummins ISX15 336 kW (450 hp) @ 1,800 rpm / 2,237 N m (1,650 lb ft) @ 1,200, governed ~2,100 rpm, Eaton Fuller RTLO-18918B 18-speed overdrive (14.40 ... 1.00, 0.86, 0.73), 3.90 rear axles, 295/75 R22.5 tyres (0.507 m unloaded), ~240 in (6.1 m) wheelbase box-truck chassis, 102 in (2.59 m) box; class-8 box/van Cd ~0.7 x ~9 m^2"
beamng_model: us_semi          # backend=beamng drives this BeamNG.tech model (its default parts; beamng_config: a .pc path)
mass_kg: 15000.0           # chosen: ~8 t tractor chassis + ~3 t box body + ~4 t cargo
yaw_inertia_kgm2: 135000.0 # unpublished: ~1.1 x m*lf*lr (123,000); uniform-box estimate m(L^2+W^2)/12 = 146,000
wheelbase_m: 6.10          # steer axle to tandem centre
cg_to_front_m: 4.09        # ~33/67 steer/tandem static load, loaded
cg_height_m: 1.5           # chosen: loaded box
track_m: 2.0
length_m: 10.5
width_m: 2.59
wheel_radius_m: 0.49       # 295/75 R22.5 loaded
drive: rear
rolling_resistance: 0.007  # low-rolling-resistance truck tyres
tyres: {mu: 0.8, stiffness_b: 7.0, shape_c: 1.6, curvature_e: 0.9}   # chosen: hard truck compound
engine:
  max_power_kw: 336.0
  max_torque_nm: 2237.0
  idle_rpm: 600.0
  redline_rpm: 2100.0      # governor
  torque_curve: [[600, 0.55], [1000, 1.0], [1400, 1.0], [1800, 0.80], [2100, 0.62]]
gearbox:
  ratios: [14.40, 12.29, 8.56, 7.30, 6.05, 5.16, 4.38, 3.74, 3.20, 2.73, 2.29, 1.95, 1.62, 1.38, 1.17, 1.00, 0.86, 0.73]
  final_drive: 3.90
  efficiency: 0.88
  shift_up_rpm: 1900.0
  shift_down_rpm: 1250.0
brakes: {max_force_n: 73500.0, front_share: 0.35}   # chosen: ~0.5 g x m (air drums, loaded), light steer axle
steering: {max_angle_deg: 40.0, max_rate_deg_s: 120.0, time_constant_s: 0.12}
aero: {drag_area_m2: 6.3}
throttle_time_constant_s: 0.30   # chosen: turbo-diesel spool-up
brake_time_constant_s: 0.25      # chosen: air-brake application delay
