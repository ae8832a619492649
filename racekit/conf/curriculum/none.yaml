# No curriculum: one stage on the full lap.
stages:
  - {fraction: 1.0, steps: 100000}
learning_starts: 100
random_start: {enabled: true, lateral_m: 2.5, heading_deg: 20.0, speed_mps: 0.0}
