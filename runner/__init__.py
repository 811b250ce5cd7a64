"""runner: Hydra configs to manip jobs, Rerun recordings and parquet tables."""

import os

# One BLAS thread per process. manip's arrays are batches of 2 x n matrices, where BLAS
# threads only add overhead, and a parallel sweep (hydra/launcher=parallel) runs one process
# per core; without this each worker would start a thread per core and they would fight.
# Set before numpy is imported anywhere in runner; a user's explicit setting wins.
for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
