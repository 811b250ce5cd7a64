"""Conditioning metrics of a 2 x n position Jacobian, closed form.

With ``σ₁ ≥ σ₂`` the singular values of ``J`` (the square roots of the eigenvalues of
the 2 x 2 matrix ``J Jᵀ``, see :mod:`manip.linalg`):

- isotropy index ``σ₂ / σ₁`` in ``[0, 1]`` (1 at an isotropic configuration);
- Yoshikawa's manipulability ``w = √det(J Jᵀ) = σ₁ σ₂`` (Yoshikawa 1985, eq. 6);
- condition number ``σ₁ / σ₂`` in ``[1, ∞]``;
- smallest singular value ``σ₂``.

At a singular configuration ``σ₂`` is exactly 0: values below the rounding floor
``8 ε σ₁`` — where no digit of ``σ₂`` is significant — are snapped to 0, so the metrics
are exactly 0 (or ``inf`` for the condition number) and never NaN. A zero Jacobian
(``σ₁ = 0``, e.g. all links of zero length) has isotropy 0 and condition ``inf``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np

from manip.errors import ManipError
from manip.linalg import gram_eigenvalues

MetricName = Literal["isotropy", "yoshikawa", "condition", "sigma_min"]

#: Relative rounding floor below which the small singular value is reported as 0.
SINGULAR_FLOOR = 8.0 * np.finfo(float).eps


def singular_values(jacobian: np.ndarray) -> np.ndarray:
    """``(σ₁, σ₂)``, largest first, of ``J: (..., 2, n)``; returns ``(..., 2)``."""
    lambda_max, lambda_min = gram_eigenvalues(jacobian)
    sigma_max = np.sqrt(lambda_max)
    sigma_min = np.sqrt(np.maximum(lambda_min, 0.0))
    sigma_min = np.where(sigma_min <= SINGULAR_FLOOR * sigma_max, 0.0, sigma_min)
    return np.stack([sigma_max, sigma_min], axis=-1)


def isotropy_index(jacobian: np.ndarray) -> np.ndarray:
    """``σ_min / σ_max`` of ``J: (..., 2, n)``; 0 for a zero Jacobian. Returns ``(...)``."""
    sigma = singular_values(jacobian)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(sigma[..., 0] > 0.0, sigma[..., 1] / sigma[..., 0], 0.0)


def yoshikawa_manipulability(jacobian: np.ndarray) -> np.ndarray:
    """``√det(J Jᵀ) = σ₁ σ₂`` of ``J: (..., 2, n)``. Returns ``(...)``."""
    sigma = singular_values(jacobian)
    return sigma[..., 0] * sigma[..., 1]


def condition_number(jacobian: np.ndarray) -> np.ndarray:
    """``σ_max / σ_min`` of ``J: (..., 2, n)``; ``inf`` at a singularity. Returns ``(...)``."""
    sigma = singular_values(jacobian)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(sigma[..., 1] > 0.0, sigma[..., 0] / sigma[..., 1], np.inf)


def smallest_singular_value(jacobian: np.ndarray) -> np.ndarray:
    """``σ_min`` of ``J: (..., 2, n)``. Returns ``(...)``."""
    return singular_values(jacobian)[..., 1]


METRICS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "isotropy": isotropy_index,
    "yoshikawa": yoshikawa_manipulability,
    "condition": condition_number,
    "sigma_min": smallest_singular_value,
}


def metric_function(name: str) -> Callable[[np.ndarray], np.ndarray]:
    """The metric called ``name``; raises :class:`ManipError` listing the known names."""
    try:
        return METRICS[name]
    except KeyError:
        raise ManipError(f"metric: {name!r} is not one of {sorted(METRICS)}") from None
