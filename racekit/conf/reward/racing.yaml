# A return that ranks laps by lap time: metres of centre line gained (x0.1), a time cost per step, a bonus on
# finishing that grows with the lap's average speed, and leaving the road priced by the car's kinetic energy.
progress: {type: progress, weight: 1.0, per_metre: 0.1}
time: {type: constant, weight: 1.0, value: -0.05}
finish: {type: lap_finish, weight: 1.0, per_mps: 1.0}
off_track: {type: off_track_energy, weight: 1.0, per_jkg: 0.01, when: always}
