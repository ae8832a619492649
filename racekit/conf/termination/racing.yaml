# For the racing formulation: leaving the road, driving the wrong way or stopping ends the episode at a small cost
# (the reward's off-track term scales the cost of leaving the road by the speed), the time limit truncates it.
off_road: {type: off_road, penalty: -10.0}
wrong_way: {type: wrong_way, speed_mps: -5.0, penalty: -10.0}
stalled: {type: stalled, speed_mps: 1.0, after_s: 3.0, penalty: -10.0}
timeout: {type: timeout, base_s: 30.0, per_lap_s: 300.0, penalty: 0.0}
lap_done: {type: lap_fraction, penalty: 0.0}
