# AWS example 4: stay on one lane without crashing into obstacles or bot cars (racekit_deepracer/rewards/object_avoidance.py).
type: deepracer
sample: object_avoidance
when: always
simtrace: true              # sim-trace logs in RUN_DIR/deepracer/ (deepracer-utils layout)
episodes_per_iteration: 20  # training episodes per sim-trace CSV
time_limit_s: 1.0           # the most one call may take, s (null: no limit); past it the run stops naming the line
