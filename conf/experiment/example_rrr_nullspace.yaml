# @package _global_
# Example preset: the 3-link arm on an ellipse with null-space potential minimisation,
# 16 initial configurations in one batch.  manip-run experiment=example_rrr_nullspace
defaults:
  - override /task: tracking
  - override /arm: rrr
  - override /trajectory: ellipse
  - override /controller: nullspace

sim:
  rollouts: 16
