# @package _global_
# The grid sweep of design/rr_isotropy: a2 from 0.30 to 1.50 in steps of 0.05 (a1 = 1), 25 jobs,
# each reporting the largest isotropy index.
#   manip-run -m sweep=design/rr_isotropy_grid
# Figures and numbers of docs/design.md: uv run python -m studies.design.figures outputs/multirun/design
defaults:
  - /experiment/design/rr_isotropy
  - override /hydra/sweeper: manip

hydra:
  sweep:
    dir: outputs/multirun/design/rr_isotropy_grid/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweeper:
    params:
      arm.lengths.1: 0.30,0.35,0.40,0.45,0.50,0.55,0.60,0.65,0.70,0.75,0.80,0.85,0.90,0.95,1.00,1.05,1.10,1.15,1.20,1.25,1.30,1.35,1.40,1.45,1.50
