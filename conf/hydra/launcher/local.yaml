# submitit on this machine (the SLURM launcher's local twin, used by the smoke test).
defaults:
  - submitit_local
timeout_min: 30
cpus_per_task: 1
