"""The layout of the compiled loop's state and records (no numba here): the columns of the
per-rollout statistics and of the recorded samples (:mod:`manip.compiled.engine`)."""

from __future__ import annotations

import numpy as np

# Columns of the float statistics, ``totals: (R, TOTALS)``.
(ERROR_FIRST, ERROR_LAST, ERROR_MAX, ERROR_SQUARES, QDOT_MAX, SIGMA_MIN, METRIC_MIN,
 METRIC_SUM, YOSHIKAWA_MIN, YOSHIKAWA_SUM, SECONDARY_FIRST, SECONDARY_LAST,
 SECONDARY_MAX, ORIENTATION_LAST, ORIENTATION_MAX) = range(15)  # fmt: skip
TOTALS = 15  # the last two, |wrap(φ_d − φ)|, under a pose task only
# Columns of the integer statistics, ``counts: (R, COUNTS)``.
(SINGULAR_STEPS, NEAR_SINGULAR_STEPS, SPEED_JUMP_STEPS, LIMIT_STEPS, SINCE_CYCLE_END,
 LAST_CYCLE_SINGULAR, CYCLE_ENDS) = range(7)  # fmt: skip
COUNTS = 7
# Columns of the recorded scalars, ``scalars: (K, S, SCALARS)`` and flags ``(K, S, FLAGS)``.
SIGMA, SECONDARY, METRIC, YOSHIKAWA, ERROR_NORM, PHI, PHI_DESIRED = range(7)
SCALARS = 7  # the tip angle and its desired value under a pose task only
NEAR_SINGULAR, SPEED_JUMP, AT_LIMIT = range(3)
FLAGS = 3


def initial_totals(count: int) -> tuple[np.ndarray, np.ndarray]:
    """``totals`` and ``counts`` before the first sample."""
    totals = np.zeros((count, TOTALS))
    for column in (ERROR_MAX, QDOT_MAX, SECONDARY_MAX, ORIENTATION_MAX):
        totals[:, column] = -np.inf
    for column in (SIGMA_MIN, METRIC_MIN, YOSHIKAWA_MIN):
        totals[:, column] = np.inf
    counts = np.zeros((count, COUNTS), dtype=np.int64)
    counts[:, LAST_CYCLE_SINGULAR] = -1
    return totals, counts


