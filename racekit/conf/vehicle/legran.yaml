# Bruckell LeGran (BeamNG), transfer car: a 1980s/90s mid-size saloon, "sport_se_v6_awd_facelift" (V6, AWD, 3-speed auto).
name: legran
description: "1980s/90s mid-size saloon (BeamNG Bruckell LeGran Sport SE V6 AWD facelift): soft, front-heavy, all-season tyres"
based_on: "Pontiac 6000 STE AWD 1988-89 (GM A-body, comparable real car): 3.1 L V6 ~104 kW (140 hp) @ 4,500 rpm / ~244 N m (180 lb ft) @ 3,600, 3T40 3-speed automatic 2.84/1.60/1.00, ~1,540 kg kerb, 104.9 in (2,664 mm) wheelbase, 188.8 x 72.0 in body, 195/65 R15 tyres (0.317 m unloaded), Cd ~0.38 x ~2.0 m^2"
beamng_model: legran          # backend=beamng drives this BeamNG.tech model (its default parts; beamng_config: a .pc path)
mass_kg: 1610.0            # ~1,540 kg kerb + 70 kg driver
yaw_inertia_kgm2: 2750.0   # unpublished: ~1.0 x m*lf*lr (2,740)
wheelbase_m: 2.664
cg_to_front_m: 1.066       # chosen: ~60/40 front/rear static load (transverse V6 in the nose)
cg_height_m: 0.56          # chosen: tall 1980s saloon, soft springs
track_m: 1.49
length_m: 4.80
width_m: 1.83
wheel_radius_m: 0.305      # 195/65 R15 loaded
drive: all
rolling_resistance: 0.013
tyres: {mu: 0.9, stiffness_b: 8.5, shape_c: 1.7, curvature_e: 0.9}   # chosen: older, lower-grip, softer tyres than the ETK 800
engine:
  max_power_kw: 104.0
  max_torque_nm: 244.0
  idle_rpm: 700.0
  redline_rpm: 5500.0
  torque_curve: [[700, 0.6], [2000, 0.88], [3600, 1.0], [4500, 0.93], [5500, 0.72]]
gearbox:
  ratios: [2.84, 1.60, 1.00]
  final_drive: 3.18        # chosen from the 3T40's published finals (2.84-3.33)
  efficiency: 0.85         # chosen: torque converter + AWD transfer case
  shift_up_rpm: 5200.0
  shift_down_rpm: 2200.0
brakes: {max_force_n: 12600.0, front_share: 0.7}   # chosen: ~0.8 g x m, front-heavy car
steering: {max_angle_deg: 33.0, max_rate_deg_s: 300.0, time_constant_s: 0.07}   # chosen: slower, softer than the ETK 800
aero: {drag_area_m2: 0.76}
throttle_time_constant_s: 0.10   # chosen: cable throttle + torque converter
brake_time_constant_s: 0.07
