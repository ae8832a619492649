# The thesis's curriculum (table 3): 8 stages over growing shares of the track, 50,000 steps each, each stage
# starting from the previous stage's model; random starts anywhere on the centre line, +-2.5 m and +-20 degrees.
stages:
  - {fraction: 0.05, steps: 50000}
  - {fraction: 0.10, steps: 50000}
  - {fraction: 0.30, steps: 50000}
  - {fraction: 0.50, steps: 50000}
  - {fraction: 0.70, steps: 50000}
  - {fraction: 0.90, steps: 50000}
  - {fraction: 1.00, steps: 50000}
  - {fraction: 1.00, steps: 50000}
learning_starts: 100
random_start: {enabled: true, lateral_m: 2.5, heading_deg: 20.0, speed_mps: 0.0}
