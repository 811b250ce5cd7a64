# @package _global_
# Design: the RR arm's link ratio a2/a1 (a1 = 1) whose best configuration is the most isotropic.
# Salisbury & Craig 1982: isotropic (isotropy index 1) only for a2/a1 = 1/sqrt(2), at q2 = ±135°.
# One job at the ratio 1/sqrt(2):
#   manip-run experiment=design/rr_isotropy
# The study over a2, as a grid sweep and as an Optuna study (docs/design.md):
#   manip-run -m sweep=design/rr_isotropy_grid
#   manip-run -m sweep=design/rr_isotropy_optuna
defaults:
  - override /task: workspace
  - override /arm: rr
  - override /metric: isotropy

arm:
  lengths: [1.0, 0.7071067811865476]
objective: max
grid:
  resolution: 401
