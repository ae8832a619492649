# Bruckell Bastion (BeamNG), transfer car: a modern American muscle coupe, "sport_gt" (V8, rear drive, 6-speed manual).
name: bastion
description: "Modern American muscle coupe (BeamNG Bruckell Bastion Sport GT): big pushrod V8, rear drive, heavy"
based_on: "Chevrolet Camaro SS 2010 (5th gen, comparable real car): 6.2 L LS3 V8 318 kW (426 hp) @ 5,900 rpm / 569 N m (420 lb ft) @ 4,600, TR6060 6-speed manual 2.66/1.78/1.30/1.00/0.74/0.50, final drive 3.45, ~1,746 kg kerb, 112.3 in (2,852 mm) wheelbase, 190.4 x 75.5 in body, 245/45 R20 front / 275/40 R20 rear (0.36 m unloaded), Cd 0.37 x ~2.2 m^2"
beamng_model: bastion          # backend=beamng drives this BeamNG.tech model (its default parts; beamng_config: a .pc path)
mass_kg: 1820.0            # 1,746 kg kerb + driver
yaw_inertia_kgm2: 3700.0   # unpublished: ~1.0 x m*lf*lr (3,695)
wheelbase_m: 2.852
cg_to_front_m: 1.369       # ~52/48 front/rear static load
cg_height_m: 0.50          # chosen: low coupe, heavy V8 block
track_m: 1.62
length_m: 4.84
width_m: 1.92
wheel_radius_m: 0.35       # 275/40 R20 loaded
drive: rear
rolling_resistance: 0.012
tyres: {mu: 1.05, stiffness_b: 10.0, shape_c: 1.9, curvature_e: 0.97}   # chosen: summer performance tyres
engine:
  max_power_kw: 318.0
  max_torque_nm: 569.0
  idle_rpm: 650.0
  redline_rpm: 6600.0
  torque_curve: [[650, 0.55], [2000, 0.85], [4600, 1.0], [5900, 0.905], [6600, 0.77]]
gearbox:
  ratios: [2.66, 1.78, 1.30, 1.00, 0.74, 0.50]
  final_drive: 3.45
  efficiency: 0.9
  shift_up_rpm: 6300.0
  shift_down_rpm: 2500.0
brakes: {max_force_n: 18700.0, front_share: 0.63}   # chosen: ~1.05 g x m (Brembo 4-piston, summer tyres)
steering: {max_angle_deg: 34.0, max_rate_deg_s: 360.0, time_constant_s: 0.05}
aero: {drag_area_m2: 0.81}
throttle_time_constant_s: 0.07
brake_time_constant_s: 0.05
