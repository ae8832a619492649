# The thesis environment's progressive mode: one stage whose lap fraction grows by 5 % each time it is completed.
stages:
  - {fraction: 0.05, steps: 400000, increment: 0.05, final_fraction: 1.0}
learning_starts: 100
random_start: {enabled: true, lateral_m: 2.5, heading_deg: 20.0, speed_mps: 0.0}
