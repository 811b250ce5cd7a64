# Jobs in parallel on this machine, one process per core (hydra-joblib-launcher, loky).
#   manip-run -m hydra/launcher=parallel arm=rr,rp metric=isotropy,yoshikawa
# runner pins BLAS to one thread per process (runner/__init__.py), so workers don't fight.
defaults:
  - joblib

# -1: as many workers as cores; set a number to leave cores free.
n_jobs: -1
backend: loky
