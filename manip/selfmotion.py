"""The best value of a metric over the self-motion of a redundant revolute chain, per point.

A chain of ``n ≥ 3`` revolute joints reaches a point ``p`` of its workspace with an
``(n − 2)``-dimensional family of configurations, its self-motion. :func:`best_over_self_motion`
finds, for a batch of points at once, the configuration of that family where the metric is
largest (or smallest), at a cost linear in the number of points, the sampling budget and the
ascent steps — not exponential in ``n`` as a full grid over the distal joints is.

The distal chart
----------------
Planar vectors are complex numbers here: ``e^{i c}`` is the unit vector at the angle ``c``.
Fix the relative distal joints ``d = (q₃, …, qₙ)``. In the frame of link 2, link ``i ≥ 2``
points along ``e^{i cᵢ}`` with ``c₂ = 0`` and ``cᵢ = q₃ + … + qᵢ``, and the tails of the chain

    t′ⱼ = Σ_{i ≥ j} aᵢ e^{i cᵢ},   j = 2 … n,                                               (1)

are fixed; links 2 … n form one rigid link ``v = t′₂`` of length ``ℓ = |v|`` at the angle
``β = arg v`` to link 2. The arm is then an RR arm ``(a₁, ℓ)``, whose closed-form IK (both
elbow branches ``s = ±1``) places the point ``p`` at radius ``r`` and bearing ``θ``:

    cos γ = (r² − a₁² − ℓ²) / (2 a₁ ℓ),   γ = s arccos(cos γ),   q₂ = γ − β,
    q₁ = θ − atan2(ℓ sin γ, a₁ + ℓ cos γ)                                                   (2)

(reachable iff ``|a₁ − ℓ| ≤ r ≤ a₁ + ℓ``; the law of cosines, as in :func:`manip.arm.rr_elbow`).
Every ``(d, s)`` with a reachable ``p`` is one configuration of the self-motion, exactly on
``p``: these are the chart's coordinates, and the search moves in them.

The metric in the chart
-----------------------
A revolute column of the position Jacobian is the tail beyond the joint turned by 90°,
``Jⱼ = P tⱼ`` with ``P = [[0, −1], [1, 0]]`` (Siciliano et al., *Robotics*, 2009, eq. 3.30,
for planar joints; :meth:`manip.arm.Arm.jacobian`), and in absolute link angles
``J_abs,ⱼ = P lⱼ`` with ``lⱼ = aⱼ e^{i φⱼ}`` the link itself. ``J Jᵀ = P T Pᵀ`` with
``T = Σⱼ tⱼ tⱼᵀ`` (``Σⱼ lⱼ lⱼᵀ``), and turning every vector into the frame of link 2 leaves
the eigenvalues of ``T``, hence every metric, unchanged. In that frame link 1 is
``u = a₁ e^{−i q₂}`` and the first tail ``w = t′₁ = u + v`` (``|w| = r``), so

    T′ = S(d) + w wᵀ,   S(d) = Σ_{j ≥ 2} t′ⱼ t′ⱼᵀ            (relative angles),
    T′ = S(d) + u uᵀ,   S(d) = Σ_{j ≥ 2} aⱼ² e^{i cⱼ} e^{i cⱼ}ᵀ   (absolute angles).       (3)

``S`` depends on the distal sample only: evaluating a sample at a point costs a handful of
operations whatever ``n`` is. The metric is a function of ``λ_max`` and ``det`` of ``T′``
(:mod:`manip.metrics`).

The search
----------
1. **Samples.** ``samples`` distal samples ``d`` of a Halton sequence over the distal
   joints' limits (eqs. 5, 7), plus the stretched distal chain ``d = 0`` (the only one that
   reaches the outer rim), each on both branches at every point; the ``starts`` best
   ``(d, s)`` of each point are kept. A point that fewer than ``starts`` samples reach (near
   the rim, or the base itself, which only ``ℓ = a₁`` reaches) gets samples moved onto a
   distal length that reaches it (eq. 6) as well.
2. **Ascent.** From each start, at most ``refine_steps`` quasi-Newton (BFGS) steps up the
   metric's ascent objective in ``d`` on the same branch (the gradient of eq. 4; see
   :func:`_ascend`), a step taken only when the metric improves. Re-solving eq. 2 after each
   step keeps the configuration exactly on its point; a step whose distal length leaves the
   lengths that reach the point is moved back onto them (eq. 6), a distal joint with limits
   stops at them.
3. **Spread.** Each point tries its grid neighbours' best configurations as starts and
   climbs from any that beats its own, pass after pass, so that a basin one point found
   reaches the points around it.

Each point keeps its best configuration over samples, starts and neighbours: the map is
never worse than the samples alone. Every step of the search is one vectorised pass over a
block of points: the cost is linear in the points, the samples and the steps, and the
per-point work grows linearly with ``n`` (eq. 4) — not like the ``samples^(n − 2)`` of a full
grid over the distal joints.

The gradient
------------
The metric's smooth *ascent objective* ``f(T′)`` has the metric's maximisers: ``det`` for
Yoshikawa's measure; ``4 det / tr²`` (``= 4ι²/(1 + ι²)²``, increasing in the isotropy index
``ι = σ_min/σ_max``, smooth where ``ι`` has a kink at ``ι = 1``) for the isotropy index, and
its negative for the condition number (``1/ι``: a larger condition number is a smaller ``ι``,
so its largest value over the self-motion is the least isotropic configuration); for ``σ_min``
``tr/2 − √(((a − c)/2)² + b² + ε²)``, ``ε = 10⁻⁵ tr``, ``λ_min`` with its kink at isotropic
configurations rounded off. With ``W = ∂f/∂T′`` (symmetric, ``df = tr(W dT′)``) and, for
``k ≥ 3``, ``∂t′ⱼ/∂qₖ = P t′_{max(j, k)}`` (eq. 1), ``∂lⱼ/∂qₖ = [j ≥ k] P lⱼ``,
``∂u/∂qₖ = −(∂q₂/∂qₖ) P u``, and ``q₂`` following from ``|w| = r`` (implicit function theorem)

    ∂q₂/∂qₖ = (w × t′ₖ) / (w × u),   a × b = a_x b_y − a_y b_x,

the chart gradient is, for ``k = 3 … n``,

    relative:  ∂f/∂qₖ = 2 [ Σ_{2 ≤ j < k} W t′ⱼ · P t′ₖ + Σ_{j ≥ k} W t′ⱼ · P t′ⱼ
                            + W w · (P t′ₖ − (∂q₂/∂qₖ) P u) ],
    absolute:  ∂f/∂qₖ = 2 [ Σ_{j ≥ k} W lⱼ · P lⱼ − (∂q₂/∂qₖ) W u · P u ],                (4)

``O(n)`` per configuration with a prefix and a suffix sum. ``w × u = v × u`` vanishes where
the RR arm ``(a₁, ℓ)`` is stretched or folded: the chart's edge, where its two branches meet.

The Halton sequence (Halton 1960) takes, for dimension ``m`` with the ``m``-th prime ``bₘ``,
the radical inverse of the sample index ``i = Σₖ dₖ bₘᵏ``:

    hₘ(i) = Σₖ dₖ bₘ^{−k−1} ∈ [0, 1),                                                    (5)

mapped to a joint by ``lo + h (hi − lo)``, or, for a full turn, to ``2π h`` wrapped to
``(−π, π]``, after the turn of eq. 7 (:func:`distal_samples`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from manip.arm import Arm, wrap_angle
from manip.errors import ManipError
from manip.linalg import gram_max
from manip.metrics import (
    METRICS,
    AscentWeights,
    metric_of_invariants,
    snapped_determinant,
)

Reduce = Literal["max", "min"]
#: What runs the ascent: this module's NumPy, or the compiled kernel (:mod:`manip.compiled`).
Engine = Literal["reference", "compiled"]
Ascend = Callable[..., tuple[np.ndarray, np.ndarray, np.ndarray]]

#: Points per block of the search: the block's arrays are (starts x block) or
#: (samples per pass x block); small enough to stay cheap in memory for any grid.
TARGET_BLOCK = 4096
#: Distal samples evaluated together against a block of points.
SAMPLE_BLOCK = 16
#: The ascent's step (rad, in the distal joints): first, largest, and where it has converged;
#: a refused step is shortened by SHRINK.
FIRST_STEP, LARGEST_STEP, CONVERGED_STEP = 0.25, 1.0, 1e-7
SHRINK = 0.25
#: Passes of :func:`_spread` at most, and how much better (relative) a neighbour's
#: configuration must be to be taken (against churning on rounding).
SPREAD_PASSES, SPREAD_MARGIN = 32, 1e-12
#: How far inside the reaching distal lengths a step that left them is put back (a share of
#: the interval, so that it is not on the chart's edge).
SHELL_MARGIN = 0.05
#: Samples moved onto a reaching distal length for each point that too few samples reach.
REPAIR_SAMPLES = 32
#: Relative slack on the reach of the RR arm (a₁, ℓ), as :func:`manip.arm.rr_elbow` allows.
REACH_TOLERANCE = 1e-9


@dataclass(frozen=True)
class SelfMotionBudget:
    """How hard :func:`best_over_self_motion` looks: Halton ``samples`` of the distal joints
    (each on both branches), the ``starts`` best of them refined by at most ``refine_steps``
    quasi-Newton steps. The defaults are ``grid.samples``, ``grid.starts`` and
    ``grid.refine_steps``'s (``benchmarks/README.md``, "n-link workspace maps", for what they
    buy)."""

    samples: int = 2048
    starts: int = 8
    refine_steps: int = 150

    def __post_init__(self) -> None:
        if self.samples < 1:
            raise ManipError(f"grid.samples: {self.samples} must be >= 1")
        if not 1 <= self.starts <= 2 * self.samples:
            raise ManipError(
                f"grid.starts: {self.starts} must be in [1, {2 * self.samples}] "
                "(2 x grid.samples, the samples' two branches)"
            )
        if self.refine_steps < 0:
            raise ManipError(f"grid.refine_steps: {self.refine_steps} must be >= 0")

    def describe(self) -> str:
        """One line for tables: ``"2048 halton samples x 2 branches, 8 starts x 150 ascent
        steps"``."""
        return (
            f"{self.samples} halton samples x 2 branches, "
            f"{self.starts} starts x {self.refine_steps} ascent steps"
        )


@dataclass(frozen=True)
class SelfMotionResult:
    """The best configuration found for each point.

    Attributes:
        q: ``(K, n)`` configurations in the arm's coordinates (NaN where unreachable).
        values: ``(K,)`` the metric there (NaN where unreachable).
        sampled: ``(K,)`` the best value among the starts before the ascent: the samples,
            and for points that too few samples reach the samples moved onto them.
        converged: ``(K,)`` whether the ascent of the point's best start converged (its step
            fell below ``1e-7`` rad) within ``refine_steps``.
    """

    q: np.ndarray
    values: np.ndarray
    sampled: np.ndarray
    converged: np.ndarray


# ---------------------------------------------------------------------------------- samples
_PRIMES = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71, 73, 79)


def _primes(count: int) -> list[int]:
    primes = list(_PRIMES)
    candidate = primes[-1] + 2
    while len(primes) < count:
        if all(candidate % p for p in primes if p * p <= candidate):
            primes.append(candidate)
        candidate += 2
    return primes[:count]


def halton(count: int, dimensions: int, start: int = 0) -> np.ndarray:
    """Points ``start … start + count − 1`` of the Halton sequence (eq. 5), ``(count, dims)``
    in ``[0, 1)``; point 0 is the origin."""
    index = np.arange(start, start + count, dtype=np.int64)
    points = np.zeros((count, dimensions))
    for m, base in enumerate(_primes(dimensions)):  # a loop over dimensions, then digits
        remaining = index.copy()
        scale = 1.0 / base
        while remaining.any():
            remaining, digit = np.divmod(remaining, base)
            points[:, m] += digit * scale
            scale /= base
    return points


def distal_samples(arm: Arm, count: int) -> np.ndarray:
    """Halton points ``1 … count`` (eq. 5) as relative distal joints ``q₃ … qₙ``,
    ``(count, n − 2)``, after a Cranley–Patterson rotation (Cranley & Patterson 1976)

        h ← (h + δ) mod 1,   δₘ = frac(√bₘ),                                              (7)

    a fixed irrational turn of the unit cube, so that no sample sits on the exact fractions
    ``1/2, 1/3, …`` of the unturned sequence (joint angles ``π, 2π/3, …``: symmetric
    configurations, where the metric is often stationary along the self-motion). A full-turn
    joint is ``2π h`` wrapped to ``(−π, π]``, one with narrower limits ``lo + h (hi − lo)``.
    (:func:`best_over_self_motion` adds the stretched chain ``d = 0`` of its own, or the
    nearest to it within the distal limits.)
    """
    dims = arm.dof - 2
    shift = np.sqrt(np.asarray(_primes(dims), dtype=float)) % 1.0
    unit = (halton(count, dims, start=1) + shift) % 1.0  # eq. 5, turned by `shift` (eq. 7)
    samples = np.empty_like(unit)
    for m, (lo, hi) in enumerate(_relative_limits(arm)[2:]):
        if hi - lo >= 2.0 * np.pi - 1e-12:
            samples[:, m] = wrap_angle(2.0 * np.pi * unit[:, m])
        else:
            samples[:, m] = lo + unit[:, m] * (hi - lo)
    return samples


def _relative_limits(arm: Arm) -> list[tuple[float, float]]:
    """Limits of the relative joints where they are known: the arm's own in the relative
    convention; full turns otherwise (absolute-angle limits are checked on each configuration)."""
    if arm.angle_convention == "relative":
        return list(arm.limits)
    return [(-np.pi, np.pi)] * arm.dof


# ---------------------------------------------------------------------------------- the chart
def turns_freely(arm: Arm) -> bool:
    """Whether the limits let the whole arm turn about its base by any angle (``q₁`` a full
    turn in relative angles; no restricting limit in absolute ones, where the turn adds to
    every coordinate). Then every metric is a function of the radius alone."""
    if arm.angle_convention == "relative":
        return not bool(arm.restricting[0])
    return not bool(arm.restricting.any())


def check_chain(arm: Arm) -> None:
    """Raise :class:`ManipError` unless ``arm`` is a redundant chain the chart covers."""
    if arm.dof < 3 or arm.joints != "R" * arm.dof:
        raise ManipError(
            f"self-motion grid: needs a redundant chain of revolute joints, not {arm.joints!r}"
        )
    lengths = np.asarray(arm.lengths)
    if lengths[0] <= 0.0 or not np.any(lengths[1:] > 0.0):
        raise ManipError(
            f"arm.lengths: {list(arm.lengths)}: the self-motion map needs a first link > 0 and "
            "another link > 0"
        )


@dataclass(frozen=True)
class _Distal:
    """The distal chain of a batch of samples in the frame of link 2 (eqs. 1, 3).

    ``tails_x, tails_y: (..., n − 1)`` the tails ``t′₂ … t′ₙ`` and ``links_x, links_y`` the
    links ``l′₂ … l′ₙ`` (relative angles make ``S`` of the tails' outer products, absolute ones
    of the links'); ``vx, vy, length`` the rigid link ``v = t′₂``; ``sxx, sxy, syy`` the
    entries of ``S``.
    """

    tails_x: np.ndarray
    tails_y: np.ndarray
    links_x: np.ndarray
    links_y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    length: np.ndarray
    sxx: np.ndarray
    sxy: np.ndarray
    syy: np.ndarray


def _links_and_tails(arm: Arm, d: np.ndarray) -> tuple[np.ndarray, ...]:
    """``links_x, links_y, tails_x, tails_y: (..., n − 1)`` of the distal joints ``d`` (eq. 1):
    what :func:`_distal` starts from, and all that the distal length needs."""
    lengths = np.asarray(arm.lengths)[1:]
    shape = d.shape[:-1]
    angles = np.zeros((*shape, arm.dof - 1))
    np.cumsum(d, axis=-1, out=angles[..., 1:])
    links_x = lengths * np.cos(angles)
    links_y = lengths * np.sin(angles)
    tails_x = np.cumsum(links_x[..., ::-1], axis=-1)[..., ::-1]
    tails_y = np.cumsum(links_y[..., ::-1], axis=-1)[..., ::-1]
    return links_x, links_y, tails_x, tails_y


def _distal_length(arm: Arm, d: np.ndarray) -> np.ndarray:
    """``ℓ = |t′₂|: (...)``, :attr:`_Distal.length` without the rest of :func:`_distal`."""
    _, _, tails_x, tails_y = _links_and_tails(arm, d)
    return np.hypot(tails_x[..., 0], tails_y[..., 0])


def _distal(arm: Arm, d: np.ndarray) -> _Distal:
    links_x, links_y, tails_x, tails_y = _links_and_tails(arm, d)
    relative = arm.angle_convention == "relative"
    outer_x, outer_y = (tails_x, tails_y) if relative else (links_x, links_y)
    vx, vy = tails_x[..., 0], tails_y[..., 0]
    return _Distal(
        tails_x,
        tails_y,
        links_x,
        links_y,
        vx,
        vy,
        np.hypot(vx, vy),
        np.sum(outer_x * outer_x, axis=-1),
        np.sum(outer_x * outer_y, axis=-1),
        np.sum(outer_y * outer_y, axis=-1),
    )


@dataclass(frozen=True)
class _Placed:
    """A batch of chart points ``(d, s)`` placed on their targets by eq. 2."""

    reachable: np.ndarray
    cos_q2: np.ndarray
    sin_q2: np.ndarray
    cos_gamma: np.ndarray
    sin_gamma: np.ndarray
    ux: np.ndarray  # link 1 in the frame of link 2, u = a₁ e^{−i q₂}
    uy: np.ndarray


def _place(a1: float, distal: _Distal, r_sq: np.ndarray, branch: np.ndarray) -> _Placed:
    """Eq. 2 on broadcast arrays: ``distal``'s fields against ``r_sq`` and ``branch`` (±1)."""
    length = distal.length
    with np.errstate(divide="ignore", invalid="ignore"):
        cos_gamma = (r_sq - a1 * a1 - length * length) / (2.0 * a1 * length)
        inverse_length = np.where(length > 0.0, 1.0 / length, 0.0)
    slack = REACH_TOLERANCE * (a1 + length)
    low = np.maximum(np.abs(a1 - length) - slack, 0.0)
    high = a1 + length + slack
    reachable = (r_sq >= low * low) & (r_sq <= high * high) & (length > 0.0)
    cos_gamma = np.clip(np.nan_to_num(cos_gamma), -1.0, 1.0)
    sin_gamma = branch * np.sqrt(1.0 - cos_gamma * cos_gamma)
    cos_beta = distal.vx * inverse_length
    sin_beta = distal.vy * inverse_length
    # q₂ = γ − β: its cosine and sine without an angle.
    cos_q2 = cos_gamma * cos_beta + sin_gamma * sin_beta
    sin_q2 = sin_gamma * cos_beta - cos_gamma * sin_beta
    return _Placed(reachable, cos_q2, sin_q2, cos_gamma, sin_gamma, a1 * cos_q2, -a1 * sin_q2)


def _gram(arm: Arm, distal: _Distal, placed: _Placed) -> tuple[np.ndarray, ...]:
    """``T′ = S + w wᵀ`` (eq. 3): its entries ``a, b, c`` and the vector ``w``."""
    if arm.angle_convention == "relative":
        wx, wy = placed.ux + distal.vx, placed.uy + distal.vy
    else:
        wx, wy = placed.ux, placed.uy
    return distal.sxx + wx * wx, distal.sxy + wx * wy, distal.syy + wy * wy, wx, wy


def _metric_of_gram(metric: str, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    lambda_max = gram_max(a, b, c)
    determinant = np.clip(a * c - b * b, 0.0, lambda_max * lambda_max)
    return metric_of_invariants(metric)(lambda_max, snapped_determinant(lambda_max, determinant))


def _score(values: np.ndarray, reachable: np.ndarray, reduce: Reduce) -> np.ndarray:
    """What the search maximises: the metric (``max``) or its negative, −inf if unreachable."""
    score = values if reduce == "max" else -values
    return np.where(reachable, score, -np.inf)


def _configuration(
    arm: Arm, d: np.ndarray, branch: np.ndarray, points: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The configurations ``(..., n)`` (the arm's coordinates, revolute ones wrapped) of chart
    points ``d: (..., n − 2)``, ``branch: (...)`` on ``points: (..., 2)`` and whether each is
    reachable within the limits (eq. 2)."""
    distal = _distal(arm, d)
    r_sq = points[..., 0] ** 2 + points[..., 1] ** 2
    placed = _place(float(arm.lengths[0]), distal, r_sq, branch)
    q = _assemble(arm, d, distal, placed, points)
    return q, placed.reachable & arm.within_limits(q)


def _shoulder(arm: Arm, distal: _Distal, placed: _Placed, points: np.ndarray) -> np.ndarray:
    """``q₁`` of eq. 2 (not wrapped)."""
    a1, length = float(arm.lengths[0]), distal.length
    return np.arctan2(points[..., 1], points[..., 0]) - np.arctan2(
        length * placed.sin_gamma, a1 + length * placed.cos_gamma
    )


def _assemble(
    arm: Arm, d: np.ndarray, distal: _Distal, placed: _Placed, points: np.ndarray
) -> np.ndarray:
    """The configurations of eq. 2 from the chart's pieces, in the arm's coordinates."""
    q_relative = np.empty((*np.broadcast_shapes(d.shape[:-1], placed.cos_q2.shape), arm.dof))
    q_relative[..., 0] = _shoulder(arm, distal, placed, points)
    q_relative[..., 1] = np.arctan2(placed.sin_q2, placed.cos_q2)
    q_relative[..., 2:] = d
    return wrap_angle(arm.from_relative(q_relative))


def _within_limits(
    arm: Arm, d: np.ndarray, distal: _Distal, placed: _Placed, points: np.ndarray
) -> np.ndarray | bool:
    """Whether chart points keep the joint limits (as :meth:`Arm.within_limits`). In relative
    angles from ``q₁``, ``q₂`` and the distal joints alone, without a configuration."""
    if not arm.restricting.any():
        return True
    if arm.angle_convention == "absolute":
        return arm.within_limits(_assemble(arm, d, distal, placed, points))
    inside: np.ndarray | bool = True
    if arm.restricting[0]:
        inside = _inside(arm, 0, _shoulder(arm, distal, placed, points))
    if arm.restricting[1]:
        inside = inside & _inside(arm, 1, np.arctan2(placed.sin_q2, placed.cos_q2))
    for j in np.flatnonzero(arm.restricting[2:]):  # the distal joints with limits (a few)
        inside = inside & _inside(arm, j + 2, d[..., j])
    return inside


def _inside(arm: Arm, joint: int, value: np.ndarray) -> np.ndarray:
    lower, upper = arm.limits[joint]
    slack = 1e-9 * max(upper - lower, 1.0)  # as Arm.within_limits
    value = wrap_angle(value)
    return (value >= lower - slack) & (value <= upper + slack)


def chart_values(
    arm: Arm, metric: str, d: np.ndarray, branch: np.ndarray, points: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The metric at chart points ``(d, s)`` on ``points`` from eq. 3 (no Jacobian), and
    whether each is reachable within the limits; shapes as :func:`_configuration`."""
    distal = _distal(arm, d)
    r_sq = points[..., 0] ** 2 + points[..., 1] ** 2
    placed = _place(float(arm.lengths[0]), distal, r_sq, branch)
    a, b, c, _, _ = _gram(arm, distal, placed)
    reachable = placed.reachable & _within_limits(arm, d, distal, placed, points)
    return _metric_of_gram(metric, a, b, c), reachable


def _objective_weights(
    metric: str, reduce: Reduce, a: np.ndarray, b: np.ndarray, c: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``W = ∂f/∂T′`` of the ascent objective ``f`` (see the module docstring), as
    ``(W_xx, W_xy, W_yy)`` with ``df = W_xx da + 2 W_xy db + W_yy dc``: the metric's own
    (:attr:`manip.metrics.Metric.ascent_weights`), negated for ``reduce="min"``."""
    weights = ascent_weights(metric)(a, b, c)
    if reduce == "min":
        weights = tuple(-w for w in weights)
    return weights  # type: ignore[return-value]


def ascent_weights(metric: str) -> AscentWeights:
    """The ascent weights of the metric ``metric``; :class:`ManipError` if it has none (the
    search cannot maximise it)."""
    weights = METRICS[metric].ascent_weights
    if weights is None:
        raise ManipError(
            f"metric: {metric!r} has no ascent weights, so its best value over the self-motion "
            "of a redundant arm cannot be searched; it maps 2-DOF arms only"
        )
    return weights


def chart_gradient(
    arm: Arm,
    metric: str,
    d: np.ndarray,
    branch: np.ndarray,
    points: np.ndarray,
    reduce: Reduce = "max",
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The metric, reachability and ``∇_d f`` (eq. 4, ``(..., n − 2)``) of the ascent
    objective at chart points ``(d, s)`` on ``points``; ``f`` and ``reduce`` as in the module
    docstring (``reduce="min"`` negates ``f``). ``∇_d f`` is NaN on the chart's edge
    (``t′₁ × u = 0`` away from the base), where the search does not climb."""
    distal = _distal(arm, d)
    r_sq = points[..., 0] ** 2 + points[..., 1] ** 2
    placed = _place(float(arm.lengths[0]), distal, r_sq, branch)
    a, b, c, wx, wy = _gram(arm, distal, placed)
    reachable = placed.reachable & _within_limits(arm, d, distal, placed, points)
    values = _metric_of_gram(metric, a, b, c)
    weights = _objective_weights(metric, reduce, a, b, c)
    w_xx, w_xy, w_yy = (np.asarray(w)[..., None] for w in weights)
    tx, ty = distal.tails_x, distal.tails_y  # (..., n − 1): t′₂ … t′ₙ
    ux, uy = placed.ux, placed.uy
    # ∂q₂/∂qₖ = (t′₁ × t′ₖ) / (t′₁ × u) for k = 3 … n, t′₁ = u + v (w in relative angles).
    t1x, t1y = ux + distal.vx, uy + distal.vy
    at_base = r_sq == 0.0
    turn = t1x * uy - t1y * ux
    # t′₁ ∥ u off the base: the chart's edge, where ∂q₂/∂qₖ is infinite and the gradient is
    # undefined (NaN below). Dividing there would give ±inf, and inf · 0 where the weights make
    # W w ∥ u as well (W = I, a flat objective), with a warning.
    edge = (turn == 0.0) & ~at_base
    dq2 = (t1x[..., None] * ty[..., 1:] - t1y[..., None] * tx[..., 1:]) / np.where(
        edge | at_base, 1.0, turn
    )[..., None]
    dq2 = np.where(at_base[..., None], 0.0, dq2)  # at the base: see below
    ptk_x, ptk_y = -ty[..., 1:], tx[..., 1:]  # P t′ₖ, with P z = (−z_y, z_x)
    if arm.angle_convention == "relative":
        yx = w_xx * tx + w_xy * ty  # W t′ⱼ, j = 2 … n
        yy = w_xy * tx + w_yy * ty
        own = -yx * ty + yy * tx  # W t′ⱼ · P t′ⱼ
        suffix = np.cumsum(own[..., ::-1], axis=-1)[..., ::-1][..., 1:]  # Σ_{j ≥ k}, k = 3 … n
        prefix_x = np.cumsum(yx, axis=-1)[..., :-1]  # Σ_{2 ≤ j < k}
        prefix_y = np.cumsum(yy, axis=-1)[..., :-1]
        ww_x = w_xx[..., 0] * wx + w_xy[..., 0] * wy  # W w (0 at the base, where w = 0)
        ww_y = w_xy[..., 0] * wx + w_yy[..., 0] * wy
        gradient = (
            prefix_x * ptk_x
            + prefix_y * ptk_y
            + suffix
            + ww_x[..., None] * ptk_x
            + ww_y[..., None] * ptk_y
            - dq2 * (-ww_x * uy + ww_y * ux)[..., None]
        )
    else:
        lx, ly = distal.links_x, distal.links_y
        own = -(w_xx * lx + w_xy * ly) * ly + (w_xy * lx + w_yy * ly) * lx  # W lⱼ · P lⱼ
        suffix = np.cumsum(own[..., ::-1], axis=-1)[..., ::-1][..., 1:]
        wu_x, wu_y = w_xx[..., 0] * ux + w_xy[..., 0] * uy, w_xy[..., 0] * ux + w_yy[..., 0] * uy
        wu_pu = -wu_x * uy + wu_y * ux  # W u · P u
        # At the base u = −v, so ∂u/∂qₖ = −P t′ₖ along the lengths that keep ℓ = a₁.
        base_term = wu_x[..., None] * ptk_x + wu_y[..., None] * ptk_y
        gradient = suffix - np.where(at_base[..., None], base_term, dq2 * wu_pu[..., None])
    gradient = np.where(edge[..., None], np.nan, gradient)
    if at_base.any():
        # The base is reached only where ℓ(d) = a₁ (eq. 2 with r = 0): the gradient along
        # that level set, ∇f minus its part along ∇ℓ (eq. 6).
        with np.errstate(divide="ignore", invalid="ignore"):
            along = -distal.vx[..., None] * ty[..., 1:] + distal.vy[..., None] * tx[..., 1:]
            along = np.nan_to_num(along / distal.length[..., None])
            size = np.sum(along * along, axis=-1)
            part = np.where(size > 0.0, np.sum(gradient * along, axis=-1) / size, 0.0)
            projected = gradient - part[..., None] * along
        gradient = np.where(at_base[..., None], projected, gradient)
    return values, reachable, 2.0 * gradient


# ---------------------------------------------------------------------------------- the search
def best_over_self_motion(
    arm: Arm,
    metric: str,
    points: np.ndarray,
    budget: SelfMotionBudget | None = None,
    reduce: Reduce = "max",
    progress: Callable[[int, int], None] | None = None,
    neighbours: np.ndarray | None = None,
    engine: Engine = "reference",
) -> SelfMotionResult:
    """The configuration with the largest (``reduce="max"``) or smallest metric over the
    self-motion of each of ``points: (K, 2)``, by the search of the module docstring.

    ``neighbours: (K, m)`` (indices into ``points``, −1 for none) lets good configurations
    spread: after the search, each point tries its neighbours' best configurations as starts
    (one evaluation per neighbour) and climbs from any that beats its own, until no point
    improves (at most :data:`SPREAD_PASSES` passes). ``progress(done, total)`` is called with
    counts of points after each block of points.

    ``engine="compiled"`` runs the ascent (step 2, and the spread's) on the compiled kernel
    (:mod:`manip.compiled.selfmotion`: the same algorithm per start, on the machine's cores)
    where :func:`manip.compiled.selfmotion_plan.supports_self_motion` says one fits, raising
    :class:`ManipError` where none does; ``"reference"`` (the default) is this module's NumPy.
    """
    check_chain(arm)
    ascent_weights(metric)  # an unknown metric, or one the search cannot climb: before any work
    ascend = _ascender(arm, metric, engine)
    budget = SelfMotionBudget() if budget is None else budget
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    count = points.shape[0]
    # The stretched distal chain (or the nearest to it the limits allow): the rim's only one.
    limits = np.array(_relative_limits(arm)[2:])
    stretched = np.clip(np.zeros(arm.dof - 2), limits[:, 0], limits[:, 1])
    samples = np.concatenate([stretched[None], distal_samples(arm, budget.samples)])
    score = np.full(count, -np.inf)
    d = np.zeros((count, arm.dof - 2))
    branch = np.ones(count)
    sampled = np.full(count, -np.inf)
    converged = np.zeros(count, dtype=bool)
    per_block = block_points(arm.dof)
    for start in range(0, count, per_block):
        block = slice(start, min(start + per_block, count))
        found = _search_block(arm, metric, points[block], samples, budget, reduce, ascend)
        score[block], d[block], branch[block], sampled[block], converged[block] = found
        if progress is not None:
            progress(block.stop, count)
    if neighbours is not None:
        _spread(
            arm,
            metric,
            reduce,
            points,
            neighbours,
            budget.refine_steps,
            score,
            d,
            branch,
            converged,
            ascend,
        )
    reached = score > -np.inf
    q, _ = _configuration(arm, d, branch, points)
    q[~reached] = np.nan
    sign = 1.0 if reduce == "max" else -1.0
    return SelfMotionResult(
        q,
        np.where(reached, sign * score, np.nan),
        np.where(reached, sign * sampled, np.nan),
        reached & converged,
    )


def _ascender(arm: Arm, metric: str, engine: Engine) -> Ascend:
    """The ascent that ``engine`` runs: :func:`_ascend` or the compiled kernel's."""
    if engine == "reference":
        return _ascend
    from manip.compiled import selfmotion_plan

    if engine != "compiled" or not selfmotion_plan.supports_self_motion(arm, metric):
        raise ManipError(
            f"grid.engine: {engine!r} has no compiled ascent for metric {metric!r} on this arm "
            "(the built-in metrics, limits in relative angles only, at most 129 joints); "
            "allowed: reference"
        )
    return selfmotion_plan.ascend


def block_points(dof: int) -> int:
    """Points per block of the search: :data:`TARGET_BLOCK`, fewer for long chains, whose
    ascent keeps an ``(n − 2)²`` inverse-Hessian estimate per start."""
    dims = dof - 2
    return max(64, min(TARGET_BLOCK, (TARGET_BLOCK * 64) // (dims * dims)))


def _spread(
    arm: Arm,
    metric: str,
    reduce: Reduce,
    points: np.ndarray,
    neighbours: np.ndarray,
    steps: int,
    score: np.ndarray,
    d: np.ndarray,
    branch: np.ndarray,
    converged: np.ndarray,
    ascend: Ascend,
) -> None:
    """Each point's neighbours' configurations as starts, climbed from where they beat the
    point's own; in place, pass after pass while some point improves."""
    count = points.shape[0]
    for _ in range(SPREAD_PASSES):  # a loop over passes
        best_score = score.copy()
        best_source = np.full(count, -1)
        for column in range(neighbours.shape[1]):  # a loop over the neighbours (a few)
            source = neighbours[:, column]
            rows = np.flatnonzero((source >= 0) & (score[np.maximum(source, 0)] > -np.inf))
            values, reachable = chart_values(
                arm, metric, d[source[rows]], branch[source[rows]], points[rows]
            )
            trial = _score(values, reachable, reduce)
            own = best_score[rows]
            margin = np.where(np.isfinite(own), SPREAD_MARGIN * np.abs(own), 0.0)
            better = trial > own + margin
            best_score[rows[better]] = trial[better]
            best_source[rows[better]] = source[rows[better]]
        rows = np.flatnonzero(best_source >= 0)
        if rows.size == 0:
            break
        start_d, start_branch = d[best_source[rows]], branch[best_source[rows]]  # as scored
        per_block = block_points(arm.dof)
        for first in range(0, rows.size, per_block):  # blocks of the improved points
            block = slice(first, first + per_block)
            which = rows[block]
            new_score, new_d, new_converged = ascend(
                arm,
                metric,
                reduce,
                best_score[which],
                start_d[block],
                start_branch[block],
                points[which],
                steps,
            )
            score[which], d[which], branch[which] = new_score, new_d, start_branch[block]
            converged[which] = new_converged


def _search_block(
    arm: Arm,
    metric: str,
    points: np.ndarray,
    samples: np.ndarray,
    budget: SelfMotionBudget,
    reduce: Reduce,
    ascend: Ascend,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The search on one block of points: the best start's score, distal joints and branch,
    the best sample's score and whether the best start converged, of each point."""
    count = points.shape[0]
    starts = min(budget.starts, 2 * samples.shape[0])
    # 1. Samples: the `starts` best (sample, branch) of each point, kept as a running top list.
    best_score = np.full((starts, count), -np.inf)
    best_index = np.zeros((starts, count), dtype=np.int64)  # 2 * sample + (branch == -1)
    r_sq = points[:, 0] ** 2 + points[:, 1] ** 2
    for first in range(0, samples.shape[0], SAMPLE_BLOCK):  # a loop over blocks of samples
        chunk = samples[first : first + SAMPLE_BLOCK]
        distal = _column(_distal(arm, chunk))  # (S, 1) against the points
        scores = []
        for sign in (1.0, -1.0):
            placed = _place(float(arm.lengths[0]), distal, r_sq[None, :], sign)
            a, b, c, _, _ = _gram(arm, distal, placed)
            within = _within_limits(arm, chunk[:, None, :], distal, placed, points[None])
            reachable = placed.reachable & within
            scores.append(_score(_metric_of_gram(metric, a, b, c), reachable, reduce))
        # (2 * chunk, count), row 2i + branch: sample first + i on branch up (0) / down (1)
        chunk_scores = np.stack(scores, axis=1).reshape(-1, count)
        chunk_index = 2 * first + np.arange(chunk_scores.shape[0])
        merged = np.concatenate([best_score, chunk_scores])
        merged_index = np.concatenate(
            [best_index, np.broadcast_to(chunk_index[:, None], chunk_scores.shape)]
        )
        keep = np.argpartition(-merged, starts - 1, axis=0)[:starts]
        best_score = np.take_along_axis(merged, keep, axis=0)
        best_index = np.take_along_axis(merged_index, keep, axis=0)
    d = samples[best_index // 2]  # (starts, count, n − 2)
    branch = np.where(best_index % 2 == 0, 1.0, -1.0)
    missed = np.flatnonzero(best_score.min(axis=0) == -np.inf)
    if missed.size:  # points fewer than `starts` samples reach, such as the base (r = 0)
        _repair(arm, metric, points, samples, reduce, missed, best_score, d, branch)
    sampled = best_score.max(axis=0)
    # 2. Ascent from every start at once: rows (starts * count,).
    score, d, converged = ascend(
        arm,
        metric,
        reduce,
        best_score.reshape(-1),
        d.reshape(-1, arm.dof - 2),
        branch.reshape(-1),
        np.tile(points, (starts, 1)),
        budget.refine_steps,
    )
    branch = branch.reshape(-1)
    score = score.reshape(starts, count)
    best = np.argmax(score, axis=0)
    rows = best * count + np.arange(count)
    return score[best, np.arange(count)], d[rows], branch[rows], sampled, converged[rows]


def _ascend(
    arm: Arm,
    metric: str,
    reduce: Reduce,
    score: np.ndarray,
    d: np.ndarray,
    branch: np.ndarray,
    targets: np.ndarray,
    steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``steps`` quasi-Newton ascent steps from every row ``(d, s)`` on its target at once;
    returns the rows' final score, distal joints and whether each converged.

    BFGS on ``−f`` (Nocedal & Wright, *Numerical Optimization*, 2nd ed., 2006, eq. 6.17, with
    the first step's scaling eq. 6.20): the direction ``p = H ∇f``, ``H`` the inverse-Hessian
    estimate of each row, at most :data:`LARGEST_STEP` long. A trial that improves the metric
    is taken and updates ``H`` (when ``sᵀy > 0``); one that does not is shortened by
    :data:`SHRINK`. A row whose step fell below :data:`CONVERGED_STEP` starts again from
    ``H = I`` once, and has converged when that fails too.
    """
    rows_count, dims = d.shape
    d = d.copy()
    score = score.copy()
    a1 = float(arm.lengths[0])
    radius = np.hypot(targets[:, 0], targets[:, 1])
    shell_low, shell_high = np.abs(radius - a1), radius + a1  # the lengths that reach (eq. 2)
    limits = _relative_limits(arm)[2:]
    bounded = np.array([hi - lo < 2.0 * np.pi - 1e-12 for lo, hi in limits])
    lower = np.array([lo for lo, _ in limits])
    upper = np.array([hi for _, hi in limits])
    alive = np.isfinite(score)
    converged = ~alive
    _, _, gradient = chart_gradient(arm, metric, d, branch, targets, reduce)
    inverse_hessian = np.broadcast_to(np.eye(dims), (rows_count, dims, dims)).copy()
    fresh = np.ones(rows_count, dtype=bool)  # H = I, not yet scaled by a step
    length = np.where(alive, _first_length(gradient), 0.0)
    for _ in range(steps):  # a loop over ascent steps, every row at once
        rows = np.flatnonzero(~converged)
        if rows.size == 0:
            break
        direction = _matrix_vector(inverse_hessian[rows], gradient[rows])
        slope = np.sum(direction * gradient[rows], axis=-1)
        usable = np.isfinite(slope) & (slope > 0.0)
        converged[rows[~usable & fresh[rows]]] = True  # a flat or undefined gradient
        reset = rows[~usable & ~fresh[rows]]  # H lost its way: start again from I
        inverse_hessian[reset] = np.eye(dims)
        fresh[reset] = True
        length[reset] = _first_length(gradient[reset])
        rows, direction = rows[usable], direction[usable]
        span = length[rows] * np.linalg.norm(direction, axis=-1)
        scale = np.minimum(length[rows], length[rows] * LARGEST_STEP / span)
        trial = d[rows] + scale[:, None] * direction
        # A trial whose distal length no longer reaches its point (eq. 2) is moved back to
        # one that does (eq. 6), inside the interval by SHELL_MARGIN of its width; at the
        # base the interval is the single length a₁.
        trial_length = _distal_length(arm, trial)
        low, high = shell_low[rows], shell_high[rows]
        outside = (trial_length < low) | (trial_length > high)
        if outside.any():
            margin = SHELL_MARGIN * (high[outside] - low[outside])
            wanted = np.clip(trial_length[outside], low[outside] + margin, high[outside] - margin)
            trial[outside] = _project_length(arm, trial[outside], wanted)
        # A distal joint with limits stops at them (the trial projected onto the box).
        trial = np.where(bounded, np.clip(trial, lower, upper), trial)
        values, reachable, trial_gradient = chart_gradient(
            arm, metric, trial, branch[rows], targets[rows], reduce
        )
        trial_score = _score(values, reachable, reduce)
        better = trial_score > score[rows]
        taken, refused = rows[better], rows[~better]
        # BFGS on −f: s the step, y the change of −∇f.
        s_step = trial[better] - d[taken]
        finite = np.all(np.isfinite(trial_gradient[better]), axis=-1)  # not on the chart's edge
        y_change = np.where(finite[:, None], gradient[taken] - trial_gradient[better], 0.0)
        curvature = np.sum(s_step * y_change, axis=-1)
        update = finite & (
            curvature > 1e-12 * np.linalg.norm(s_step, axis=-1) * np.linalg.norm(y_change, axis=-1)
        )
        first = update & fresh[taken]
        if first.any():  # H₀ = (sᵀy / yᵀy) I before the first update (eq. 6.20)
            factor = curvature[first] / np.sum(y_change[first] ** 2, axis=-1)
            inverse_hessian[taken[first]] = factor[:, None, None] * np.eye(dims)
        u_rows, s_u, y_u = taken[update], s_step[update], y_change[update]
        rho = 1.0 / curvature[update]
        h = inverse_hessian[u_rows]
        hy = _matrix_vector(h, y_u)
        yhy = np.sum(y_u * hy, axis=-1)
        inverse_hessian[u_rows] = (
            h
            - rho[:, None, None]
            * (s_u[:, :, None] * hy[:, None, :] + hy[:, :, None] * s_u[:, None, :])
            + (rho * rho * yhy + rho)[:, None, None] * s_u[:, :, None] * s_u[:, None, :]
        )
        fresh[u_rows] = False
        d[taken] = trial[better]
        score[taken] = trial_score[better]
        gradient[taken] = trial_gradient[better]
        length[taken] = 1.0  # the full quasi-Newton step next
        length[refused] *= SHRINK
        small = refused[
            length[refused] * np.linalg.norm(direction[~better], axis=-1) < CONVERGED_STEP
        ]
        converged[small[fresh[small]]] = True
        again = small[~fresh[small]]
        inverse_hessian[again] = np.eye(dims)
        fresh[again] = True
        length[again] = _first_length(gradient[again])
    return score, d, converged


def _matrix_vector(matrices: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``H v`` for ``(R, m, m)`` and ``(R, m)``, summed over the columns in order: a loop over
    the ``m`` columns, so that the compiled ascent (:mod:`manip.compiled.selfmotion`) can sum
    in the same order (einsum's order depends on the CPU's vector width and fused
    multiply-adds; ``np.sum`` of the products costs twice as much)."""
    product = matrices[:, :, 0] * vectors[:, None, 0]
    for column in range(1, matrices.shape[-1]):  # a loop over the distal joints
        product += matrices[:, :, column] * vectors[:, None, column]
    return product


def _first_length(gradient: np.ndarray) -> np.ndarray:
    """The multiple of ``∇f`` that is :data:`FIRST_STEP` long (0 where it is not finite)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        length = FIRST_STEP / np.linalg.norm(gradient, axis=-1)
    return np.where(np.isfinite(length), length, 0.0)


def _repair(
    arm: Arm,
    metric: str,
    points: np.ndarray,
    samples: np.ndarray,
    reduce: Reduce,
    missed: np.ndarray,
    best_score: np.ndarray,
    d: np.ndarray,
    branch: np.ndarray,
) -> None:
    """More starts for the points fewer than ``starts`` samples reach, in place: the
    :data:`REPAIR_SAMPLES` samples nearest in distal length moved onto a length ``ℓ*`` with
    which the RR arm ``(a₁, ℓ*)`` reaches the point (eq. 6); the best ``starts`` of these and
    of the samples' own are kept.

    A point at radius ``r`` needs ``|r − a₁| ≤ ℓ ≤ r + a₁`` (eq. 2), and the distal chain has
    the lengths ``[max(0, 2 max aᵢ − Σ aᵢ), Σ aᵢ]`` (``i ≥ 2``, full turns): ``ℓ*`` is the
    middle of both. The interval is thin near the rim (only nearly stretched chains reach)
    and at the base itself (``r = 0``: the single length ``ℓ = a₁``, which no sample hits).
    """
    a1 = float(arm.lengths[0])
    distal_lengths = np.asarray(arm.lengths[1:])
    shortest = max(0.0, 2.0 * float(distal_lengths.max()) - float(distal_lengths.sum()))
    longest = float(distal_lengths.sum())
    starts = best_score.shape[0]
    radius = np.hypot(points[missed, 0], points[missed, 1])
    low = np.maximum(np.abs(radius - a1), shortest)
    high = np.minimum(radius + a1, longest)
    wanted = 0.5 * (low + high)  # (m,)
    sample_lengths = _distal_length(arm, samples)  # (S,)
    nearest = min(REPAIR_SAMPLES, samples.shape[0])
    # The `nearest` samples nearest in length to ℓ* are contiguous in length order, within
    # `nearest` places of where ℓ* would be inserted: a (m, 2 R) window of the sorted lengths,
    # not a (m, S) table of distances (gigabytes at a budget of 10⁶ samples).
    order = np.argsort(sample_lengths)
    sorted_lengths = sample_lengths[order]
    width = min(2 * nearest, samples.shape[0])
    start = np.clip(np.searchsorted(sorted_lengths, wanted) - nearest, 0, samples.shape[0] - width)
    window = start[:, None] + np.arange(width)  # (m, W) places in length order
    distance = np.abs(sorted_lengths[window] - wanted[:, None])
    closest = np.argpartition(distance, nearest - 1, axis=1)[:, :nearest]
    chosen = order[np.take_along_axis(window, closest, axis=1)]  # (m, R) sample indices
    moved = samples[chosen]  # (m, R, n − 2)
    # A sample too short is first moved towards the stretched chain (samples[0], the longest):
    # along that segment ℓ passes ℓ*, found by bisection; Newton's method (eq. 6) finishes.
    short = sample_lengths[chosen] < wanted[:, None]
    if short.any():
        moved[short] = _stretch_to(
            arm, samples[0], moved[short], np.broadcast_to(wanted[:, None], short.shape)[short]
        )
    moved = _project_length(arm, moved, wanted[:, None])
    targets = np.broadcast_to(points[missed, None, :], (*moved.shape[:-1], 2))
    scores = []
    for sign in (1.0, -1.0):
        values, reachable = chart_values(
            arm, metric, moved, np.full(moved.shape[:-1], sign), targets
        )
        scores.append(_score(values, reachable, reduce))
    # With the starts the samples gave: (m, starts + 2 R) candidates.
    score = np.concatenate(
        [best_score[:, missed].T, np.stack(scores, axis=-1).reshape(missed.size, -1)], axis=-1
    )
    candidates = np.concatenate(
        [d[:, missed].transpose(1, 0, 2), np.repeat(moved, 2, axis=1)], axis=1
    )
    signs = np.concatenate(
        [branch[:, missed].T, np.tile([1.0, -1.0], (missed.size, nearest))], axis=1
    )
    top = np.argsort(-score, axis=-1)[:, :starts]  # (m, starts)
    best_score[:, missed] = np.take_along_axis(score, top, axis=-1).T
    d[:, missed] = np.take_along_axis(candidates, top[..., None], axis=1).transpose(1, 0, 2)
    branch[:, missed] = np.take_along_axis(signs, top, axis=-1).T


def _stretch_to(
    arm: Arm, stretched: np.ndarray, d: np.ndarray, wanted: np.ndarray, iterations: int = 30
) -> np.ndarray:
    """The point of the segment from ``d: (N, n − 2)`` to ``stretched`` where the distal length
    is ``wanted: (N,)`` (bisection: ``ℓ`` is continuous along it, below ``ℓ*`` at ``d``), or
    ``stretched`` itself where even it is shorter."""
    low = np.zeros(d.shape[0])  # the share of the way to `stretched`: ℓ < ℓ* at `low`
    high = np.ones(d.shape[0])
    for _ in range(iterations):  # a loop over bisection steps
        middle = 0.5 * (low + high)
        length = _distal_length(arm, d + middle[:, None] * (stretched - d))
        long_enough = length >= wanted
        high = np.where(long_enough, middle, high)
        low = np.where(long_enough, low, middle)
    return d + high[:, None] * (stretched - d)


def _project_length(
    arm: Arm, d: np.ndarray, wanted: np.ndarray | float, iterations: int = 12
) -> np.ndarray:
    """Distal joints moved by Newton's method onto the distal length ``ℓ(d) = ℓ*``:

        d ← d − (ℓ − ℓ*) ∇ℓ / |∇ℓ|²,   ∂ℓ/∂qₖ = v · P t′ₖ / ℓ   (eq. 1, ``∂v/∂qₖ = P t′ₖ``),  (6)

    the smallest step that corrects ``ℓ`` to first order, until ``|ℓ − ℓ*| ≤ 10⁻¹⁴ Σ a``;
    ``d: (..., n − 2)``, ``wanted`` broadcast against ``(...)``."""
    shape = d.shape
    d = np.array(d, dtype=float).reshape(-1, shape[-1])
    wanted = np.broadcast_to(wanted, shape[:-1]).reshape(-1)
    full_turn = np.array([hi - lo >= 2.0 * np.pi - 1e-12 for lo, hi in _relative_limits(arm)[2:]])
    close_enough = 1e-14 * float(np.sum(arm.lengths))
    rows = np.arange(d.shape[0])  # the rows still off their length
    for _ in range(iterations):  # a loop over Newton steps
        _, _, tails_x, tails_y = _links_and_tails(arm, d[rows])
        vx, vy = tails_x[:, 0], tails_y[:, 0]
        length = np.hypot(vx, vy)
        error = length - wanted[rows]
        off = np.abs(error) > close_enough
        if not off.any():
            break
        rows, error, length = rows[off], error[off], length[off]
        tx, ty = tails_x[off, 1:], tails_y[off, 1:]
        with np.errstate(divide="ignore", invalid="ignore"):
            gradient = (-vx[off, None] * ty + vy[off, None] * tx) / length[:, None]
            step = error / np.sum(gradient * gradient, axis=-1)
        step = np.where(np.isfinite(step), step, 0.0)
        d[rows] -= step[:, None] * np.nan_to_num(gradient)
    return np.where(full_turn, wrap_angle(d), d).reshape(shape)


def _column(distal: _Distal) -> _Distal:
    """The per-sample scalars of ``distal`` as columns ``(S, 1)``, to broadcast against points."""
    fields = {name: getattr(distal, name) for name in distal.__dataclass_fields__}
    for name in ("vx", "vy", "length", "sxx", "sxy", "syy"):
        fields[name] = fields[name][:, None]
    return _Distal(**fields)
