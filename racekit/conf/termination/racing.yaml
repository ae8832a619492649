# For the racing formulation: leaving the road or driving the wrong way ends the episode at a small cost (the
# reward's off-track term scales the cost of leaving the road by the speed); stopping costs more than the worst crash
# (-10 - 0.005 v^2 is -18 at 40 m/s), or agents learn to stop before a bend they fear; the time limit truncates.
off_road: {type: off_road, penalty: -10.0}
wrong_way: {type: wrong_way, speed_mps: -5.0, penalty: -10.0}
stalled: {type: stalled, speed_mps: 1.0, after_s: 3.0, penalty: -30.0}
timeout: {type: timeout, base_s: 30.0, per_lap_s: 300.0, penalty: 0.0}
lap_done: {type: lap_fraction, penalty: 0.0}
