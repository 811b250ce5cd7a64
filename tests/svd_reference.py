"""The four metrics from numpy's SVD: the reference the closed forms and charts are checked
against (tests/manip/test_workspace.py, tests/manip/test_selfmotion.py)."""

import numpy as np


def svd_metric(jacobian: np.ndarray, metric: str) -> np.ndarray:
    """``(..., 2, n) -> (...)``: ``metric`` of each Jacobian from its singular values."""
    sigma = np.linalg.svd(jacobian, compute_uv=False)
    big, small = sigma[..., 0], sigma[..., -1]
    with np.errstate(divide="ignore"):
        return {
            "isotropy": small / big,
            "yoshikawa": big * small,
            "condition": big / small,
            "sigma_min": small,
        }[metric]
