# Formula-style single-seater for the real circuits: FIA Formula 3 / Formula Renault 3.5 class, slicks and wings.
name: formula
description: "Formula-style single-seater (FIA Formula 3 class): 3.4 L NA V6, 6-speed sequential, slick tyres, wings"
based_on: "FIA Formula 3 Dallara F3 2019 (comparable real car): Mecachrome 3.4 L NA V6 ~283 kW (380 hp) @ 8,000 rpm, Hewland 6-speed sequential, ~660-673 kg with driver, ~5.0 x 1.89 m body, 13 in Pirelli slicks (~0.60 m rear diameter), ~280 km/h at Monza; class aero Cd A ~0.85 m^2, Cl A ~2.8 m^2 (L/D ~3.3). Wheelbase, torque, ratios: class-typical estimates"
mass_kg: 660.0             # with driver
yaw_inertia_kgm2: 1250.0   # unpublished: ~0.9 x m*lf*lr (1,380): mass concentrated between the axles
wheelbase_m: 2.95          # class-typical (F3-class cars ~2.8-3.05 m)
cg_to_front_m: 1.77        # ~40/60 front/rear static load
cg_height_m: 0.27          # chosen: low single-seater
track_m: 1.55
length_m: 4.97
width_m: 1.85
wheel_radius_m: 0.29       # 13 in slick, ~0.60 m diameter, loaded
drive: rear
rolling_resistance: 0.015  # slicks
tyres: {mu: 1.6, stiffness_b: 12.0, shape_c: 1.9, curvature_e: 0.95}   # racing slicks
engine:
  max_power_kw: 283.0
  max_torque_nm: 400.0     # unpublished: ~118 N m/L, typical for a 3.4 L racing NA V6
  idle_rpm: 3000.0         # race-engine idle / clutch-slip launch
  redline_rpm: 8750.0
  torque_curve: [[3000, 0.55], [5000, 0.88], [6500, 1.0], [8000, 0.845], [8750, 0.74]]
gearbox:                   # sequential 6-speed, ratios chosen for a ~80 m/s (Monza-style) top speed at the rev limit
  ratios: [2.60, 1.95, 1.58, 1.35, 1.19, 1.07]
  final_drive: 3.10
  efficiency: 0.92
  shift_up_rpm: 8600.0
  shift_down_rpm: 5500.0
brakes: {max_force_n: 16000.0, front_share: 0.58}   # chosen: ~2.5 g x m, reachable with downforce at speed
steering: {max_angle_deg: 22.0, max_rate_deg_s: 300.0, time_constant_s: 0.03}
aero: {drag_area_m2: 0.85, lift_area_m2: 2.8}
throttle_time_constant_s: 0.04
brake_time_constant_s: 0.04
