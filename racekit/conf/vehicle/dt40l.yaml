# Wentward DT40L (BeamNG), transfer car: a 12 m low-floor city bus, highway config (diesel, 6-speed automatic).
name: dt40l
description: "12 m low-floor city bus, highway config (BeamNG Wentward DT40L): ~13 t, rear diesel, automatic"
based_on: "New Flyer D40LF (comparable real bus, 40 ft diesel low floor): Cummins ISL 8.9 L 209 kW (280 hp) @ 2,200 rpm / 1,220 N m (900 lb ft) @ 1,300, Allison B400R 6-speed automatic 3.51/1.91/1.43/1.00/0.75/0.64, ~12.7 t kerb, ~285 in (7.24 m) wheelbase, 41 x 8.5 ft (12.5 x 2.59 m) body, 305/70 R22.5 tyres (0.499 m unloaded); flat-fronted bus Cd ~0.75 x ~7.6 m^2"
beamng_model: citybus          # backend=beamng drives this BeamNG.tech model (its default parts; beamng_config: a .pc path)
mass_kg: 13000.0           # kerb + driver and a few passengers
yaw_inertia_kgm2: 165000.0 # unpublished: ~1.07 x m*lf*lr (155,000); uniform-box estimate m(L^2+W^2)/12 = 176,000
wheelbase_m: 7.24
cg_to_front_m: 4.71        # ~35/65 front/rear static load (rear engine)
cg_height_m: 1.1           # chosen: low floor, roof-mounted A/C
track_m: 2.0
length_m: 12.5
width_m: 2.59
wheel_radius_m: 0.48       # 305/70 R22.5 loaded
drive: rear
rolling_resistance: 0.008
tyres: {mu: 0.8, stiffness_b: 7.0, shape_c: 1.6, curvature_e: 0.9}   # chosen: bus tyres
engine:
  max_power_kw: 209.0
  max_torque_nm: 1220.0
  idle_rpm: 650.0
  redline_rpm: 2400.0      # governor
  torque_curve: [[650, 0.5], [1300, 1.0], [1600, 0.98], [2200, 0.75], [2400, 0.6]]
gearbox:
  ratios: [3.51, 1.91, 1.43, 1.00, 0.75, 0.64]
  final_drive: 4.88        # chosen: a tall "highway" axle (city buses run ~5.4-6.5)
  efficiency: 0.85         # torque converter
  shift_up_rpm: 2200.0
  shift_down_rpm: 1100.0
brakes: {max_force_n: 64000.0, front_share: 0.4}   # chosen: ~0.5 g x m, air discs
steering: {max_angle_deg: 42.0, max_rate_deg_s: 90.0, time_constant_s: 0.15}   # chosen: slow hydraulic box
aero: {drag_area_m2: 5.7}
throttle_time_constant_s: 0.35   # chosen: turbo-diesel + converter
brake_time_constant_s: 0.30      # chosen: air-brake application delay
