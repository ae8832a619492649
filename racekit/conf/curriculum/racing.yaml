# One stage on the whole lap, every episode starting on the physical limit's plan (a point of the T_ref racing line
# at 70-100 % of its speed, jittered by up to 0.5 m and 3 degrees), a tenth of them from rest at the start line as
# the evaluation lap does.
stages:
  - {fraction: 1.0, steps: 150000}
learning_starts: 100
random_start:
  enabled: true
  from_plan: true
  plan_speed: [0.7, 1.0]
  standing_share: 0.1
  settled: false  # true: also the plan's yaw rate, lateral velocity and steering (not yet measured in training)
  lateral_m: 0.5
  heading_deg: 3.0
  speed_mps: 0.0
  advance_fraction: null
  offset_fraction: 0.0
