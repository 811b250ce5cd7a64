"""Closed-form linear algebra on batches of 3 x 3 matrices.

The augmented Jacobian ``J_a = [J; C]`` of a 3-joint arm with one constraint row is 3 x 3.
Batched LAPACK (``np.linalg.solve``, ``eigvalsh``) costs about a microsecond per tiny matrix,
far more than the arithmetic, so a batch is handled here by elementwise formulas.

Layout: the ``*_of_entries`` functions take ``entries: (3, 3, N)`` — row, column, then a flat
batch — so that every entry, row or column is a contiguous block of the batch and each formula
is a few passes over whole ``(3, 3, N)`` or ``(3, N)`` stacks rather than many passes over
strided views (at ~1 µs a NumPy call, the number of calls matters as much as the arithmetic);
:func:`solve` and :func:`smallest_singular_value` are the same for the usual leading batch
dimensions, ``(..., 3, 3)``.

- Solve (Cramer's rule with cross products): ``adj A = [b × c, c × a, a × b]`` (as columns)
  for rows ``a, b, c``, ``det A = a · (b × c)`` and ``A⁻¹ y = adj A · y / det A``.
- Smallest singular value: from the invariants of ``G = A Aᵀ`` and ``det A`` where that is
  accurate, else by deflating one eigenvector of ``G`` and measuring ``A`` itself
  (:func:`smallest_singular_value_of_entries`).
"""

from __future__ import annotations

import numpy as np

#: Index pairs of the cross product: ``(x × y)ᵢ = x_{i+1} y_{i+2} − x_{i+2} y_{i+1}``.
_NEXT = np.array([1, 2, 0])
_AFTER = np.array([2, 0, 1])
_TINY = np.finfo(float).tiny


def cross(x: np.ndarray, y: np.ndarray, axis: int = 0) -> np.ndarray:
    """``x × y`` with the 3 components along ``axis`` (0: ``(3, N)``; ``np.cross`` is slower)."""
    if axis == 0:
        return x[_NEXT] * y[_AFTER] - x[_AFTER] * y[_NEXT]
    index = (slice(None),) * axis
    return x[(*index, _NEXT)] * y[(*index, _AFTER)] - x[(*index, _AFTER)] * y[(*index, _NEXT)]


def adjugate_of_entries(entries: np.ndarray, count: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """The first ``count ≥ 1`` columns of ``adj A``, ``(count, 3, N)``, and ``det A``, ``(N,)``.

    ``entries: (3, 3, N)``. Column ``i`` of ``adj A`` is the cross product of the other two
    rows in cyclic order, ``adj A = [b × c, c × a, a × b]`` for rows ``a, b, c``, so that
    ``A adj A = det A · I`` (``a · (b × c) = det A``, ``a · (a × b) = 0``).
    """
    columns = cross(entries[_NEXT[:count]], entries[_AFTER[:count]], axis=1)  # (count, 3, N)
    determinant = _total(entries[0] * columns[0])  # (N,)
    return columns, determinant


def solve_of_entries(entries: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(A⁻¹ y, det A)`` by Cramer's rule; ``entries: (3, 3, N)``, ``y: (k, N)``.

    Only the first ``k ≤ 3`` components of ``y`` are given; the rest are zero (the constraint
    rows of an augmented Jacobian), so their adjugate columns are not used. The caller keeps
    ``det A`` away from 0. Against 40-digit references (mpmath) on random matrices of
    condition up to 10⁴ its forward error was that of LU with partial pivoting
    (``np.linalg.solve``): below ``ε κ₂(A)`` for both, the largest 1.8 x 10⁻¹³.
    """
    columns, determinant = adjugate_of_entries(entries, rhs.shape[0])
    solution = _total(columns * rhs[:, None])  # (3, N)
    return solution / determinant, determinant


#: Bottom pair closer than this relative gap, ``(λ₂ − λ₃) / (λ₂ + λ₃)``: split it robustly.
CLOSE_PAIR = 0.25
#: ``λ₂ / tr G`` below this (two small singular values): robustly too.
SMALL_PAIR = 1.0 / 64.0


def smallest_singular_value_of_entries(
    entries: np.ndarray, determinant: np.ndarray | None = None
) -> np.ndarray:
    """``σ_min`` of ``A`` given as ``entries: (3, 3, N)``; returns ``(N,)``.

    ``determinant``: ``det A`` if the caller has it (:func:`solve_of_entries`), else computed.

    With ``λ₁ ≥ λ₂ ≥ λ₃`` the eigenvalues of ``G = A Aᵀ`` (``σᵢ²``):

    1. ``λ₁`` by the trigonometric solution of the characteristic cubic (Smith, *Comm. ACM*
       4(4), 1961, 168): with ``m = tr G / 3``, ``B = G − m I``, ``p = ‖B‖_F² / 6`` and
       ``r = det B / (2 p^{3/2})`` clipped to ``[−1, 1]``, the eigenvalues are
       ``m + 2 √p cos(arccos(r)/3 + 2πk/3)``, ``λ₁`` for ``k = 0``.
    2. The other two from their sum and product, ``λ₂ + λ₃ = tr G − λ₁`` and
       ``λ₂ λ₃ = det² A / λ₁``: ``λ₂ = s/2 + √(s²/4 − λ₂λ₃)`` (no cancellation) and
       ``σ²_min = λ₃ = det² A / (λ₁ λ₂)``, relative to ``det A`` itself, so accurate to
       ``O(ε σ_max)`` absolute near a singularity. The product ``λ₁ λ₂`` is stationary in an
       error of ``λ₁`` where ``λ₁ ≈ λ₂`` (its derivative is ``λ₂ (λ₁ − λ₂) / (λ₃ − λ₂)``),
       where the trigonometric ``λ₁`` alone would lose half its digits.
    3. What invariants cannot do is split a close pair ``λ₂ ≈ λ₃``: the discriminant loses
       half the digits, so where the relative gap is below :data:`CLOSE_PAIR` (or ``λ₂`` is
       below :data:`SMALL_PAIR` ``tr G``, where ``tr G − λ₁`` would lose them) the rollout
       takes :func:`_robust_smallest_singular_value`, measured on ``A`` after deflating one
       eigenvector. Otherwise the relative error of step 2 is ``≲ ε ((λ₂ + λ₃)/(λ₂ − λ₃) +
       tr G / λ₂)``, a few ``ε``.

    Either way about ``ε σ_max`` absolute and ``O(ε κ)`` relative error, also near a
    singularity and for close singular values. ``√λ_min`` from a symmetric eigensolver of
    ``G`` (``np.linalg.eigvalsh``) has an absolute error of up to ``ε σ_max² / σ_min`` instead
    (``√ε σ_max`` at a singularity).
    """
    if determinant is None:
        determinant = adjugate_of_entries(entries, 1)[1]
    gram = np.einsum("ikn,jkn->ijn", entries, entries)  # (3, 3, N) G = A Aᵀ
    mean = _total(gram.reshape(9, -1)[::4]) * (1.0 / 3.0)  # (N,) tr G / 3
    centred = _minus_diagonal(gram, mean)  # (3, 3, N) B = G − m I
    spread_sq = np.add.reduce(centred * centred, axis=(0, 1)) * (1.0 / 6.0)  # (N,) p
    # det B = tr(B³) / 3 for a traceless B (Cayley–Hamilton); the rounding of tr B adds an
    # error of the order of that already in B's entries (ε m each), in 3 calls instead of 9.
    cube = np.einsum("ikn,kjn->ijn", centred, centred) * centred  # (3, 3, N) (B²)ᵢⱼ Bⱼᵢ
    det_centred = np.add.reduce(cube, axis=(0, 1)) * (1.0 / 3.0)  # (N,)
    spread = np.sqrt(spread_sq)
    # p = 0 (G = m I, any vector an eigenvector) gives 0 / tiny = 0 instead of 0 / 0.
    ratio = det_centred / np.maximum(2.0 * spread_sq * spread, _TINY)
    ratio = np.minimum(np.maximum(ratio, -1.0), 1.0)
    angle = np.arccos(ratio) * (1.0 / 3.0)  # (N,) φ
    lambda_1 = np.maximum(mean + 2.0 * spread * np.cos(angle), _TINY)
    half_sum = 0.5 * (3.0 * mean - lambda_1)  # (λ₂ + λ₃) / 2
    product = determinant * determinant / lambda_1  # λ₂ λ₃
    discriminant = half_sum * half_sum - product  # ((λ₂ − λ₃) / 2)²
    lambda_2 = np.maximum(half_sum + np.sqrt(np.maximum(discriminant, 0.0)), _TINY)
    sigma_min = np.sqrt(product / lambda_2)
    # (λ₂ − λ₃) < CLOSE_PAIR (λ₂ + λ₃)  ⇔  discriminant < (CLOSE_PAIR · half_sum)².
    close = (discriminant < (CLOSE_PAIR * half_sum) ** 2) | (lambda_2 < SMALL_PAIR * 3.0 * mean)
    if close.any():
        sigma_min[close] = _robust_smallest_singular_value(
            entries[:, :, close], centred[:, :, close], spread[close], ratio[close]
        )
    return sigma_min


def _robust_smallest_singular_value(
    entries: np.ndarray, centred: np.ndarray, spread: np.ndarray, ratio: np.ndarray
) -> np.ndarray:
    """``σ_min`` for ``entries: (3, 3, N)``, given ``B = G − m I``, ``√p`` and ``r``.

    1. Of the eigenvalues ``m + 2 √p cos(arccos(r)/3 + 2πk/3)``, the largest (``k = 0``) is the
       one farther from the other two for ``r > 0``, otherwise the smallest (``k = 1``); that
       one is accurate to ``O(ε ‖G‖)`` (Eberly, *A Robust Eigensolver for 3 x 3 Symmetric
       Matrices*, Geometric Tools, 2014, §2).
    2. Its unit eigenvector ``u``: the longest cross product of two rows of ``G − λ I``
       (which span the complement of ``u``; Eberly 2014, §2.2).
    3. Two upper bounds on ``σ_min``, each exact for the exact ``u`` of its case: ``‖Aᵀ u‖``
       (``u = u₃``), and the smaller singular value of the 2 x 3 ``W = [w₂ w₃]ᵀ A`` with
       ``(u, w₂, w₃)`` orthonormal (``u = u₁``: ``W`` has singular values ``σ₂, σ₃``; by Cauchy
       interlacing it is ``≥ σ₃`` for any unit ``u``), ``σ²_min(W) = det(W Wᵀ) / λ_max`` with
       ``det(W Wᵀ) = ‖w₂ᵀA × w₃ᵀA‖²`` (Cauchy–Binet) and the closed-form 2 x 2 ``λ_max`` of
       :mod:`manip.linalg`, both free of cancellation. The result is the smaller bound.

    An error in ``u`` enters only to second order, and the 2 x 2 problem splits a close pair
    from matrix entries rather than from invariants.
    """
    # φ for k = 0 where r > 0, φ + 2π/3 (k = 1) elsewhere.
    angle = np.arccos(ratio) * (1.0 / 3.0) + (ratio <= 0.0) * (2.0 * np.pi / 3.0)
    shifted = _minus_diagonal(centred, 2.0 * spread * np.cos(angle))  # (3, 3, N) G − λ I
    candidates = cross(shifted[[0, 0, 1]], shifted[[1, 2, 2]], axis=1)  # (3 pairs, 3, N)
    lengths = np.add.reduce(candidates * candidates, axis=1)  # (3, N)
    # The longest by comparisons: argmax and take_along_axis cost several times more here.
    first = (lengths[0] >= lengths[1]) & (lengths[0] >= lengths[2])  # (N,)
    second = ~first & (lengths[1] >= lengths[2])
    u = np.where(first, candidates[0], np.where(second, candidates[1], candidates[2]))  # (3, N)
    length = np.where(first, lengths[0], np.where(second, lengths[1], lengths[2]))  # (N,)
    # Every row of G − λ I zero (G = m I): any unit vector, here e₀.
    degenerate = length == 0.0
    u[0] += degenerate
    u /= np.sqrt(length + degenerate)

    image = _total(entries * u[:, None])  # (3, N) Aᵀ u = Σᵢ uᵢ (row i)
    bound_u = np.sqrt(_total(image * image))  # (N,)

    basis = _orthonormal_complement(u)  # (2, 3, N) rows w₂, w₃
    w = np.add.reduce(basis[:, :, None] * entries[None], axis=1)  # (2, 3, N) W = [w₂ w₃]ᵀ A
    yy, zz = np.add.reduce(w * w, axis=1)  # (N,) each
    yz = _total(w[0] * w[1])
    half_difference = 0.5 * (yy - zz)
    lambda_max = 0.5 * (yy + zz) + np.sqrt(half_difference * half_difference + yz * yz)
    minor = cross(w[0], w[1])  # (3, N)
    # W = 0 (A of rank one, u its row direction) gives 0 / tiny = 0.
    lambda_min = _total(minor * minor) / np.maximum(lambda_max, _TINY)
    return np.minimum(bound_u, np.sqrt(lambda_min))


def _minus_diagonal(matrix: np.ndarray, value: np.ndarray) -> np.ndarray:
    """``M − v I`` for ``M: (3, 3, N)``, ``v: (N,)``; a copy.

    Through the flat diagonal ``(0, 4, 8)``: ``M − v · eye`` would broadcast the identity
    with a zero stride, several times slower.
    """
    result = matrix.copy()
    result.reshape(9, -1)[::4] -= value
    return result


def _total(stack: np.ndarray) -> np.ndarray:
    """Sum over the first axis (``np.add.reduce``: ``np.sum``'s wrapper costs more than the sum)."""
    return np.add.reduce(stack, axis=0)


def _orthonormal_complement(u: np.ndarray) -> np.ndarray:
    """Rows ``w₂, w₃``, ``(2, 3, N)``, completing the unit ``u: (3, N)`` to an orthonormal
    basis, without branches or normalisation.

    Duff, Burgess, Christensen, Hery, Kensler, Liani & Villemin, "Building an Orthonormal
    Basis, Revisited", *JCGT* 6(1), 2017, listing 3 (Frisvad's construction with the sign fix).
    """
    x, y, z = u
    sign = np.copysign(1.0, z)
    a = -1.0 / (sign + z)
    b = x * y * a
    basis = np.empty((2, *u.shape))
    basis[0, 0] = 1.0 + sign * x * x * a
    basis[0, 1] = sign * b
    basis[0, 2] = -sign * x
    basis[1, 0] = b
    basis[1, 1] = sign + y * y * a
    basis[1, 2] = -y
    return basis


def _entries(matrix: np.ndarray) -> tuple[np.ndarray, tuple[int, ...]]:
    """``(..., 3, 3) -> (3, 3, N)`` (a copy) and the batch shape ``(...)``."""
    matrix = np.asarray(matrix, dtype=float)
    batch = matrix.shape[:-2]
    return np.ascontiguousarray(np.moveaxis(matrix.reshape(-1, 3, 3), 0, -1)), batch


def solve(matrix: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``A⁻¹ y`` for ``A: (..., 3, 3)``, ``y: (..., 3)`` by Cramer's rule; returns ``(..., 3)``."""
    entries, batch = _entries(matrix)
    rhs = np.broadcast_to(np.asarray(rhs, dtype=float), (*batch, 3)).reshape(-1, 3).T  # (3, N)
    solution, _ = solve_of_entries(entries, rhs)
    return solution.T.reshape(*batch, 3)


def smallest_singular_value(matrix: np.ndarray) -> np.ndarray:
    """``σ_min`` of ``A: (..., 3, 3)``; returns ``(...)``. See
    :func:`smallest_singular_value_of_entries`."""
    entries, batch = _entries(matrix)
    return smallest_singular_value_of_entries(entries).reshape(batch)
