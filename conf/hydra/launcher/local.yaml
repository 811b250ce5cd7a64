# Each job in a fresh interpreter on this machine (hydra-submitit-launcher's local mode):
# the same code path as the Slurm launcher, without a cluster.
#   manip-run -m hydra/launcher=local arm=rr,rp
defaults:
  - submitit_local

timeout_min: 60
cpus_per_task: 1
# How many jobs run at once.
tasks_per_node: 1
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
