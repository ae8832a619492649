# Demonstrations: the classical baseline (LQR on the limit's replay plan, ~1.01 x T_ref) drives 2 laps from rest and
# 2 flying laps in the training spec's env (needs action=direct on simple2d); half of every minibatch comes from them
# (RLPD's symmetric sampling). Not pure RL: summaries and the learning benchmark say so.
source: baseline
laps: 2
flying_laps: 2
share: 0.5
random_laps: 0
bc_steps: 0
dagger_rounds: 0
