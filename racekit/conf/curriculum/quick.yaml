# The default: a short two-stage schedule that learns a full lap of the default track in minutes on a laptop CPU.
stages:
  - {fraction: 0.5, steps: 20000}
  - {fraction: 1.0, steps: 20000}
learning_starts: 100
random_start: {enabled: true, lateral_m: 2.5, heading_deg: 20.0, speed_mps: [0.0, 10.0]}
