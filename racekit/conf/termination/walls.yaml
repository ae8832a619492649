# For tracks with walls (backend.barriers.enabled=true): leaving the road is allowed, hitting a wall costs damage;
# the episode ends when damage exceeds max_damage (J absorbed: 1000 J is a ~1.1 m/s square hit for a 1.7 t car).
damage: {type: damage, max_damage: 1000.0, penalty: -200.0}
wrong_way: {type: wrong_way, speed_mps: -5.0, penalty: -200.0}
stalled: {type: stalled, speed_mps: 1.0, after_s: 3.0, penalty: -200.0}
timeout: {type: timeout, base_s: 30.0, per_lap_s: 300.0, penalty: -200.0}
lap_done: {type: lap_fraction, penalty: 0.0}
