"""Whether the compiled ascent fits a self-motion search, and the call into it (no numba here
until :func:`ascend` runs).

The kernel (:mod:`manip.compiled.selfmotion`) knows the four built-in metrics' values and
ascent weights (:mod:`manip.metrics`) and the joint limits of arms in relative angles; a metric
a plugin registers, or an arm with restricting limits in absolute link angles (whose limits
are checked on the assembled configuration), runs the NumPy reference.
"""

from __future__ import annotations

import numpy as np

from manip.arm import Arm
from manip.metrics import METRICS

#: The metrics the kernel computes, numbered as :func:`manip.compiled.chain.metric_of`.
KERNEL_METRICS = {"condition": 0, "isotropy": 1, "sigma_min": 2, "yoshikawa": 3}
_BUILT_IN = {name: METRICS[name] for name in KERNEL_METRICS}


def supports_self_motion(arm: Arm, metric: str) -> bool:
    """Whether the compiled ascent fits ``arm`` and ``metric`` (the metric still the built-in
    one of that name; in absolute angles, no restricting limit)."""
    if metric not in KERNEL_METRICS or METRICS.get(metric) is not _BUILT_IN[metric]:
        return False
    if arm.dof > 129:  # the kernel's sums are NumPy's pairwise ones up to 128 terms
        return False
    return arm.angle_convention == "relative" or not bool(arm.restricting.any())


def ascend(
    arm: Arm,
    metric: str,
    reduce: str,
    score: np.ndarray,
    d: np.ndarray,
    branch: np.ndarray,
    targets: np.ndarray,
    steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`manip.selfmotion._ascend` on the compiled kernel: the rows' final score, distal
    joints and whether each converged."""
    from manip.compiled.cache import load_selfmotion
    from manip.selfmotion import _relative_limits

    kernel = load_selfmotion()
    limits = np.array(_relative_limits(arm), dtype=float)
    distal = limits[2:]
    full_turn = distal[:, 1] - distal[:, 0] >= 2.0 * np.pi - 1e-12
    lower = np.array([lo for lo, _ in arm.limits], dtype=float)
    upper = np.array([hi for _, hi in arm.limits], dtype=float)
    score = np.array(score, dtype=float)
    d = np.array(d, dtype=float, order="C")
    converged = kernel.ascend(
        np.asarray(arm.lengths, dtype=float),
        arm.angle_convention == "relative",
        np.asarray(arm.restricting, dtype=np.bool_),
        lower,
        upper,
        np.ascontiguousarray(distal[:, 0]),
        np.ascontiguousarray(distal[:, 1]),
        ~full_turn,
        full_turn,
        1e-14 * float(np.sum(arm.lengths)),
        KERNEL_METRICS[metric],
        1.0 if reduce == "max" else -1.0,
        score,
        d,
        np.ascontiguousarray(branch, dtype=float),
        np.ascontiguousarray(targets, dtype=float),
        int(steps),
    )
    return score, d, converged
