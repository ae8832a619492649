backend:
  type: simple2d
  dt: 0.01
  blend_low: null
  blend_high: null
  barriers:
    enabled: false
    offset_m: 1.0
    restitution: 0.3
track:
  type: tum
  circuit: Oschersleben
  reverse: false
vehicle:
  name: etk800
  description: Mid-size rear-drive saloon (BeamNG ETK 800, 856x 3.0 petrol, automatic),
    the thesis's training car
  based_on: 'BMW 5 Series F10 535i (comparable real car): 1,700 kg, 225 kW / 400 N
    m, 8-speed ZF 8HP, 2,968 mm wheelbase, Cd 0.29 x 2.34 m^2'
  mass_kg: 1700.0
  yaw_inertia_kgm2: 2900.0
  wheelbase_m: 2.968
  cg_to_front_m: 1.45
  cg_height_m: 0.52
  track_m: 1.6
  length_m: 4.9
  width_m: 1.86
  wheel_radius_m: 0.33
  drive: rear
  rolling_resistance: 0.012
  tyres:
    mu: 1.0
    stiffness_b: 10.0
    shape_c: 1.9
    curvature_e: 0.97
  engine:
    max_power_kw: 225.0
    max_torque_nm: 400.0
    idle_rpm: 750.0
    redline_rpm: 7000.0
    torque_curve:
    - - 750
      - 0.55
    - - 1300
      - 1.0
    - - 4500
      - 1.0
    - - 7000
      - 0.72
  gearbox:
    ratios:
    - 4.71
    - 3.14
    - 2.11
    - 1.67
    - 1.29
    - 1.0
    - 0.84
    - 0.67
    final_drive: 3.15
    efficiency: 0.9
    shift_up_rpm: 6500.0
    shift_down_rpm: 2500.0
  brakes:
    max_force_n: 17000.0
    front_share: 0.65
  steering:
    max_angle_deg: 35.0
    max_rate_deg_s: 360.0
    time_constant_s: 0.05
  aero:
    drag_area_m2: 0.68
  throttle_time_constant_s: 0.08
  brake_time_constant_s: 0.05
observation:
  heading_error:
    type: heading_error
  elevation_angle:
    type: elevation_angle
  speed:
    type: speed
  electrics:
    type: electrics
    fields:
    - rpm
    - throttle
    - brake
    - steering
    - gear
    - wheel_speed
  lidar:
    type: lidar
    rays: 31
    fov_deg: 270.0
    range_m: 500.0
    noise_std_m: 0.0
  centreline_speed:
    type: centreline_speed
action:
  type: throttle_steer_rate
  steer_rate_per_step: 0.2
reward:
  speed:
    type: speed_squared
    weight: 1.0
    alpha: 0.05
  steer:
    type: steering_rate
    weight: 1.0
    alpha: 0.05
    beta: 0.5
    absolute: true
  crash:
    type: crash
    weight: 1.0
    gamma: 0.05
    scale: 5.0
termination:
  damage:
    type: damage
    max_damage: 1000.0
    penalty: -200.0
  off_road:
    type: off_road
    penalty: -200.0
  wrong_way:
    type: wrong_way
    speed_mps: -5.0
    penalty: -200.0
  stalled:
    type: stalled
    speed_mps: 1.0
    after_s: 3.0
    penalty: -200.0
  timeout:
    type: timeout
    base_s: 30.0
    per_lap_s: 300.0
    penalty: -200.0
  lap_done:
    type: lap_fraction
    penalty: 0.0
curriculum:
  stages:
  - fraction: 0.05
    steps: 50000
  - fraction: 0.1
    steps: 50000
  - fraction: 0.3
    steps: 50000
  - fraction: 0.5
    steps: 50000
  - fraction: 0.7
    steps: 50000
  - fraction: 0.9
    steps: 50000
  - fraction: 1.0
    steps: 50000
  - fraction: 1.0
    steps: 50000
  learning_starts: 100
  random_start:
    enabled: true
    lateral_m: 2.5
    heading_deg: 20.0
    speed_mps: 0.0
algo:
  type: sac
  policy: MlpPolicy
  learning_rate: 0.0003
  buffer_size: 1000000
  learning_starts: 100
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  target_entropy: auto
  target_update_interval: 1
  use_sde: false
  policy_kwargs:
    net_arch:
    - 256
    - 256
    activation: relu
name: thesis
seed: 42
n_envs: 1
device: cpu
resume: null
budget:
  steps: null
env:
  action_hz: 5.0
eval:
  episodes: 1
  deterministic: true
  select_every_steps: 2000
checkpoint:
  every_steps: 10000
log:
  tensorboard: true
  csv: true
  progress_bar: false
