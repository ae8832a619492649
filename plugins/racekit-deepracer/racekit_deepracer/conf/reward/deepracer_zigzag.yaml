# AWS example: prevent zig-zag (racekit_deepracer/rewards/prevent_zigzag.py).
type: deepracer
sample: prevent_zigzag
when: always
simtrace: true              # sim-trace logs in RUN_DIR/deepracer/ (deepracer-utils layout)
episodes_per_iteration: 20  # training episodes per sim-trace CSV
time_limit_s: 1.0           # the most one call may take, s (null: no limit); past it the run stops naming the line
