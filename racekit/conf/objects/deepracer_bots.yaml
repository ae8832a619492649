# DeepRacer's head-to-bot race as DeepRacer for Cloud's template-run.env sets it (DR_H2B_*): 3 bot cars at 0.2 m/s,
# evenly spaced from 2 m, alternately in the inner and outer lane, no lane changes, 5 s penalty. Pair with a
# collision termination.
obstacles:
  count: 0
  type: box_obstacle
  bot_car: false
  min_gap_pct: 2.0
  randomize: false
  positions: []
bots:
  count: 3
  speed_mps: 0.2
  min_distance_m: 2.0
  randomize: false
  lane_change: false
  lower_lane_change_s: 3.0
  upper_lane_change_s: 5.0
  lane_change_distance_m: 1.0
  penalty_s: 5.0
start_clear_m: 1.0
