# racekit's Ray launcher (hydra_plugins/racekit_ray_launcher, extra `ray`): one Ray task per sweep member.
# `racekit train -m seed=1,2,3 hydra/launcher=racekit_ray hydra.launcher.address=HEAD_IP:6379`
_target_: hydra_plugins.racekit_ray_launcher.ray_launcher.RacekitRayLauncher
# null: RAY_ADDRESS if set, else a Ray started on this machine for the sweep; `auto`: the cluster of this node.
address: null
# Resources Ray reserves per member: members run side by side as the cluster's CPUs allow.
num_cpus: 1
num_gpus: 0
# Reruns of a member whose worker died (0: it fails; a rerun would start over in the same run directory).
max_retries: 0
