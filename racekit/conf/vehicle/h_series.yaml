# Gavril H-Series (BeamNG), transfer car: a full-size van, "h15 ext vanster" (extended body, V8, 4-speed auto).
name: h_series
description: "Full-size extended van (BeamNG Gavril H-Series H15 Ext Vanster): heavy, tall, long, soft"
based_on: "Chevrolet Express / GMC Savana 1500 1996-2002 extended (comparable real van): 5.7 L Vortec L31 V8 ~186 kW (250 hp) @ 4,600 rpm / ~454 N m (335 lb ft) @ 2,800, 4L60-E 4-speed automatic 3.06/1.63/1.00/0.70, 3.73 axle, ~2,450 kg kerb, 155 in (3,937 mm) wheelbase, ~238.7 x 79.4 in body, LT245/75 R16 tyres (0.387 m unloaded), Cd ~0.45 x ~3.8 m^2"
beamng_model: van          # backend=beamng drives this BeamNG.tech model (its default parts; beamng_config: a .pc path)
mass_kg: 2700.0            # ~2,450 kg kerb + driver + conversion fittings
yaw_inertia_kgm2: 11500.0  # unpublished: ~1.1 x m*lf*lr (10,450), long overhangs
wheelbase_m: 3.937
cg_to_front_m: 1.890       # ~52/48 front/rear static load (engine under the cab)
cg_height_m: 0.85          # chosen: tall van body
track_m: 1.72
length_m: 6.06
width_m: 2.02
wheel_radius_m: 0.37       # LT245/75 R16 loaded
drive: rear
rolling_resistance: 0.013
tyres: {mu: 0.9, stiffness_b: 8.0, shape_c: 1.7, curvature_e: 0.9}   # chosen: load-rated light-truck all-season tyres
engine:
  max_power_kw: 186.0
  max_torque_nm: 454.0
  idle_rpm: 600.0
  redline_rpm: 5000.0
  torque_curve: [[600, 0.6], [1500, 0.85], [2800, 1.0], [4600, 0.86], [5000, 0.78]]
gearbox:
  ratios: [3.06, 1.63, 1.00, 0.70]
  final_drive: 3.73
  efficiency: 0.85         # chosen: torque converter, solid rear axle
  shift_up_rpm: 4700.0
  shift_down_rpm: 2000.0
brakes: {max_force_n: 19500.0, front_share: 0.65}   # chosen: ~0.75 g x m
steering: {max_angle_deg: 32.0, max_rate_deg_s: 240.0, time_constant_s: 0.08}   # chosen: recirculating-ball, slow
aero: {drag_area_m2: 1.7}
throttle_time_constant_s: 0.12
brake_time_constant_s: 0.08
