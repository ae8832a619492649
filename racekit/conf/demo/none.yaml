# Pure RL: the agent learns from its own data only.
source: none
laps: 0
flying_laps: 0
share: 0.0
random_laps: 0
bc_steps: 0
dagger_rounds: 0
