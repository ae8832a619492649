# Your DeepRacer reward function: reward=deepracer reward.file=PATH (a file defining reward_function(params)).
# Its value is the whole step reward, on every step, the terminal one included (DeepRacer's rule).
type: deepracer
file: null
sample: null   # or one of the shipped functions: ex1..ex4, follow_centerline, stay_inside_borders, prevent_zigzag
when: always
simtrace: true              # sim-trace logs in RUN_DIR/deepracer/ (deepracer-utils layout)
episodes_per_iteration: 20  # training episodes per sim-trace CSV
time_limit_s: 1.0           # the most one call may take, s (null: no limit); past it the run stops naming the line
