# No objects on the track (DeepRacer's time trial); every key is here, so objects.bots.count=2 works from it.
obstacles:
  count: 0
  type: box_obstacle
  bot_car: false
  min_gap_pct: 2.0
  randomize: false
  positions: []
bots:
  count: 0
  speed_mps: 0.2
  min_distance_m: 2.0
  randomize: false
  lane_change: false
  lower_lane_change_s: 3.0
  upper_lane_change_s: 5.0
  lane_change_distance_m: 1.0
  penalty_s: 2.0
start_clear_m: 1.0
