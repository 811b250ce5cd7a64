# @package _global_
# Design: the RR arm's link ratio a2/a1 (a1 = 1) with the largest well-conditioned area, where
# the isotropy index is at least grid.dexterous_threshold (0.5). Not the ratio of the two other
# questions: a longer second link reaches more area at a lower conditioning (docs/design.md).
# One job at the ratio 1/sqrt(2):
#   manip-run experiment=design/rr_dexterous_area
# The study over a2, as a grid sweep and as an Optuna study:
#   manip-run -m sweep=design/rr_dexterous_area_grid
#   manip-run -m sweep=design/rr_dexterous_area_optuna
defaults:
  - override /task: workspace
  - override /arm: rr
  - override /metric: isotropy

arm:
  lengths: [1.0, 0.7071067811865476]
objective: dexterous_area
grid:
  resolution: 401
  dexterous_threshold: 0.5
