# SLURM through the submitit launcher: catstudy sweep -m hydra/launcher=slurm model=SSNC,SSWC,NSNC,NSWC ...
# Adjust partition/time to your cluster; every job writes its own store part files.
defaults:
  - submitit_slurm
timeout_min: 60
cpus_per_task: 4
tasks_per_node: 1
mem_gb: 4
nodes: 1
partition: null
setup:
  - export OMP_NUM_THREADS=1
