# F1TENTH (1/10 scale) autonomous race car: Traxxas Slash 4x4 chassis, VESC-driven brushless motor.
name: f1tenth
description: "F1TENTH 1/10 autonomous race car (Traxxas Slash 4x4 chassis, brushless motor on a VESC, Ackermann steering servo)"
based_on: "F1TENTH gym / CommonRoad single-track parameters: mass 3.74 kg, lf 0.15875 m, lr 0.17145 m (wheelbase 0.3302 m), Iz 0.04712 kg m^2, mu 1.0489, C_Sf 4.718 / C_Sr 5.4562 1/rad, h_cg 0.074 m, steering +-0.4189 rad at +-3.2 rad/s, a_max 9.51 m/s^2, v_switch 7.319 m/s, v_max 20 m/s, width 0.31 m, length 0.58 m; F1TENTH VESC speed_to_erpm_gain ~4614 ERPM per m/s; Traxxas Velineon 3500 kV 4-pole motor"
mass_kg: 3.74
yaw_inertia_kgm2: 0.04712  # published (gym), ~0.46 x m*lf*lr: mass concentrated near the CG (battery, computer)
wheelbase_m: 0.3302
cg_to_front_m: 0.15875
cg_height_m: 0.074
track_m: 0.27              # chosen: 0.31 m overall width less one tyre width
length_m: 0.58
width_m: 0.31
wheel_radius_m: 0.05
drive: all
rolling_resistance: 0.02   # chosen: rubber tyres on indoor floor
tyres: {mu: 1.0489, stiffness_b: 2.7, shape_c: 1.9, curvature_e: 0.5}   # B*C = 5.1 ~ gym cornering stiffness C_S (per unit load)
engine:                    # brushless motor: flat torque up to v_switch, then the gym's constant power (torque ~ 1/rpm)
  max_power_kw: 0.29       # gym: m * a_max * v_switch = 260 W at the wheels, / 0.9
  max_torque_nm: 0.165     # m * a_max * r / (ratio * efficiency) = 35.6 N x 0.05 m / (12 x 0.9)
  idle_rpm: 500.0
  redline_rpm: 45000.0     # 3500 kV x 4S ~ 52,000 rpm no load, ~45,000 loaded -> 19.6 m/s (gym v_max 20)
  torque_curve: [[500, 1.0], [16800, 1.0], [25000, 0.672], [35000, 0.48], [45000, 0.373]]   # v_switch = 16,800 rpm
gearbox:                   # single reduction, spur/pinion x Slash internal ratio
  ratios: [12.0]           # 4614 ERPM per m/s / 2 pole pairs = 2,307 rpm per m/s; wheel 191 rpm per m/s at r = 0.05
  final_drive: 1.0
  efficiency: 0.9
  shift_up_rpm: 45000.0
  shift_down_rpm: 500.0
brakes: {max_force_n: 35.6, front_share: 0.6}   # gym a_max x m
steering: {max_angle_deg: 24.0, max_rate_deg_s: 183.0, time_constant_s: 0.05}   # 0.4189 rad, 3.2 rad/s (servo)
aero: {drag_area_m2: 0.025}  # chosen: Cd ~0.6 x ~0.04 m^2 with the computer and lidar on top
throttle_time_constant_s: 0.05   # VESC current loop
brake_time_constant_s: 0.05
max_speed_mps: 10.0        # racing governor (VESC speed limit); the hardware and gym allow ~20 m/s
