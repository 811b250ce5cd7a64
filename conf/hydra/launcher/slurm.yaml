# A Slurm cluster through hydra-submitit-launcher: one array task per job.
#   manip-run -m hydra/launcher=slurm hydra.launcher.partition=cpu hydra.sweep.dir=/shared/... ...
# Outputs must land on a filesystem every node sees (set hydra.sweep.dir there); the sweep
# table is assembled from the job directories when the sweep ends, or later with
# `manip-sweep DIR`.
defaults:
  - submitit_slurm

# Slurm partition (queue) to submit to; null = the cluster's default.
partition: null
# Wall-time limit of one job, minutes.
timeout_min: 60
# Cores per job: manip jobs are single-threaded NumPy; raise for big batched rollouts.
cpus_per_task: 1
mem_gb: 4
# How many jobs of the array may run at once.
array_parallelism: 64
# submitit's own logs and pickles; beside the sweep.
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
