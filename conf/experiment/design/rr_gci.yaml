# @package _global_
# Design: the RR arm's link ratio a2/a1 (a1 = 1) with the largest global conditioning index,
# the mean isotropy index over the reachable workspace (Gosselin & Angeles 1991; docs/design.md).
# One job at the ratio 1/sqrt(2):
#   manip-run experiment=design/rr_gci
# The study over a2, as a grid sweep and as an Optuna study:
#   manip-run -m sweep=design/rr_gci_grid
#   manip-run -m sweep=design/rr_gci_optuna
defaults:
  - override /task: workspace
  - override /arm: rr
  - override /metric: isotropy

arm:
  lengths: [1.0, 0.7071067811865476]
objective: gci
grid:
  resolution: 401
