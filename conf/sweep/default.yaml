# @package _global_
# No sweep preset: manip's sweeper (hydra/sweeper=manip, conf/hydra/sweeper/manip.yaml), with the
# sweep given on the command line (manip-run -m arm=rr,rp ...). A sweep preset sets its own
# sweeper the same way (an Optuna study: override /hydra/sweeper: optuna); hydra/sweeper=...
# on the command line overrides either.
defaults:
  - override /hydra/sweeper: manip
