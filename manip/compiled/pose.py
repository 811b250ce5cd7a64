"""The 3-row pose task of one configuration, compiled: the scalar twins of the pose path of
:mod:`manip.controllers` (``damped_pseudoinverse_apply_rows``, ``_null_space_projector``),
:func:`manip.pose.homogenise` and :func:`manip.metrics.task_singular_values`.

- ``J_L = [r; J_x / L]`` (eq. P1 of :mod:`manip.pose`), ``r = ∂φ/∂q`` the orientation row;
- ``Jᵀ (J Jᵀ + λ² I)⁻¹ v`` with the 3 x 3 Gram matrix solved by Cramer's rule, and ``J⁻¹ v``
  directly for a square undamped ``J`` (Siciliano et al. 2009, eqs. 3.59, 3.52, 3.70);
- ``N = I − Jᵀ (J Jᵀ)⁻¹ J`` (eq. 3.50), the Gram matrix solved by Cramer's rule column by
  column (the reference solves it by LU: the two agree to ``ε κ(J Jᵀ)``);
- ``σ₁ ≥ σ₂ ≥ σ₃`` from the invariants of ``J Jᵀ`` as the reference has them; where the
  reference calls LAPACK's SVD (a close or small bottom pair) by one-sided Jacobi rotations
  of the rows of ``J`` (Hestenes, *J. SIAM* 6(1), 1958; Demmel & Veselić, *SIAM J. Matrix
  Anal. Appl.* 13(4), 1992): the row norms of ``J Q`` once its rows are orthogonal, accurate
  to a few ``ε σ₁`` as LAPACK's, so the two agree to about ``10⁻¹⁵ σ₁``; values below
  ``8 ε σ₁`` are snapped to 0 as the reference snaps them.
"""

from __future__ import annotations

import math

from numba import njit

from manip.compiled.chain import SINGULAR_FLOOR
from manip.compiled.linalg3 import CLOSE_PAIR, SMALL_PAIR, TINY

#: A pair of rows counts as orthogonal once ``|rᵢ · rⱼ| ≤ this · ‖rᵢ‖ ‖rⱼ‖``.
ORTHOGONAL = 1e-15
#: Sweeps of the three row pairs; Jacobi converges quadratically, a 3-row matrix in 3 to 5.
MAX_SWEEPS = 30


@njit(cache=True, inline="always")
def pose_jacobian(jac, row, length, out) -> None:
    """``out = [r; J_x / L]``, ``(3, n)``, from the position Jacobian ``jac: (2, n)``."""
    for j in range(jac.shape[1]):
        out[0, j] = row[j]
        out[1, j] = jac[0, j] / length
        out[2, j] = jac[1, j] / length


@njit(cache=True, inline="always")
def solve(a, v0: float, v1: float, v2: float, out) -> None:
    """``out = A⁻¹ v`` of ``A: (3, 3)`` by Cramer's rule, ``adj A = [b × c, c × a, a × b]``
    (:func:`manip.linalg3.solve`, sum for sum)."""
    c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
    c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    c10 = a[2, 1] * a[0, 2] - a[2, 2] * a[0, 1]
    c11 = a[2, 2] * a[0, 0] - a[2, 0] * a[0, 2]
    c12 = a[2, 0] * a[0, 1] - a[2, 1] * a[0, 0]
    c20 = a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]
    c21 = a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]
    c22 = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
    determinant = a[0, 0] * c00 + a[0, 1] * c01
    determinant = determinant + a[0, 2] * c02
    out[0] = (c00 * v0 + c10 * v1 + c20 * v2) / determinant
    out[1] = (c01 * v0 + c11 * v1 + c21 * v2) / determinant
    out[2] = (c02 * v0 + c12 * v1 + c22 * v2) / determinant


@njit(cache=True, inline="always")
def _gram(jac, damping_sq: float, gram) -> None:
    """``gram = J Jᵀ + λ² I`` of ``J: (3, n)``, each entry summed in column order."""
    n = jac.shape[1]
    for i in range(3):
        for k in range(3):
            total = jac[i, 0] * jac[k, 0]
            for j in range(1, n):
                total = total + jac[i, j] * jac[k, j]
            gram[i, k] = total
        gram[i, i] = gram[i, i] + damping_sq


@njit(cache=True, inline="always")
def damped_apply(jac, v0: float, v1: float, v2: float, damping: float, gram, weights,
                 out) -> None:  # fmt: skip
    """``out = Jᵀ (J Jᵀ + λ² I)⁻¹ v`` of ``J: (3, n)``; a square ``J`` with ``λ = 0`` solved
    directly, ``J⁻¹ v`` (:func:`manip.controllers.damped_pseudoinverse_apply_rows`);
    ``gram: (3, 3)``, ``weights: (3,)`` scratch."""
    n = jac.shape[1]
    damping_sq = damping * damping
    if n == 3 and not damping_sq > 0.0:
        solve(jac, v0, v1, v2, out)
        return
    _gram(jac, damping_sq, gram)
    solve(gram, v0, v1, v2, weights)
    for i in range(n):
        total = jac[0, i] * weights[0]
        total = total + jac[1, i] * weights[1]
        out[i] = total + jac[2, i] * weights[2]


@njit(cache=True, inline="always")
def null_space_projector(jac, gram, weights, projector) -> None:
    """``N = I − Jᵀ (J Jᵀ)⁻¹ J`` of a full-rank ``J: (3, n)`` into ``projector: (n, n)``."""
    n = jac.shape[1]
    _gram(jac, 0.0, gram)
    for j in range(n):
        solve(gram, jac[0, j], jac[1, j], jac[2, j], weights)  # column j of G⁻¹ J
        for i in range(n):
            total = jac[0, i] * weights[0]
            total = total + jac[1, i] * weights[1]
            total = total + jac[2, i] * weights[2]
            projector[i, j] = (1.0 if i == j else 0.0) - total


@njit(cache=True)
def singular_values(jac, rows, sigma) -> None:
    """``σ₁ ≥ σ₂ ≥ σ₃`` of ``J: (3, n)`` into ``sigma: (3,)``, as
    :func:`manip.metrics.task_singular_values` computes them: the invariants of ``G = J Jᵀ``
    (Smith's cubic for ``λ₁``, ``det G`` by Cauchy–Binet), and where the bottom pair is close
    or small the rows' Jacobi rotations (:func:`_jacobi_singular_values`, where the reference
    calls LAPACK's SVD); ``rows: (3, n)`` scratch."""
    n = jac.shape[1]
    g00 = g11 = g22 = g01 = g02 = g12 = 0.0
    for j in range(n):
        g00 += jac[0, j] * jac[0, j]
        g11 += jac[1, j] * jac[1, j]
        g22 += jac[2, j] * jac[2, j]
        g01 += jac[0, j] * jac[1, j]
        g02 += jac[0, j] * jac[2, j]
        g12 += jac[1, j] * jac[2, j]
    mean = (g00 + g11 + g22) / 3.0
    b00, b11, b22 = g00 - mean, g11 - mean, g22 - mean
    spread_sq = (
        b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (g01 * g01 + g02 * g02 + g12 * g12)
    ) / 6.0
    det_centred = (
        b00 * (b11 * b22 - g12 * g12)
        - g01 * (g01 * b22 - g12 * g02)
        + g02 * (g01 * g12 - b11 * g02)
    )
    spread = math.sqrt(spread_sq)
    ratio = det_centred / max(2.0 * spread_sq * spread, TINY)
    ratio = min(max(ratio, -1.0), 1.0)
    lambda_1 = max(mean + 2.0 * spread * math.cos(math.acos(ratio) / 3.0), TINY)
    determinant = 0.0
    for a in range(n):  # the 3-column minors, in the order of itertools.combinations
        for b in range(a + 1, n):
            for c in range(b + 1, n):
                minor = (
                    jac[0, a] * (jac[1, b] * jac[2, c] - jac[1, c] * jac[2, b])
                    + jac[0, b] * (jac[1, c] * jac[2, a] - jac[1, a] * jac[2, c])
                    + jac[0, c] * (jac[1, a] * jac[2, b] - jac[1, b] * jac[2, a])
                )
                determinant += minor * minor
    half_sum = 0.5 * (3.0 * mean - lambda_1)
    product = determinant / lambda_1
    discriminant = half_sum * half_sum - product
    lambda_2 = max(half_sum + math.sqrt(max(discriminant, 0.0)), 0.0)
    lambda_3 = product / lambda_2 if lambda_2 > 0.0 else 0.0
    close_bound = CLOSE_PAIR * half_sum
    if discriminant < close_bound * close_bound or lambda_2 < SMALL_PAIR * 3.0 * mean:
        _jacobi_singular_values(jac, rows, sigma)
    elif lambda_1 <= TINY:
        sigma[0] = sigma[1] = sigma[2] = 0.0
    else:
        sigma[0] = math.sqrt(lambda_1)
        sigma[1] = math.sqrt(lambda_2)
        sigma[2] = math.sqrt(min(lambda_3, lambda_2))
    floor = SINGULAR_FLOOR * sigma[0]
    for i in range(3):
        if sigma[i] <= floor:
            sigma[i] = 0.0


@njit(cache=True)
def _jacobi_singular_values(jac, rows, sigma) -> None:
    """``σ₁ ≥ σ₂ ≥ σ₃`` of ``J: (3, n)`` by one-sided Jacobi rotations of its rows."""
    n = jac.shape[1]
    for i in range(3):
        for j in range(n):
            rows[i, j] = jac[i, j]
    for _ in range(MAX_SWEEPS):
        rotated = False
        for first, second in ((0, 1), (0, 2), (1, 2)):
            alpha = 0.0
            beta = 0.0
            gamma = 0.0
            for j in range(n):
                alpha += rows[first, j] * rows[first, j]
                beta += rows[second, j] * rows[second, j]
                gamma += rows[first, j] * rows[second, j]
            if gamma == 0.0 or abs(gamma) <= ORTHOGONAL * math.sqrt(alpha * beta):
                continue
            rotated = True
            zeta = (beta - alpha) / (2.0 * gamma)
            tangent = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
            cosine = 1.0 / math.sqrt(1.0 + tangent * tangent)
            sine = cosine * tangent
            for j in range(n):
                a = rows[first, j]
                b = rows[second, j]
                rows[first, j] = cosine * a - sine * b
                rows[second, j] = sine * a + cosine * b
        if not rotated:
            break
    for i in range(3):
        total = 0.0
        for j in range(n):
            total += rows[i, j] * rows[i, j]
        sigma[i] = math.sqrt(total)
    # Largest first (three values: a sorting network).
    for a, b in ((0, 1), (1, 2), (0, 1)):
        if sigma[a] < sigma[b]:
            sigma[a], sigma[b] = sigma[b], sigma[a]


@njit(cache=True, inline="always")
def metric_of(code: int, sigma) -> float:
    """The metric numbered ``code`` (sorted names: condition, isotropy, sigma_min, yoshikawa)
    of the singular values ``sigma: (3,)`` (:mod:`manip.metrics`, ``of_singular_values``)."""
    largest, smallest = sigma[0], sigma[2]
    if code == 0:  # condition
        condition = largest / smallest if smallest > 0.0 else math.inf
        return condition if condition >= 1.0 else 1.0
    if code == 1:  # isotropy
        ratio = smallest / largest if largest > 0.0 else 0.0
        return ratio if ratio <= 1.0 else 1.0
    if code == 2:
        return smallest
    return sigma[0] * sigma[1] * sigma[2]


@njit(cache=True, inline="always")
def tip_angle(q, row) -> float:
    """``φ = wrap(r · q)`` (:func:`manip.pose_tracking.tip_angle`), unwrapped."""
    total = 0.0
    for j in range(q.shape[0]):
        total += q[j] * row[j]
    return total
