# @package _global_
# The Optuna study of design/rr_dexterous_area: 30 trials of a2 in [0.3, 1.5] (a1 = 1), maximising
# the area where the isotropy index is at least 0.5 (TPE sampler, seeded); the best trial is in
# <sweep>/optimization_results.yaml.
#   manip-run -m sweep=design/rr_dexterous_area_optuna
defaults:
  - /experiment/design/rr_dexterous_area
  - override /hydra/sweeper: optuna

hydra:
  sweep:
    dir: outputs/multirun/design/rr_dexterous_area_optuna/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweeper:
    direction: maximize
    n_trials: 30
    sampler:
      seed: 0
    params:
      arm.lengths.1: interval(0.3, 1.5)
