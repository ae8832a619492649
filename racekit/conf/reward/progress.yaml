# Metres of centre line gained per step, with a small time penalty: a simple dense baseline.
progress: {type: progress, weight: 1.0, per_metre: 1.0}
time: {type: constant, weight: 1.0, value: -0.1}
