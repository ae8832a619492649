# DeepRacer's object-avoidance race as DeepRacer for Cloud's template-run.env sets it (DR_OA_*): 6 boxes, evenly
# spaced from 2 % of the lap, alternately in the inner and outer lane; objects.obstacles.randomize=true moves them
# every episode, objects.obstacles.positions=[[0.23,-1],[0.46,1]] fixes them. Pair with a collision termination.
obstacles:
  count: 6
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
