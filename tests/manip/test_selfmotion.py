"""Tests of manip.selfmotion: the Halton samples, the distal chart and its gradient, the search.

The chart's metric and gradient are checked against an independent route: the configuration
the chart gives, then :meth:`Arm.jacobian` at it and numpy's SVD, and central finite
differences of that.
"""

import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from rrrr_reference import rrrr_brute_force
from svd_reference import svd_metric

from manip import metrics, selfmotion
from manip.arm import Arm, wrap_angle
from manip.errors import ManipError
from manip.metrics import metric_function
from manip.selfmotion import (
    SelfMotionBudget,
    _ascend,
    _configuration,
    _primes,
    _project_length,
    _repair,
    _score,
    _spread,
    _stretch_to,
    best_over_self_motion,
    chart_gradient,
    chart_values,
    distal_samples,
    halton,
)
from manip.workspace import self_motion_task_grid

PI = np.pi
METRICS = list(metrics.METRICS)


# ---------------------------------------------------------------------------------- samples
def test_halton_is_the_radical_inverse_in_bases_2_3_5():
    points = halton(8, 3)
    np.testing.assert_allclose(points[:, 0], [0, 1 / 2, 1 / 4, 3 / 4, 1 / 8, 5 / 8, 3 / 8, 7 / 8])
    np.testing.assert_allclose(points[:5, 1], [0, 1 / 3, 2 / 3, 1 / 9, 4 / 9])
    np.testing.assert_allclose(points[:6, 2], [0, 1 / 5, 2 / 5, 3 / 5, 4 / 5, 1 / 25])
    np.testing.assert_allclose(halton(3, 3, start=5), points[5:8])
    many = halton(4096, 22)  # 22 dimensions (a 24-link arm): primes up to 79
    assert many.min() >= 0.0 and many.max() < 1.0
    # Low discrepancy: every eighth of each axis holds its share of the points, within 3 %
    # (a random sample: about 4 % one standard deviation).
    counts = np.stack([np.bincount((many[:, m] * 8).astype(int), minlength=8) for m in range(22)])
    assert np.all(np.abs(counts - 512) <= 0.03 * 512)


def test_distal_samples_fill_the_distal_limits_and_avoid_symmetric_angles():
    arm = Arm("RRRR", (1.0, 1.0, 1.0, 1.0), limits=((-PI, PI), (-PI, PI), (-PI, PI), (0.2, 2.5)))
    samples = distal_samples(arm, 1000)
    assert samples.shape == (1000, 2)
    assert samples[:, 0].min() > -PI and samples[:, 0].max() <= PI
    assert samples[:, 0].max() - samples[:, 0].min() > 2 * PI - 0.05  # the full turn
    assert samples[:, 1].min() >= 0.2 and samples[:, 1].max() <= 2.5
    assert samples[:, 1].max() - samples[:, 1].min() > 2.2
    # The turn of eq. 7: no sample on an exact fraction of a turn (π, ±2π/3, π/2, ...).
    for fraction in (1 / 2, 1 / 3, 2 / 3, 1 / 4, 3 / 4):
        angle = np.mod(samples[:, 0], 2 * PI) / (2 * PI)
        assert np.min(np.abs(angle - fraction)) > 1e-9


# ---------------------------------------------------------------------------------- the chart
def chain(n, convention="relative", seed=0):
    lengths = tuple(np.random.default_rng(seed).uniform(0.5, 1.5, n))
    return Arm("R" * n, lengths, angle_convention=convention)


def chart_points(arm, count, seed=1):
    """Chart points ``(d, s)`` and the task points they reach: random configurations'
    distal joints, branches and FK (in the arm's own coordinates)."""
    rng = np.random.default_rng(seed)
    q_relative = rng.uniform(-PI, PI, (count, arm.dof))
    d = q_relative[:, 2:]
    # The branch of q₂: the RR arm (a₁, ℓ) with ℓ's angle β; the branch is the sign of γ = q₂ + β.
    v = np.zeros(count, dtype=complex)
    angle = np.zeros(count)
    for i in range(1, arm.dof):
        if i >= 2:
            angle = angle + q_relative[:, i]
        v = v + arm.lengths[i] * np.exp(1j * angle)
    gamma = np.angle(np.exp(1j * (q_relative[:, 1] + np.angle(v))))
    branch = np.where(gamma >= 0, 1.0, -1.0)
    points = arm.forward_kinematics(arm.from_relative(q_relative))
    return d, branch, points, q_relative


def svd_objective(arm, metric, d, branch, points, reduce="max"):
    """The ascent objective from the chart's configuration by Arm.jacobian and the SVD."""
    q, _ = _configuration(arm, d, branch, points)
    jacobian = arm.jacobian(q)
    sigma = np.linalg.svd(jacobian, compute_uv=False)
    big, small = sigma[..., 0] ** 2, sigma[..., -1] ** 2  # eigenvalues of J Jᵀ
    determinant, trace = big * small, big + small
    gram = jacobian @ np.swapaxes(jacobian, -1, -2)
    a, b, c = gram[..., 0, 0], gram[..., 0, 1], gram[..., 1, 1]
    objective = {
        "yoshikawa": determinant,
        "isotropy": 4 * determinant / trace**2,
        "condition": -4 * determinant / trace**2,
        "sigma_min": trace / 2 - np.sqrt(((a - c) / 2) ** 2 + b**2 + (1e-5 * trace) ** 2),
    }[metric]
    return objective if reduce == "max" else -objective


@pytest.mark.parametrize("convention", ["relative", "absolute"])
@pytest.mark.parametrize("n", [3, 4, 7])
def test_the_chart_reaches_its_point_and_its_metric_is_the_jacobians(n, convention):
    """Eq. 2 places every chart point exactly on its target (the configuration it came from,
    up to the turn of q₁), and eq. 3's metric, without a Jacobian, is the SVD's of
    Arm.jacobian there."""
    arm = chain(n, convention)
    d, branch, points, q_relative = chart_points(arm, 300)
    q, reachable = _configuration(arm, d, branch, points)
    assert reachable.all()
    np.testing.assert_allclose(arm.forward_kinematics(q), points, atol=1e-12)
    np.testing.assert_allclose(
        np.angle(np.exp(1j * (arm.to_relative(q) - q_relative))), 0.0, atol=1e-9
    )
    for metric in METRICS:
        values, reachable = chart_values(arm, metric, d, branch, points)
        expected = svd_metric(arm.jacobian(q), metric)
        np.testing.assert_allclose(values, expected, rtol=1e-9)


@pytest.mark.parametrize("reduce", ["max", "min"])
@pytest.mark.parametrize("convention", ["relative", "absolute"])
@pytest.mark.parametrize("n", [3, 4, 7])
@pytest.mark.parametrize("metric", METRICS)
def test_the_chart_gradient_matches_central_differences(metric, n, convention, reduce):
    """Eq. 4 against central differences of the objective by Arm.jacobian and the SVD, at
    chart points away from the chart's edge (where ∂q₂/∂qₖ blows up)."""
    arm = chain(n, convention, seed=n)
    d, branch, points, _ = chart_points(arm, 200, seed=2 * n)
    _, _, gradient = chart_gradient(arm, metric, d, branch, points, reduce)
    step = 1e-6
    numeric = np.empty_like(d)
    for k in range(d.shape[1]):
        offset = np.zeros(d.shape[1])
        offset[k] = step
        up = svd_objective(arm, metric, d + offset, branch, points, reduce)
        down = svd_objective(arm, metric, d - offset, branch, points, reduce)
        numeric[:, k] = (up - down) / (2 * step)
    # Away from the chart's edge: the RR arm (a₁, ℓ) at least 2° from stretched or folded.
    q, _ = _configuration(arm, d, branch, points)
    elbow = np.abs(np.sin(arm.to_relative(q)[:, 1] + np.angle(_rigid(arm, d))))
    regular = elbow > np.sin(np.radians(2.0))
    assert regular.sum() > 150
    scale = np.maximum(np.linalg.norm(numeric, axis=-1), 1e-3)[:, None]
    error = np.abs(gradient - numeric) / scale
    assert np.all(error[regular] < 1e-4), np.max(error[regular])
    assert np.median(error[regular]) < 1e-6


def _rigid(arm, d):
    """The rigid distal link ``v`` (complex) of distal joints ``d`` in link 2's frame."""
    angles = np.concatenate([np.zeros((len(d), 1)), np.cumsum(d, axis=-1)], axis=-1)
    return np.sum(np.asarray(arm.lengths[1:]) * np.exp(1j * angles), axis=-1)


@pytest.mark.parametrize("convention", ["relative", "absolute"])
@pytest.mark.parametrize("metric", ["isotropy", "yoshikawa"])
def test_at_the_base_the_gradient_is_the_one_along_the_reaching_lengths(metric, convention):
    """At the base (r = 0) only ℓ(d) = a₁ reaches: the gradient is the derivative of the
    objective along that level set, i.e. of f(project(d + h eₖ)) (eq. 6)."""
    arm = Arm("RRRRR", (1.0, 0.9, 0.8, 0.7, 0.6), angle_convention=convention)
    rng = np.random.default_rng(3)
    d = _project_length(arm, rng.uniform(-PI, PI, (60, 3)), 1.0)
    assert np.allclose(np.abs(_rigid(arm, d)), 1.0, atol=1e-12)
    points = np.zeros((60, 2))
    branch = np.ones(60)
    _, reachable, gradient = chart_gradient(arm, metric, d, branch, points)
    assert reachable.all()
    q, _ = _configuration(arm, d, branch, points)
    np.testing.assert_allclose(arm.forward_kinematics(q), 0.0, atol=1e-12)
    step = 1e-6
    numeric = np.empty_like(d)
    for k in range(3):
        offset = np.zeros(3)
        offset[k] = step
        up = svd_objective(arm, metric, _project_length(arm, d + offset, 1.0), branch, points)
        down = svd_objective(arm, metric, _project_length(arm, d - offset, 1.0), branch, points)
        numeric[:, k] = (up - down) / (2 * step)
    scale = np.maximum(np.linalg.norm(numeric, axis=-1), 1e-3)[:, None]
    assert np.max(np.abs(gradient - numeric) / scale) < 1e-5


# ---------------------------------------------------------------------------------- the search
def test_the_search_finds_a_known_maximum_at_every_radius():
    """Yoshikawa's measure of the RRR arm with unit links at radius r: the best over the
    self-motion, by a dense scan of q₃ with the closed-form IK (the same chart; the base is
    reached only at q₃ = ±2π/3), is the search's to the scan's resolution — and the search's
    configurations reach their points."""
    arm = Arm("RRR", (1.0, 1.0, 1.0))
    radii = np.linspace(0.0, 3.0, 31)
    points = np.stack([radii, np.zeros_like(radii)], axis=-1)
    found = best_over_self_motion(arm, "yoshikawa", points, SelfMotionBudget(64, 2, 100))
    q3 = np.concatenate([np.linspace(-PI, PI, 20001), [-2 * PI / 3, 2 * PI / 3]])  # + the base's
    best = np.full(radii.size, -np.inf)
    for sign in (1.0, -1.0):
        values, reachable = chart_values(
            arm,
            "yoshikawa",
            np.broadcast_to(q3[:, None, None], (q3.size, radii.size, 1)),
            np.full((q3.size, radii.size), sign),
            np.broadcast_to(points, (q3.size, radii.size, 2)),
        )
        best = np.maximum(best, np.where(reachable, values, -np.inf).max(axis=0))
    # The scan steps 3e-4 rad: the search is at least as good, and better by less than
    # what that step can miss.
    assert np.all(found.values >= best - 1e-12)
    assert np.all(found.values <= best + 1e-5)
    assert np.all(found.values >= found.sampled - 1e-15)  # never worse than the samples
    np.testing.assert_allclose(arm.forward_kinematics(found.q), points, atol=1e-12)
    np.testing.assert_allclose(svd_metric(arm.jacobian(found.q), "yoshikawa"), found.values)


def test_the_search_reaches_the_base_the_rim_and_nothing_outside():
    arm = Arm("RRRR", (1.0, 1.0, 1.0, 1.0))
    points = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, -4.0], [4.0 + 1e-6, 0.0], [3.0, 3.0]])
    found = best_over_self_motion(arm, "isotropy", points)
    np.testing.assert_array_equal(np.isfinite(found.values), [True, True, True, False, False])
    np.testing.assert_allclose(arm.forward_kinematics(found.q[:3]), points[:3], atol=1e-12)
    assert found.values[0] == pytest.approx(1.0, abs=1e-9)  # a square reaches the base
    assert np.isnan(found.q[3:]).all()


def test_the_search_keeps_joint_limits():
    arm = Arm(
        "RRRR", (1.0, 0.8, 0.6, 0.5), limits=((-1.0, 2.0), (-2.0, 0.5), (-PI, PI), (0.2, 2.5))
    )
    rng = np.random.default_rng(4)
    points = arm.forward_kinematics(rng.uniform(arm.lower, arm.upper, (200, 4)))
    found = best_over_self_motion(arm, "yoshikawa", points)
    assert np.isfinite(found.values).all()  # every point came from a configuration within them
    assert arm.within_limits(found.q).all()
    np.testing.assert_allclose(arm.forward_kinematics(found.q), points, atol=1e-12)


def test_the_budget_names_its_keys():
    with pytest.raises(ManipError, match=r"^grid\.samples: 0 must be >= 1$"):
        SelfMotionBudget(samples=0)
    with pytest.raises(ManipError, match=r"^grid\.starts: 9 must be in \[1, 8\]"):
        SelfMotionBudget(samples=4, starts=9)
    with pytest.raises(ManipError, match=r"^grid\.refine_steps: -1 must be >= 0$"):
        SelfMotionBudget(refine_steps=-1)
    with pytest.raises(ManipError, match=r"^arm\.lengths: .*first link > 0"):
        best_over_self_motion(Arm("RRR", (0.0, 1.0, 1.0)), "isotropy", np.zeros((1, 2)))
    with pytest.raises(ManipError, match=r"needs a redundant chain of revolute joints"):
        best_over_self_motion(Arm("RR", (1.0, 1.0)), "isotropy", np.zeros((1, 2)))


def brute_force_rrr(arm, metric, points, reduce, samples=20_000):
    """The best metric over an RRR arm's self-motion by brute force: the last link's absolute
    angle on a dense grid, the wrist ``p − a₃ e^{iφ₃}`` reached by the RR arm ``(a₁, a₂)`` on
    both branches, the configurations outside the limits dropped. ``(K,)``, NaN where none."""
    a1, a2, a3 = arm.lengths
    rr = Arm("RR", (a1, a2), angle_convention="absolute")
    phi = np.linspace(-PI, PI, samples, endpoint=False)  # (S,)
    wrist = points[:, None, :] - a3 * np.stack([np.cos(phi), np.sin(phi)], -1)  # (K, S, 2)
    metric_of = metric_function(metric)
    best = np.full(points.shape[0], np.nan)
    for elbow in ("up", "down"):
        theta, reachable = rr.inverse_kinematics(wrist, elbow=elbow)  # absolute link angles
        absolute = np.concatenate(
            [theta, np.broadcast_to(phi[None, :, None], (*wrist.shape[:-1], 1))], -1
        )
        q = (
            absolute
            if arm.angle_convention == "absolute"
            else arm.from_relative(
                Arm("RRR", arm.lengths, angle_convention="absolute").to_relative(absolute)
            )
        )
        q = wrap_angle(q)
        reachable &= arm.within_limits(q)
        values = np.where(reachable, metric_of(arm.jacobian(q)), np.nan)
        reduced = np.nanmax(values, axis=1) if reduce == "max" else np.nanmin(values, axis=1)
        best = np.fmax(best, reduced) if reduce == "max" else np.fmin(best, reduced)
    return best


@pytest.mark.filterwarnings("ignore:All-NaN slice")
@pytest.mark.parametrize("reduce", ["max", "min"])
@pytest.mark.parametrize("convention", ["relative", "absolute"])
def test_the_search_with_limits_matches_brute_force_in_both_conventions(convention, reduce):
    """Limits in the arm's own coordinates (absolute link angles or relative joint angles),
    both reductions: the search is at least as good as a dense brute force of the self-motion
    (to its resolution), keeps the limits and reaches its points."""
    arm = Arm(
        "RRR", (1.0, 0.8, 0.6), limits=((-1.0, 2.0), (-2.0, 1.5), (-2.5, 2.5)),
        angle_convention=convention,
    )  # fmt: skip
    rng = np.random.default_rng(7)
    points = arm.forward_kinematics(rng.uniform(arm.lower, arm.upper, (60, 3)))
    for metric in ["isotropy", "yoshikawa"]:
        found = best_over_self_motion(arm, metric, points, reduce=reduce)
        expected = brute_force_rrr(arm, metric, points, reduce)
        assert np.isfinite(expected).all() and np.isfinite(found.values).all()
        sign = 1.0 if reduce == "max" else -1.0
        assert np.all(sign * found.values >= sign * expected - 1e-5), np.max(
            sign * (expected - found.values)
        )
        assert arm.within_limits(found.q).all()
        np.testing.assert_allclose(arm.forward_kinematics(found.q), points, atol=1e-12)


def test_the_map_per_radius_equals_a_search_at_every_node():
    """Where the arm turns as a whole the grid searches once per radius and turns the answer
    to each node's bearing; a search at every node, without that, finds the same values."""
    arm = Arm("RRRR", (1.0, 0.7, 0.9, 0.5))
    grid = self_motion_task_grid(arm, "yoshikawa", 17)
    reached = grid.reachable
    per_node = best_over_self_motion(arm, "yoshikawa", grid.points[reached])
    np.testing.assert_allclose(grid.values[reached], per_node.values, rtol=0, atol=1e-7)
    np.testing.assert_allclose(
        arm.forward_kinematics(grid.q[reached]), grid.points[reached], atol=1e-9
    )


def test_the_rrrr_map_is_the_brute_force_at_every_node_both_ways():
    """An RRRR arm (the n-link workspace job's) on a 21² grid: at every reachable node the map is
    within 1e-3 of a brute force over the self-motion that shares nothing with the search
    (tests/rrrr_reference.py: the last two links' absolute angles on a grid, exact IK of the
    first two, zoomed), both ways: not worse (the search finds the best basin) and not better
    (the map's values are those of real configurations on the point). Measured: within 7e-5."""
    arm = Arm("RRRR", (1.0, 1.0, 1.0, 1.0))
    grid = self_motion_task_grid(arm, "isotropy", 21)
    reached = grid.reachable
    reference = rrrr_brute_force(arm, "isotropy", grid.points[reached], per_joint=48)
    assert np.isfinite(reference).all() and reached.sum() == 317
    np.testing.assert_allclose(grid.values[reached], reference, rtol=0, atol=1e-3)


@pytest.fixture
def flat_metric():
    """``‖J‖_F = √tr T′`` registered for the test: its ascent weights are flat, ``W = I``."""

    def frobenius(lambda_max, determinant):
        return np.sqrt(lambda_max + np.where(lambda_max > 0.0, determinant / lambda_max, 0.0))

    def identity(a, b, c):
        return np.ones_like(a), np.zeros_like(b), np.ones_like(c)

    metrics.METRICS.register("frobenius", metrics.Metric("frobenius", frobenius, identity, "‖J‖"))
    try:
        yield "frobenius"
    finally:
        metrics.METRICS.unregister("frobenius")


@pytest.mark.parametrize("convention", ["relative", "absolute"])
def test_on_the_charts_edge_the_gradient_is_nan_without_a_warning(flat_metric, convention):
    """With q₃ = 1 and q₂ = −½ (RRR, equal links) the first link is along the point, t′₁ ∥ u:
    the chart's edge, where ∂q₂/∂q₃ is infinite. Flat weights make W w ∥ u too (inf · 0)."""
    arm = Arm("RRR", (1.0, 1.0, 1.0), angle_convention=convention)
    radii = [1.0 + 2.0 * np.cos(0.5), 2.0 * np.cos(0.5) - 1.0]
    points = np.array([[r, 0.0] for r in radii for _ in (1, -1)] + [[1.2, 0.9]])
    branch = np.array([1.0, -1.0, 1.0, -1.0, 1.0])
    d = np.ones((5, 1))
    q, reachable = _configuration(arm, d, branch, points)
    assert reachable.all()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for metric in [flat_metric, *METRICS]:
            _, _, gradient = chart_gradient(arm, metric, d, branch, points)
            assert np.isnan(gradient[:4]).all() and np.isfinite(gradient[4]).all(), metric
        found = best_over_self_motion(arm, flat_metric, np.array([[2.0, 1.0], [3.0, 0.0]]))
    frobenius = np.linalg.norm(arm.jacobian(q), axis=(-2, -1))
    values, _ = chart_values(arm, flat_metric, d, branch, points)
    np.testing.assert_allclose(values, frobenius, rtol=1e-12)
    # At the rim the only configuration is the stretched arm: column k of J is P t′ₖ in relative
    # angles (|t′ₖ| = 3, 2, 1), P lₖ in absolute ones (|lₖ| = 1).
    rim = {"relative": np.sqrt(14.0), "absolute": np.sqrt(3.0)}[convention]
    assert found.values[1] == pytest.approx(rim, rel=1e-12)


@pytest.mark.parametrize("convention", ["relative", "absolute"])
def test_the_charts_reachability_is_arm_within_limits_of_its_configuration(convention):
    """Eq. 2's limit test without a configuration against Arm.within_limits of the one
    _configuration assembles, with limits on the shoulder, the elbow and a distal joint."""
    limits = ((-1.0, 2.0), (-2.0, 0.5), (-PI, PI), (0.2, 2.5))
    arm = Arm("RRRR", (1.0, 0.8, 0.6, 0.5), limits=limits, angle_convention=convention)
    d, branch, points, _ = chart_points(arm, 400, seed=11)  # reachable, in or out of limits
    _, expected = _configuration(arm, d, branch, points)
    assert 10 < expected.sum() < 390  # both outcomes occur
    for metric in METRICS:
        _, reachable = chart_values(arm, metric, d, branch, points)
        np.testing.assert_array_equal(reachable, expected)
        _, reachable, _ = chart_gradient(arm, metric, d, branch, points)
        np.testing.assert_array_equal(reachable, expected)


@pytest.mark.parametrize("convention", ["relative", "absolute"])
def test_the_chart_takes_any_leading_batch_shape(convention):
    """``d: (..., n − 2)``: a (6, 50) batch of RRRRR chart points, some at the base, gives,
    point by point, what the same points give as one flat batch."""
    arm = chain(5, convention)
    d, branch, points, _ = chart_points(arm, 300, seed=5)
    points[::7] = 0.0  # at the base: the gradient along the level set of ℓ
    for metric in METRICS:
        flat = chart_gradient(arm, metric, d, branch, points)
        batched = chart_gradient(
            arm, metric, d.reshape(6, 50, 3), branch.reshape(6, 50), points.reshape(6, 50, 2)
        )
        for whole, part in zip(flat, batched, strict=True):
            np.testing.assert_array_equal(part.reshape(whole.shape), whole)


@pytest.mark.parametrize("convention", ["relative", "absolute"])
def test_at_the_base_with_the_distal_chain_stretched_the_gradient_is_finite(convention):
    """(1, 0.5, 0.25, 0.25) at the base with d = 0: ℓ = a₁ at its maximum, so ∇ℓ = 0 and the
    level set's projection removes nothing (no 0/0)."""
    arm = Arm("RRRR", (1.0, 0.5, 0.25, 0.25), angle_convention=convention)
    for metric in METRICS:
        _, reachable, gradient = chart_gradient(
            arm, metric, np.zeros((1, 2)), np.ones(1), np.zeros((1, 2))
        )
        assert reachable.all()  # (the arm is folded flat: singular, its metric 0 or inf)
        assert np.isfinite(gradient).all(), metric


def test_the_charts_reach_has_the_slack_of_rr_elbow_and_beyond_it_the_nearest_rim():
    """RRR (1, 1, 1), d = 0: the RR arm (a₁, ℓ) = (1, 2) reaches 1 ≤ r ≤ 3 with a slack of
    10⁻⁹ (a₁ + ℓ) = 3·10⁻⁹, as Arm.inverse_kinematics allows."""
    arm = Arm("RRR", (1.0, 1.0, 1.0))
    slack = 3e-9
    radii = np.array([3.0 + 0.5 * slack, 1.0 - 0.5 * slack, 3.0 + 2.0 * slack, 1.0 - 2.0 * slack])
    points = np.stack([radii, np.zeros(4)], -1)
    for metric in METRICS:
        _, reachable = chart_values(arm, metric, np.zeros((4, 1)), np.ones(4), points)
        np.testing.assert_array_equal(reachable, [True, True, False, False])
    # Inside the inner rim and outside the outer one the chart places the nearest boundary
    # configuration (cos γ clipped, as rr_elbow): finite, at the rim point nearest the target.
    points = np.array([[0.3, 0.4], [6.0, -8.0]])
    q, reachable = _configuration(arm, np.zeros((2, 1)), np.ones(2), points)
    assert not reachable.any()
    np.testing.assert_allclose(arm.forward_kinematics(q), [[0.6, 0.8], [1.8, -2.4]], atol=1e-12)
    for metric in METRICS:
        values, _ = chart_values(arm, metric, np.zeros((2, 1)), np.ones(2), points)
        assert not np.isnan(values).any(), metric


def _random_rows_on_the_x_axis(seed: int, count: int):
    """``count`` ascent rows of the RRRR arm (1, .7, .9, .5): targets at random radii in
    [0.3, 2.8] on the x axis, random distal joints and branches; ``(arm, points, start,
    branch)``."""
    arm = Arm("RRRR", (1.0, 0.7, 0.9, 0.5))
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.3, 2.8, count)
    points = np.stack([radius, np.zeros_like(radius)], axis=-1)
    start = rng.uniform(-PI, PI, (count, 2))
    branch = rng.choice([-1.0, 1.0], count)
    return arm, points, start, branch


@pytest.mark.filterwarnings("ignore:invalid value encountered in subtract")
@pytest.mark.parametrize(("metric", "reduce"), [("yoshikawa", "max"), ("isotropy", "max"),
                                                ("condition", "min")])  # fmt: skip
def test_the_ascent_never_loses_and_where_it_converged_the_metric_is_stationary(metric, reduce):
    """The quasi-Newton ascent from random chart points of an RRRR arm: each row's score is
    never below its start and is the chart's value at the row's final distal joints, and where
    a row reports convergence, central differences of the chart's values along the distal
    joints vanish (relative to the value): a local optimum, not merely a stalled step."""
    arm, points, start, branch = _random_rows_on_the_x_axis(seed=5, count=40)
    values, reachable = chart_values(arm, metric, start, branch, points)
    start_score = _score(values, reachable, reduce)
    score, d, converged = _ascend(arm, metric, reduce, start_score, start, branch, points, 150)
    alive = np.isfinite(start_score)
    assert alive.sum() >= 20 and converged[alive].sum() >= 0.8 * alive.sum()
    assert np.all(score[alive] >= start_score[alive])
    final, final_reachable = chart_values(arm, metric, d, branch, points)
    np.testing.assert_array_equal(_score(final, final_reachable, reduce)[alive], score[alive])
    step = 1e-5
    difference = np.stack(
        [
            chart_values(arm, metric, d + step * e, branch, points)[0]
            - chart_values(arm, metric, d - step * e, branch, points)[0]
            for e in np.eye(2)
        ],
        axis=-1,
    ) / (2 * step)
    done = alive & converged
    assert np.all(np.linalg.norm(difference[done], axis=-1) < 1e-4 * np.maximum(1.0, final[done]))


@pytest.mark.parametrize("metric", ["isotropy", "yoshikawa"])
def test_spreading_to_neighbours_is_never_worse_and_ends_where_no_neighbour_helps(metric):
    """With a budget too small to search well, points on a line of radii (each one's
    neighbours the radii beside it) share their configurations: the map is nowhere worse
    than without neighbours, better at most points, and at the end no point's value is beaten
    by a neighbour's final distal joints and branch tried on it (the passes' fixed point)."""
    arm = Arm("RRRR", (1.0, 0.7, 0.9, 0.5))
    radius = np.linspace(0.3, 2.8, 30)
    points = np.stack([radius, np.zeros_like(radius)], axis=-1)
    index = np.arange(30)
    neighbours = np.stack([index - 1, np.where(index + 1 < 30, index + 1, -1)], axis=-1)
    budget = SelfMotionBudget(4, 1, 3)
    alone = best_over_self_motion(arm, metric, points, budget)
    shared = best_over_self_motion(arm, metric, points, budget, neighbours=neighbours)
    assert np.all(shared.values >= alone.values)
    assert np.sum(shared.values > alone.values + 1e-9) >= 15
    np.testing.assert_allclose(arm.forward_kinematics(shared.q), points, atol=1e-12)
    # Each result's chart point: its relative distal joints, and the branch that gives its value.
    d = arm.to_relative(shared.q)[:, 2:]
    on_branch = np.stack(
        [chart_values(arm, metric, d, np.full(30, sign), points)[0] for sign in (1.0, -1.0)],
        axis=-1,
    )
    gap = np.abs(on_branch - shared.values[:, None])
    assert np.all(gap.min(axis=-1) < 1e-12)
    branch = np.where(gap[:, 0] <= gap[:, 1], 1.0, -1.0)
    for column in range(2):
        source = neighbours[:, column]
        has = source >= 0
        values, reachable = chart_values(arm, metric, d[source[has]], branch[source[has]],
                                         points[has])  # fmt: skip
        tried = np.where(reachable, values, -np.inf)
        assert np.all(tried <= shared.values[has] * (1 + 1e-12))


def _distal_length_by_forward_kinematics(arm, d):
    """``ℓ``: the reach of links 2 … n as an arm of their own, joint 2 at 0 (eq. 1)."""
    chain = Arm("R" * (arm.dof - 1), arm.lengths[1:])
    q = np.concatenate([np.zeros((*d.shape[:-1], 1)), d], axis=-1)
    return np.linalg.norm(chain.forward_kinematics(q), axis=-1)


def test_projecting_onto_a_distal_length_reaches_it_and_its_first_step_is_the_newton_step():
    """eq. 6 on an RRRRR arm (distal joints q₃ … q₅, q₄'s limited): the projection reaches
    ``ℓ*`` to 10⁻¹⁴ Σa, one iteration is ``d − (ℓ − ℓ*) ∇ℓ / |∇ℓ|²`` with ``∇ℓ`` by central
    differences, full-turn joints come back wrapped to (−π, π] and the limited one as it is."""
    arm = Arm("RRRRR", (1.0, 0.9, 0.8, 0.7, 0.6),
              limits=((-PI, PI), (-PI, PI), (-PI, PI), (-2.5, 2.5), (-PI, PI)))  # fmt: skip
    rng = np.random.default_rng(11)
    d = rng.uniform(-3.1, 3.1, (50, 3))  # near ±π: steps cross it
    wanted = rng.uniform(0.6, 2.2, 50)  # the distal chain's lengths span [0, 2.4]
    projected = _project_length(arm, d, wanted)
    np.testing.assert_allclose(
        _distal_length_by_forward_kinematics(arm, projected), wanted, rtol=0, atol=4e-14 * 4.0
    )
    assert np.all((projected[:, [0, 2]] > -PI) & (projected[:, [0, 2]] <= PI))
    one = _project_length(arm, d, wanted, iterations=1)
    step = 1e-6
    gradient = np.stack(
        [
            _distal_length_by_forward_kinematics(arm, d + step * e)
            - _distal_length_by_forward_kinematics(arm, d - step * e)
            for e in np.eye(3)
        ],
        axis=-1,
    ) / (2 * step)
    error = _distal_length_by_forward_kinematics(arm, d) - wanted
    newton = d - (error / np.sum(gradient**2, axis=-1))[:, None] * gradient
    newton[:, [0, 2]] = wrap_angle(newton[:, [0, 2]])
    np.testing.assert_allclose(one, newton, atol=1e-7)
    assert np.any(np.abs(newton[:, 1]) > PI)  # the limited joint's step left (−π, π]
    # (..., n − 2) batches and a scalar length.
    batch = _project_length(arm, d.reshape(5, 10, 3), 1.2)
    assert batch.shape == (5, 10, 3)
    np.testing.assert_allclose(_distal_length_by_forward_kinematics(arm, batch), 1.2, atol=1e-13)


def test_stretching_towards_the_stretched_chain_stops_where_the_length_is_reached():
    """``_stretch_to``: on the segment from ``d`` to the stretched chain, the first point
    (to 2⁻³⁰ of the way) whose distal length reaches ``ℓ*``; the stretched chain where even
    it is shorter."""
    arm = Arm("RRRR", (1.0, 0.8, 0.7, 0.6))
    rng = np.random.default_rng(2)
    d = rng.uniform(-PI, PI, (40, 2))
    stretched = np.zeros(2)
    start = _distal_length_by_forward_kinematics(arm, d)
    wanted = start + rng.uniform(0.0, 1.0, 40) * (2.1 - start)  # ℓ(stretched) = 2.1
    wanted[:5] = 2.2  # longer than the stretched chain
    moved = _stretch_to(arm, stretched, d, wanted)
    share = np.linalg.norm(moved - d, axis=-1) / np.linalg.norm(stretched - d, axis=-1)
    np.testing.assert_allclose(moved, d + share[:, None] * (stretched - d), atol=1e-12)
    np.testing.assert_allclose(moved[:5], 0.0, atol=1e-12)
    reached = _distal_length_by_forward_kinematics(arm, moved[5:])
    assert np.all(reached >= wanted[5:] - 1e-12)
    # Along the segment ℓ stays below ℓ* before that share (a scan at 1/400 steps).
    along = np.linspace(0.0, 1.0, 401)[:, None]
    lengths = _distal_length_by_forward_kinematics(
        arm, d[None, 5:] + along[..., None] * (stretched - d[None, 5:])
    )  # (401, 35)
    below = lengths < wanted[None, 5:]
    first_reached = np.argmax(~below, axis=0) / 400  # the scan's first share reaching ℓ*
    assert np.all(share[5:] <= first_reached + 1e-9)
    assert np.all(share[5:] > first_reached - 1 / 400 - 1e-9)


@pytest.mark.parametrize(("metric", "reduce"), [("yoshikawa", "max"), ("isotropy", "min")])
def test_with_few_samples_the_points_they_miss_near_the_base_and_rim_are_still_solved(
    metric, reduce
):
    """Near the base and the rim only a thin band of distal lengths reaches a point (eq. 2),
    which 8 Halton samples miss: the repaired starts (samples moved onto a length that
    reaches) must still find the optimum, both ways, of a dense scan of q₃ (RRR, the chart's
    one distal joint, 2·10⁴ steps)."""
    arm = Arm("RRR", (1.0, 0.8, 0.6))
    radii = np.array([0.0, 0.01, 0.2, 0.4, 2.3, 2.35, 2.38, 2.399])
    points = np.stack([radii, np.zeros_like(radii)], axis=-1)
    found = best_over_self_motion(arm, metric, points, SelfMotionBudget(8, 4, 100), reduce)
    q3 = np.linspace(-PI, PI, 20001)
    sign = 1.0 if reduce == "max" else -1.0
    best = np.full(radii.size, -np.inf)
    for branch in (1.0, -1.0):
        values, reachable = chart_values(
            arm,
            metric,
            np.broadcast_to(q3[:, None, None], (q3.size, radii.size, 1)),
            np.full((q3.size, radii.size), branch),
            np.broadcast_to(points, (q3.size, radii.size, 2)),
        )
        best = np.maximum(best, np.where(reachable, sign * values, -np.inf).max(axis=0))
    assert np.isfinite(best).all()
    gap = sign * found.values - best  # ≥ 0 up to the scan's resolution, and small
    assert np.all(gap > -1e-9) and np.all(gap < 1e-4), gap
    np.testing.assert_allclose(arm.forward_kinematics(found.q), points, atol=1e-12)


def _four_points_two_at_their_worst(scan: int):
    """Four points of an RRR arm (1, 0.8, 0.6) at radii 1.5 … 1.56 on the x axis, their
    Yoshikawa index over a ``scan``-point scan of q₃ (NaN where unreachable), points 0 and 3
    started at the best of it, 1 and 2 at the worst, each neighbouring the next point out
    (1 → 0, 2 → 3 after an empty slot): ``(arm, points, values, d, branch, score,
    neighbours)`` as ``_spread`` takes them."""
    arm = Arm("RRR", (1.0, 0.8, 0.6))
    radii = np.array([1.5, 1.52, 1.54, 1.56])
    points = np.stack([radii, np.zeros_like(radii)], axis=-1)
    q3 = np.linspace(-PI, PI, scan)
    values, reachable = chart_values(
        arm, "yoshikawa", np.broadcast_to(q3[:, None, None], (q3.size, 4, 1)),
        np.ones((q3.size, 4)), np.broadcast_to(points, (q3.size, 4, 2)),
    )  # fmt: skip
    values = np.where(reachable, values, np.nan)
    best, worst = np.nanargmax(values, axis=0), np.nanargmin(values, axis=0)
    d = q3[np.where([True, False, False, True], best, worst)][:, None]
    branch = np.ones(4)
    score = _score(*chart_values(arm, "yoshikawa", d, branch, points), "max")
    neighbours = np.array([[-1, -1], [0, -1], [-1, 3], [-1, -1]])
    return arm, points, values, d, branch, score, neighbours


def test_a_point_takes_a_better_neighbours_start_whichever_its_index():
    """``_spread`` on four points of an RRR arm set up by hand: points 1 and 2 start at the
    worst of their self-motion; point 1's one neighbour is point 0 (the first index), point
    2's is point 3 (the last) after an empty slot (−1). Each takes its neighbour's
    configuration, which beats its own, and climbs from it: it ends at least as good as
    that start on it, and at the best of a dense scan of its self-motion."""
    arm, points, values, d, branch, score, neighbours = _four_points_two_at_their_worst(20001)
    starts = {1: d[0], 2: d[3]}
    on_point = {k: chart_values(arm, "yoshikawa", v[None], branch[:1], points[k : k + 1])[0][0]
                for k, v in starts.items()}  # fmt: skip
    assert on_point[1] > score[1] + 0.01 and on_point[2] > score[2] + 0.01
    converged = np.zeros(4, dtype=bool)
    _spread(arm, "yoshikawa", "max", points, neighbours, 100, score, d, branch, converged, _ascend)
    for k in (1, 2):
        assert score[k] >= on_point[k]
        assert score[k] == pytest.approx(np.nanmax(values[:, k]), abs=1e-6)


def test_the_ascent_of_each_row_is_the_ascent_of_that_row_alone():
    """The rows of ``_ascend`` are independent searches: each row climbed alone (a batch of
    one, or of the others without it) ends where it ends in the batch, with the same score
    and the same convergence."""
    arm, points, start, branch = _random_rows_on_the_x_axis(seed=8, count=8)
    start_score = _score(*chart_values(arm, "isotropy", start, branch, points), "max")
    assert np.isfinite(start_score).sum() >= 4
    batch = _ascend(arm, "isotropy", "max", start_score, start, branch, points, 60)
    for k in range(8):
        alone = _ascend(arm, "isotropy", "max", start_score[k : k + 1], start[k : k + 1],
                        branch[k : k + 1], points[k : k + 1], 60)  # fmt: skip
        np.testing.assert_allclose(alone[0], batch[0][k : k + 1], rtol=1e-12, atol=0)
        np.testing.assert_allclose(alone[1], batch[1][k : k + 1], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(alone[2], batch[2][k : k + 1])


@pytest.mark.parametrize(("lower", "upper"), [(-2.75, 2.7), (-2.7, 2.75)])
def test_a_limited_distal_joint_whose_optimum_is_its_limit_ends_exactly_on_it(lower, upper):
    """RRR with q₃ limited to a span between 5.3 rad and a full turn, Yoshikawa's measure
    minimised at radii 0.8 – 1.2: over the free self-motion the minimum lies beyond the
    limits (near q₃ = ±π), so within them it is at the wider limit (a dense scan of q₃, both
    branches, with the limits themselves). The ascent stops at the limit (the trial projected
    onto the box), not short of it: q₃ is that limit to 10⁻¹² and the value the scan's minimum."""
    free = Arm("RRR", (1.0, 0.8, 0.6))
    arm = Arm("RRR", free.lengths, limits=((-PI, PI), (-PI, PI), (lower, upper)))
    radii = np.array([0.8, 0.9, 1.0, 1.1, 1.2])
    bearing = np.linspace(-2.0, 2.5, radii.size)
    points = radii[:, None] * np.stack([np.cos(bearing), np.sin(bearing)], axis=-1)
    found = best_over_self_motion(arm, "yoshikawa", points, reduce="min")
    q3 = np.concatenate([np.linspace(lower, upper, 20001), np.linspace(-PI, PI, 20001)])
    inside = (q3 >= lower) & (q3 <= upper)
    lowest = np.full(radii.size, np.inf)
    for sign in (1.0, -1.0):
        values, reachable = chart_values(
            free, "yoshikawa", np.broadcast_to(q3[:, None, None], (q3.size, radii.size, 1)),
            np.full((q3.size, radii.size), sign), np.broadcast_to(points, (q3.size, radii.size, 2)),
        )  # fmt: skip
        values = np.where(reachable, values, np.inf)
        assert np.all(values[~inside].min(axis=0) < values[inside].min(axis=0) - 1e-3)
        lowest = np.minimum(lowest, values[inside].min(axis=0))
    wider = lower if -lower > upper else upper
    np.testing.assert_allclose(found.q[:, 2], wider, rtol=0, atol=1e-12)
    np.testing.assert_allclose(found.values, lowest, rtol=0, atol=1e-12)
    np.testing.assert_allclose(arm.forward_kinematics(found.q), points, atol=1e-12)


def test_a_row_without_an_ascent_direction_stops_at_once_and_counts_as_converged():
    """On the chart's edge (RRR, equal links, q₃ = 1, the first link along the point) the
    gradient is undefined: such a row has no direction to climb, so the ascent leaves it as
    it is and reports it converged at the first step, while a regular row beside it climbs."""
    arm = Arm("RRR", (1.0, 1.0, 1.0))
    radii = [1.0 + 2.0 * np.cos(0.5), 2.0 * np.cos(0.5) - 1.0]
    points = np.array([[r, 0.0] for r in radii for _ in (1, -1)] + [[1.2, 0.9]])
    branch = np.array([1.0, -1.0, 1.0, -1.0, 1.0])
    d = np.ones((5, 1))
    start_score = _score(*chart_values(arm, "isotropy", d, branch, points), "max")
    assert np.isfinite(start_score).all()
    score, final, converged = _ascend(arm, "isotropy", "max", start_score, d, branch, points, 1)
    np.testing.assert_array_equal(converged, [True, True, True, True, False])
    np.testing.assert_array_equal(score[:4], start_score[:4])
    np.testing.assert_array_equal(final[:4], d[:4])
    assert score[4] > start_score[4]


@pytest.mark.parametrize("metric", ["isotropy", "yoshikawa"])
def test_near_the_base_and_the_rim_the_rrrr_map_is_the_brute_force_both_ways(metric):
    """Where only a thin band of distal lengths reaches a point (at and near the base, near the
    rim: eq. 2), ascent steps leave the band and are put back onto it: the search must still
    be the brute force of the self-motion (tests/rrrr_reference.py) to 10⁻⁶ both ways, with
    the default budget and, at the base and the rim, with 16 samples."""
    arm = Arm("RRRR", (1.0, 0.7, 0.9, 0.5))
    reach = 3.1
    radii = np.array([0.0, 0.005, 0.06, 0.15, *(reach - np.array([0.15, 0.05, 0.01, 1e-3]))])
    bearing = np.linspace(-2.5, 2.9, radii.size)
    points = radii[:, None] * np.stack([np.cos(bearing), np.sin(bearing)], axis=-1)
    reference = rrrr_brute_force(arm, metric, points, per_joint=48)
    assert np.isfinite(reference).all()
    found = best_over_self_motion(arm, metric, points)
    np.testing.assert_allclose(found.values, reference, rtol=0, atol=1e-6)
    thin = np.array([0, 1, 4, 5, 6, 7])
    few = best_over_self_motion(arm, metric, points[thin], SelfMotionBudget(16, 2, 60))
    np.testing.assert_allclose(few.values, reference[thin], rtol=0, atol=1e-6)


@pytest.mark.parametrize(
    ("lengths", "metric", "reduce"),
    [((1.0, 0.8, 0.6), "yoshikawa", "max"), ((1.0, 0.8, 0.6), "isotropy", "min"),
     ((1.0, 0.7, 0.9, 0.5), "isotropy", "max"), ((1.0, 0.7, 0.9, 0.5), "condition", "min")],
)  # fmt: skip
def test_the_search_is_the_best_ascent_from_the_best_starts_of_all_the_samples(
    lengths, metric, reduce
):
    """Steps 1 and 2 of the search restated: every sample (the stretched chain first, then the
    Halton samples) on both branches is scored at each point, the ``starts`` best are climbed
    (``_ascend``, rows independent) and the best climb is the point's value; the best sample
    is ``sampled``. RRR and RRRR at radii 0.8 – 1.2, which at least ``starts`` samples reach
    (no repair), 40 samples (three blocks of 16), 6 starts."""
    arm = Arm("R" * len(lengths), lengths)
    dims = arm.dof - 2
    radii = np.linspace(0.8, 1.2, 5)
    bearing = np.linspace(-3.0, 3.0, radii.size)
    points = radii[:, None] * np.stack([np.cos(bearing), np.sin(bearing)], axis=-1)
    budget = SelfMotionBudget(40, 6, 30)
    found = best_over_self_motion(arm, metric, points, budget, reduce)
    samples = np.concatenate([np.zeros((1, dims)), distal_samples(arm, 40)])
    d = np.repeat(samples, 2, axis=0)  # (82, n − 2): each sample on branch +1, then −1
    branch = np.tile([1.0, -1.0], samples.shape[0])
    score = _score(*chart_values(arm, metric, np.broadcast_to(d[:, None, :], (82, 5, dims)),
                                 np.broadcast_to(branch[:, None], (82, 5)),
                                 np.broadcast_to(points, (82, 5, 2))), reduce)  # fmt: skip
    assert np.all(np.isfinite(score).sum(axis=0) >= 6)
    sign = 1.0 if reduce == "max" else -1.0
    np.testing.assert_array_equal(found.sampled, sign * score.max(axis=0))
    top = np.argsort(-score, axis=0, kind="stable")[:6]  # (6, 5) the best starts of each point
    columns = np.broadcast_to(np.arange(5), top.shape)
    targets = np.broadcast_to(points, (6, 5, 2)).reshape(-1, 2)
    climbed, _, _ = _ascend(arm, metric, reduce, score[top, columns].ravel(),
                            d[top].reshape(-1, dims), branch[top].ravel(), targets, 30)  # fmt: skip
    best_climb = sign * climbed.reshape(6, 5).max(axis=0)
    np.testing.assert_allclose(found.values, best_climb, rtol=1e-12)


@pytest.mark.parametrize(("lower", "upper", "nearest"), [(0.3, 2.0, 0.3), (-2.0, -0.3, -0.3)])
def test_a_limit_that_excludes_the_stretched_chain_moves_the_rim_to_its_nearest(
    lower, upper, nearest
):
    """RRR with q₃ limited away from 0: the longest distal chain within the limits is q₃ at
    the limit nearest 0 (ℓ falls with |q₃|), so the farthest points, at r = a₁ + ℓ(q₃*), are
    reached by that configuration alone, which no Halton sample hits: the search finds it
    there, within the limits and on the point."""
    arm = Arm("RRR", (1.0, 0.8, 0.6), limits=((-PI, PI), (-PI, PI), (lower, upper)))
    rim = 1.0 + abs(0.8 + 0.6 * np.exp(1j * nearest))
    bearing = np.array([-2.0, 0.0, 1.0, 3.0])
    points = rim * np.stack([np.cos(bearing), np.sin(bearing)], axis=-1)
    found = best_over_self_motion(arm, "isotropy", points, SelfMotionBudget(64, 2, 20))
    assert np.isfinite(found.values).all()
    np.testing.assert_allclose(found.q[:, 2], nearest, rtol=0, atol=1e-6)
    assert arm.within_limits(found.q).all()
    np.testing.assert_allclose(arm.forward_kinematics(found.q), points, atol=1e-9)


def test_the_search_reports_its_progress_and_unreachable_points_are_not_converged():
    """``progress(done, total)`` after the (one) block of points, with the counts; a point out
    of reach has no configuration, no value and did not converge; ``sampled`` is a float
    array like ``values``."""
    arm = Arm("RRRR", (1.0, 0.7, 0.9, 0.5))
    points = np.array([[1.0, 0.5], [5.0, 0.0], [0.2, -1.7]])
    calls = []
    budget = SelfMotionBudget(8, 2, 10)
    found = best_over_self_motion(
        arm, "isotropy", points, budget, progress=lambda done, total: calls.append((done, total))
    )
    assert calls == [(3, 3)]
    np.testing.assert_array_equal(np.isfinite(found.values), [True, False, True])
    assert not found.converged[1] and np.isnan(found.q[1]).all()
    assert found.sampled.dtype == found.values.dtype == np.float64


@pytest.mark.parametrize("lengths", [(1.0, 0.8, 0.6), (1.0, 0.7, 0.9, 0.5), (1.0, 1.2, 0.5, 0.4)])
def test_the_repair_gives_every_missed_point_as_many_starts_that_reach_it(lengths):
    """``_repair`` on points that fewer than ``starts`` of 8 samples (x 2 branches) reach — at
    and near the base, near the rim: afterwards each has ``starts`` starts, every one reaching
    it (eq. 2), each start's score the chart's value of its distal joints and branch, and
    none worse than the best the samples alone gave it."""
    arm = Arm("R" * len(lengths), lengths)
    dims, reach = arm.dof - 2, float(np.sum(lengths))
    radii = np.array([0.0, 1e-3, 0.01, reach - 0.01, reach - 1e-3])
    points = np.stack([radii, np.zeros_like(radii)], axis=-1)  # on the x-axis, and turned:
    points = np.concatenate([points, points @ np.array([[0.6, 0.8], [-0.8, 0.6]])])
    samples = np.concatenate([np.zeros((1, dims)), distal_samples(arm, 8)])
    d = np.repeat(samples, 2, axis=0)
    branch = np.tile([1.0, -1.0], samples.shape[0])
    k = d.shape[0]
    score = _score(*chart_values(arm, "isotropy", np.broadcast_to(d[:, None, :], (k, 10, dims)),
                                 np.broadcast_to(branch[:, None], (k, 10)),
                                 np.broadcast_to(points, (k, 10, 2))), "max")  # fmt: skip
    starts = 4
    top = np.argsort(-score, axis=0, kind="stable")[:starts]
    columns = np.broadcast_to(np.arange(10), top.shape)
    best_score, best_d, best_branch = score[top, columns], d[top].copy(), branch[top].copy()
    missed = np.flatnonzero(best_score.min(axis=0) == -np.inf)
    assert missed.size >= 8
    before = best_score.max(axis=0)
    _repair(arm, "isotropy", points, samples, "max", missed, best_score, best_d, best_branch)
    assert np.isfinite(best_score[:, missed]).all()
    again = _score(*chart_values(arm, "isotropy", best_d, best_branch,
                                 np.broadcast_to(points, (starts, 10, 2))), "max")  # fmt: skip
    np.testing.assert_array_equal(again[:, missed], best_score[:, missed])
    assert np.all(best_score.max(axis=0) >= before)


def test_primes_past_the_table_are_the_primes_of_a_sieve():
    """``_primes`` extends its table of 22 by trial division (chains of more than 24 links):
    the first 60 are those of a sieve of Eratosthenes."""
    sieve = np.ones(300, dtype=bool)
    sieve[:2] = False
    for p in range(2, 18):  # 17² < 300 < 18²
        if sieve[p]:
            sieve[p * p :: p] = False
    np.testing.assert_array_equal(_primes(60), np.flatnonzero(sieve)[:60])
    assert _primes(3) == [2, 3, 5]


def test_distal_samples_are_the_turned_halton_points_by_hand():
    """eq. 5 and eq. 7 by hand: the radical inverse of i = 1 … N in base bₘ (digits reversed
    after the point), turned by frac(√bₘ) mod 1, then 2π h wrapped for a full-turn joint and
    lo + h (hi − lo) for a limited one — including a span just under a full turn."""
    arm = Arm("RRRRR", (1.0, 0.9, 0.8, 0.7, 0.6),
              limits=((-PI, PI), (-PI, PI), (-PI, PI), (-2.9, 2.95), (0.1, 1.3)))  # fmt: skip
    count = 50
    expected = np.empty((count, 3))
    limits = [(-PI, PI), (-2.9, 2.95), (0.1, 1.3)]
    for m, (base, (lo, hi)) in enumerate(zip((2, 3, 5), limits, strict=True)):
        for i in range(1, count + 1):
            inverse, scale, k = 0.0, 1.0 / base, i
            while k:
                k, digit = divmod(k, base)
                inverse += digit * scale
                scale /= base
            h = (inverse + np.sqrt(base) - np.floor(np.sqrt(base))) % 1.0
            expected[i - 1, m] = wrap_angle(2 * PI * h) if m == 0 else lo + h * (hi - lo)
    np.testing.assert_allclose(distal_samples(arm, count), expected, rtol=0, atol=1e-12)


def test_the_first_ascent_step_is_first_step_long_along_the_gradient():
    """From ``H = I`` the first trial is ``d + (0.25 / |∇f|) ∇f``: where it improves the metric
    and stays within the reaching lengths, one step moves the distal joints by 0.25 rad
    along the gradient (RRRR at mid radii, where the reaching band is wide)."""
    arm = Arm("RRRR", (1.0, 0.7, 0.9, 0.5))
    rng = np.random.default_rng(12)
    q = rng.uniform(-PI, PI, (40, 4))
    points = arm.forward_kinematics(q)
    keep = np.hypot(points[:, 0], points[:, 1]) > 0.8
    points, start = points[keep], q[keep, 2:] + 0.2
    branch = np.ones(len(points))
    values, reachable, gradient = chart_gradient(arm, "isotropy", start, branch, points)
    start_score = _score(values, reachable, "max")
    score, d, _ = _ascend(arm, "isotropy", "max", start_score, start, branch, points, 1)
    moved = score > start_score
    assert moved.sum() >= 5
    expected = start + 0.25 * gradient / np.linalg.norm(gradient, axis=-1, keepdims=True)
    np.testing.assert_allclose(d[moved], expected[moved], rtol=0, atol=1e-12)


# ------------------------------------------- the seventh mutation run: the spread's block size
# (benchmarks/README.md, "Seventh run". Another block of tests may follow this one.)


@pytest.mark.parametrize("limited", [False, True], ids=["free", "limited"])
def test_the_map_does_not_depend_on_the_block_size_of_the_search_and_the_spread(
    monkeypatch, limited
):
    """Blocks only bound the memory: with three points a block (so that the spread's improved
    points fill several) the map is bitwise the one of the default blocks, on a line of radii
    of a free RRRR arm and on a task grid of a limited one (its neighbours the grid's)."""
    budget = SelfMotionBudget(4, 1, 3)
    if limited:
        arm = Arm("RRRR", (1.0, 0.7, 0.9, 0.5), limits=((-PI, PI), (-2.5, 2.5), (-2.0, 2.0),
                                                      (-1.5, 2.8)))  # fmt: skip

        def run():
            grid = self_motion_task_grid(arm, "isotropy", 9, budget)
            return grid.q, grid.values
    else:
        arm = Arm("RRRR", (1.0, 0.7, 0.9, 0.5))
        radius = np.linspace(0.3, 2.8, 30)
        points = np.stack([radius, np.zeros_like(radius)], axis=-1)
        index = np.arange(30)
        neighbours = np.stack([index - 1, np.where(index + 1 < 30, index + 1, -1)], axis=-1)

        def run():
            found = best_over_self_motion(arm, "isotropy", points, budget, neighbours=neighbours)
            return found.q, found.values, found.converged

    default = run()
    from manip import selfmotion

    monkeypatch.setattr(selfmotion, "block_points", lambda dof: 3)
    small = run()
    for got, expected in zip(small, default, strict=True):
        np.testing.assert_array_equal(got, expected)


# --------------------------------------- the sixth run's `_project_length` 33: a long limited joint


def test_the_projection_does_not_wrap_a_limited_joint_spanning_nearly_a_turn():
    """eq. 6 wraps only the full-turn joints: a limited distal joint, here of span 6.2 rad
    ((−3.1, 3.1), more than a radian short of a turn), whose Newton steps cross π keeps its
    coordinate past π (for the limits to act on), where a wrap would move it by −2π."""
    arm = Arm("RRRRR", (1.0, 0.9, 0.8, 0.7, 0.6),
              limits=((-PI, PI), (-PI, PI), (-PI, PI), (-3.1, 3.1), (-PI, PI)))  # fmt: skip
    rng = np.random.default_rng(5)
    d = rng.uniform(-1.0, 1.0, (40, 3))
    d[:, 1] = rng.uniform(3.10, 3.14, 40)  # just below π
    wanted = _distal_length_by_forward_kinematics(arm, d) * (1.0 + rng.uniform(-0.05, 0.05, 40))
    projected = _project_length(arm, d, wanted)
    np.testing.assert_allclose(
        _distal_length_by_forward_kinematics(arm, projected), wanted, rtol=0, atol=1e-13
    )
    assert np.any(projected[:, 1] > PI)  # some steps crossed π
    assert np.all(np.abs(projected[:, 1] - d[:, 1]) < 1.0)
    assert np.all((projected[:, [0, 2]] > -PI) & (projected[:, [0, 2]] <= PI))


# ----------------------------- issue 25, the sixth mutation run, second pass: its survivors
def _distal_length_by_hand(lengths, d):
    """``ℓ = |Σᵢ₌₂ aᵢ e^{i(q₃ + … + qᵢ)}|`` (relative angles, q₂ = 0): the distal chain's reach."""
    phases = np.concatenate([np.zeros((*d.shape[:-1], 1)), np.cumsum(d, axis=-1)], axis=-1)
    return np.abs(np.sum(np.asarray(lengths[1:]) * np.exp(1j * phases), axis=-1))


def _repaired_from_no_start(lengths, radii, bearing, sample_count, starts):
    """``_repair`` of points at ``radii`` and ``bearing`` on RR…R of ``lengths`` with no start
    from the samples (all −∞): the arm, the points, ℓ* of each (the middle of the reaching
    band), the samples (the stretched chain first) and the starts ``(score, d, branch)``."""
    arm = Arm("R" * len(lengths), lengths)
    dims, a1 = arm.dof - 2, lengths[0]
    distal = np.asarray(lengths[1:])
    shortest, longest = max(0.0, 2 * distal.max() - distal.sum()), float(distal.sum())
    points = radii[:, None] * np.stack([np.cos(bearing), np.sin(bearing)], axis=-1)
    wanted = 0.5 * (np.maximum(np.abs(radii - a1), shortest) + np.minimum(radii + a1, longest))
    samples = np.concatenate([np.zeros((1, dims)), distal_samples(arm, sample_count - 1)])
    best_score = np.full((starts, radii.size), -np.inf)
    best_d, best_branch = np.zeros((starts, radii.size, dims)), np.ones((starts, radii.size))
    _repair(arm, "isotropy", points, samples, "max", np.arange(radii.size), best_score, best_d,
            best_branch)  # fmt: skip
    return arm, points, wanted, samples, best_score, best_d, best_branch


def _repair_restated(arm, samples, point, wanted):
    """The repair's candidates for one point by its docstring: the 32 samples nearest in length
    to ℓ* (a full table of distances, not the code's window), each stretched towards the
    stretched chain first if shorter, put on ℓ*, on both branches; with their isotropy."""
    sample_lengths = _distal_length_by_hand(arm.lengths, samples)
    nearest = np.argsort(np.abs(sample_lengths - wanted), kind="stable")[:32]
    moved = samples[nearest].copy()
    short = sample_lengths[nearest] < wanted
    moved[short] = _stretch_to(arm, samples[0], moved[short], np.full(short.sum(), wanted))
    moved = _project_length(arm, moved, wanted)
    candidates = np.repeat(moved, 2, axis=0)
    signs = np.tile([1.0, -1.0], 32)
    score = _score(*chart_values(arm, "isotropy", candidates, signs,
                                 np.broadcast_to(point, (64, 2))), "max")  # fmt: skip
    return candidates, signs, score


@pytest.mark.parametrize("lengths", [(1.0, 1.2, 0.5, 0.4), (1.0, 0.7, 0.9, 0.5)])
def test_the_repair_moves_the_samples_nearest_in_length_onto_the_middle_of_the_reaching_band(
    lengths,
):
    """``_repair`` restated (its docstring, eq. 2 and 6): for a point at radius r the distal
    lengths that reach it are ``[max(|r − a₁|, ℓ_min), min(r + a₁, ℓ_max)]`` with
    ``ℓ_min = max(0, 2 max aᵢ − Σ aᵢ)``, ``ℓ_max = Σ aᵢ`` (i ≥ 2); ℓ* is its middle. The 32
    samples nearest in length to ℓ* (a full table of distances here, not the code's window),
    each stretched towards the stretched chain first if shorter, are put on ℓ*; on both branches
    the ``starts`` best of them are the point's starts. With no start from the samples (all
    −∞) every start is such a moved sample: its length is ℓ* (by hand, 10⁻⁹) and the starts are
    those of the restatement. 100 samples, so that the window is narrower than the samples."""
    radii = np.array([0.0, 0.3, 1.0, 1.7, sum(lengths) - 0.05])
    starts, count = 4, radii.size
    arm, points, wanted, samples, best_score, best_d, best_branch = _repaired_from_no_start(
        lengths, radii, np.linspace(0.4, 2.8, radii.size), 100, starts
    )
    on_band = _distal_length_by_hand(lengths, best_d)
    np.testing.assert_allclose(on_band, np.broadcast_to(wanted, on_band.shape), rtol=0, atol=1e-9)
    for k in range(count):
        candidates, signs, score = _repair_restated(arm, samples, points[k], wanted[k])
        top = np.argsort(-score, kind="stable")[:starts]
        np.testing.assert_allclose(best_score[:, k], score[top], rtol=0, atol=1e-12)
        np.testing.assert_allclose(best_d[:, k], candidates[top], rtol=0, atol=1e-9)
        tied = np.isclose(score[top][:, None], score[top][None, :], rtol=0, atol=1e-12).sum(1) > 1
        np.testing.assert_array_equal(best_branch[~tied, k], signs[top][~tied])  # at r = 0 the
        # branches of a sample tie (the point is on the first joint), either may come first


@pytest.mark.parametrize(("metric", "reduce", "seed"), [("isotropy", "max", 2),
                                                         ("condition", "min", 7)])  # fmt: skip
def test_where_the_ascent_converged_with_a_limited_joint_no_feasible_direction_improves(
    metric, reduce, seed
):
    """Converged means stationary on the box (first-order conditions): RRRR with q₄ limited to
    [−1, 1.2], 40 rows from the distal samples at random reachable points. At every converged
    row the central differences of the chart along q₃ vanish and along q₄ vanish or, at a limit,
    point out of the box (relative 10⁻⁵; the clean ascent ends at ~10⁻⁸). A quasi-Newton path
    that stalls against the limit is only stationary after the restart from ``H = I``, which
    slides along it."""
    arm = Arm("RRRR", (1.0, 0.7, 0.9, 0.5), limits=((-PI, PI), (-PI, PI), (-PI, PI), (-1.0, 1.2)))
    rng = np.random.default_rng(seed)
    q = rng.uniform(np.maximum(arm.lower, -PI), np.minimum(arm.upper, PI), (40, 4))
    points = arm.forward_kinematics(q)
    start = distal_samples(arm, 40)
    branch = rng.choice([-1.0, 1.0], 40)
    start_score = _score(*chart_values(arm, metric, start, branch, points), reduce)
    _, d, converged = _ascend(arm, metric, reduce, start_score, start, branch, points, 150)
    done = np.isfinite(start_score) & converged
    at_limit = (d[:, 1] <= -1.0 + 1e-9) | (d[:, 1] >= 1.2 - 1e-9)
    assert done.sum() >= 12 and (done & at_limit).sum() >= 3
    final = chart_values(arm, metric, d, branch, points)[0]
    step, sign = 1e-6, 1.0 if reduce == "max" else -1.0
    rise = sign * np.stack(
        [chart_values(arm, metric, d + step * e, branch, points)[0]
         - chart_values(arm, metric, d - step * e, branch, points)[0] for e in np.eye(2)],
        axis=-1,
    ) / (2 * step)  # fmt: skip
    outward = ((d[:, 1] <= -1.0 + 1e-9) & (rise[:, 1] < 0)) | (
        (d[:, 1] >= 1.2 - 1e-9) & (rise[:, 1] > 0)
    )
    rise[outward, 1] = 0.0
    scale = np.maximum(1.0, np.abs(final[done]))
    assert np.all(np.linalg.norm(rise[done], axis=-1) < 1e-5 * scale)


@pytest.mark.parametrize(("metric", "reduce"), [("isotropy", "max"), ("yoshikawa", "max"),
                                                ("condition", "min")])  # fmt: skip
def test_on_a_free_rrr_arm_every_reachable_point_ends_converged_where_it_is_stationary(
    metric, reduce
):
    """``converged`` means the climb ended stationary: on the free RRR arm (1, 0.8, 0.6) at 40
    random reachable points the default search ends converged at every one — including those
    whose gradient is exactly 0 at the end (a vanishing slope after quasi-Newton steps is a
    stationary point, restarted from ``H = I`` and then converged, not left open) — and there
    the central differences of the chart along q₃ vanish (relative 10⁻⁴)."""
    arm = Arm("RRR", (1.0, 0.8, 0.6))
    rng = np.random.default_rng(0)
    points = arm.forward_kinematics(rng.uniform(-PI, PI, (40, 3)))
    found = best_over_self_motion(arm, metric, points, reduce=reduce)
    assert found.converged.all()
    d = found.q[:, 2:]
    step, rise = 1e-5, np.full(40, np.inf)
    for sign in (1.0, -1.0):  # the branch whose chart gives the found value
        branch = np.full(40, sign)
        at, _ = chart_values(arm, metric, d, branch, points)
        slope = (chart_values(arm, metric, d + step, branch, points)[0]
                 - chart_values(arm, metric, d - step, branch, points)[0]) / (2 * step)  # fmt: skip
        mine = np.isclose(at, found.values, rtol=1e-12, atol=0)
        rise = np.where(mine, np.abs(slope) / np.maximum(1.0, np.abs(at)), rise)
    assert np.all(rise < 1e-4)


def test_a_point_that_takes_a_neighbours_start_reports_the_convergence_of_that_climb():
    """``converged`` after ``_spread`` is the one of each point's final climb: points 1 and 2
    of an RRR arm start at the worst of their self-motion (flagged not converged), take their
    neighbours' better configurations and climb from them with 100 steps (Yoshikawa, smooth
    there): they end stationary (central differences along q₃ below 10⁻⁴) and so report
    converged; the points that kept their own start keep their flag."""
    arm, points, _, d, branch, score, neighbours = _four_points_two_at_their_worst(4001)
    converged = np.array([True, False, False, False])
    _spread(arm, "yoshikawa", "max", points, neighbours, 100, score, d, branch, converged, _ascend)
    above = chart_values(arm, "yoshikawa", d + 1e-5, branch, points)[0]
    below = chart_values(arm, "yoshikawa", d - 1e-5, branch, points)[0]
    assert np.all(np.abs(above - below)[1:3] / 2e-5 < 1e-4)
    np.testing.assert_array_equal(converged, [True, True, True, False])


def test_a_point_searched_alone_ends_where_it_ends_among_forty_others():
    """The points of a search are independent: RRR (1, 0.8, 0.6), σ_min maximised with 8
    samples, 2 starts and 40 steps, at 40 random reachable points and four hard ones (the base,
    the rim, just inside it, 0.022 from the base): each of the hard ones searched alone has
    the value and configuration it has in the batch (to 10⁻¹²). The BFGS update's curvature
    test is each row's own sᵀy > 10⁻¹² |s| |y|; with a norm over all rows the point 0.022 from
    the base skips an update in the batch that it makes alone (2·10⁻⁵ apart)."""
    arm = Arm("RRR", (1.0, 0.8, 0.6))
    rng = np.random.default_rng(0)
    hard = np.array([[0.0, 0.0], [2.4, 0.0], [0.0, -2.4 * (1 - 1e-9)], [0.02, 0.01]])
    points = np.concatenate([arm.forward_kinematics(rng.uniform(-PI, PI, (40, 3))), hard])
    budget = SelfMotionBudget(8, 2, 40)
    batch = best_over_self_motion(arm, "sigma_min", points, budget)
    for k in range(40, 44):
        alone = best_over_self_motion(arm, "sigma_min", points[k : k + 1], budget)
        np.testing.assert_allclose(alone.values, batch.values[k : k + 1], rtol=1e-12, atol=0)
        np.testing.assert_allclose(alone.q, batch.q[k : k + 1], rtol=0, atol=1e-12)


@pytest.mark.parametrize(("metric", "power"), [("sigma_min", 1), ("yoshikawa", 2)])
def test_the_search_of_an_arm_scaled_by_a_power_of_two_is_the_scaled_search(metric, power):
    """Units: an arm and its points scaled by c scale the Jacobian by c and a metric of length
    dimension k by cᵏ (σ_min: k = 1, Yoshikawa's √det JJᵀ: k = 2) along the same self-motion,
    and every test of the search is scale-free (the BFGS curvature test sᵀy > 10⁻¹² |s| |y|,
    the first step 0.25 rad, the reaching band's margin), so the search of the scaled arm is
    the scaled search: the same configurations, values times cᵏ. With c = 2⁻²⁰ the scaling
    is exact in floating point (10⁻¹² here). RRR (1, 0.8, 0.6), 40 random points, 8 samples."""
    arm = Arm("RRR", (1.0, 0.8, 0.6))
    scale = 2.0**-20
    small = Arm("RRR", tuple(scale * np.asarray(arm.lengths)))
    rng = np.random.default_rng(0)
    points = arm.forward_kinematics(rng.uniform(-PI, PI, (40, 3)))
    budget = SelfMotionBudget(8, 2, 40)
    found = best_over_self_motion(arm, metric, points, budget)
    scaled = best_over_self_motion(small, metric, scale * points, budget)
    np.testing.assert_allclose(scaled.values / scale**power, found.values, rtol=1e-12, atol=0)
    np.testing.assert_allclose(scaled.q, found.q, rtol=0, atol=1e-12)


# ------------------------- the eighth run: the chart's pieces, the limits, the block size, engines


def test_turns_freely_is_whether_the_first_joint_or_in_absolute_angles_every_joint_is_a_full_turn():
    """relative: the whole arm turns with q₁ alone; absolute: a turn adds to every coordinate,
    so any restricting limit stops it."""
    limited = (-1.0, 1.0)
    for convention, limits, expected in [
        ("relative", ((-PI, PI), limited, (-PI, PI)), True),
        ("relative", (limited, (-PI, PI), (-PI, PI)), False),
        ("absolute", ((-PI, PI), (-PI, PI), (-PI, PI)), True),
        ("absolute", ((-PI, PI), (-PI, PI), limited), False),
    ]:
        arm = Arm("RRR", (1.0, 1.0, 1.0), limits=limits, angle_convention=convention)
        assert selfmotion.turns_freely(arm) is expected, (convention, limits)


def test_check_chain_takes_revolute_chains_of_three_joints_or_more_with_two_links_that_reach():
    for joints, lengths in [("RRR", (1.0, 0.0, 1.0)), ("RRRR", (1.0, 1.0, 0.0, 0.0))]:
        selfmotion.check_chain(Arm(joints, lengths))
    turn, slide = (-PI, PI), (0.0, 1.0)
    for joints, lengths, limits, key in [
        ("RR", (1.0, 1.0), None, "self-motion grid"),
        ("RRP", (1.0, 1.0, 0.0), (turn, turn, slide), "self-motion grid"),
        ("PRR", (0.0, 1.0, 1.0), (slide, turn, turn), "self-motion grid"),
        ("RRR", (0.0, 1.0, 1.0), None, "arm.lengths: .* a first link > 0 and another link > 0$"),
        ("RRR", (1.0, 0.0, 0.0), None, "arm.lengths: .* a first link > 0 and another link > 0$"),
    ]:
        with pytest.raises(ManipError, match=f"^{key}"):
            selfmotion.check_chain(Arm(joints, lengths, limits=limits))


@pytest.mark.parametrize("convention", ["relative", "absolute"])
def test_configurations_broadcast_a_chart_point_against_points_and_place_the_tip_on_them(
    convention,
):
    """``_configuration`` broadcasts ``d: (..., n − 2)`` against ``points: (..., 2)``: one
    chart point on many targets, and a 2-D batch, are the row-by-row results; and the forward
    kinematics of every reachable configuration is its target."""
    arm = Arm("RRRR", (1.0, 0.8, 0.6, 0.5), angle_convention=convention)
    rng = np.random.default_rng(8)
    points = rng.uniform(-1.5, 1.5, (3, 5, 2))
    d = rng.uniform(-PI, PI, (3, 5, 2))
    branch = np.where(rng.random((3, 5)) < 0.5, -1.0, 1.0)
    q, reachable = _configuration(arm, d, branch, points)
    flat_q, flat_reachable = _configuration(
        arm, d.reshape(15, 2), branch.ravel(), points.reshape(15, 2)
    )
    np.testing.assert_allclose(q.reshape(15, 4), flat_q, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(reachable.ravel(), flat_reachable)
    assert reachable.any()
    np.testing.assert_allclose(arm.forward_kinematics(q[reachable]), points[reachable], atol=1e-12)
    one_q, _ = _configuration(arm, d[0, 0], branch[0], points[0])
    rows = [_configuration(arm, d[0, 0][None], branch[0, k : k + 1], points[0, k : k + 1])[0][0]
            for k in range(5)]  # fmt: skip
    np.testing.assert_allclose(one_q, np.array(rows), rtol=0, atol=1e-14)  # from_relative's sums


@pytest.mark.parametrize("convention", ["relative", "absolute"])
@pytest.mark.parametrize("joint", [0, 1, 2, 3, 4])
def test_the_charts_limit_check_is_the_arms_to_its_slack(convention, joint):
    """chart_values' reachability (limits from q₁, q₂ and d without a configuration) is
    ``Arm.within_limits`` of the configuration: a coordinate half its slack
    (10⁻⁹ max(span, 1)) past a limit is inside, one and a half slacks past is outside, at
    either end and for spans below and above 1 rad."""
    lengths = (1.0, 0.8, 0.6, 0.5, 0.4)  # five joints: q₃ … q₅ distal
    d = np.array([[0.3, -0.4, 0.6]])
    branch, points = np.array([1.0]), np.array([[1.2, 0.7]])
    free = Arm("RRRRR", lengths, angle_convention=convention)
    q0, reachable = _configuration(free, d, branch, points)
    assert reachable[0] and np.all(np.abs(q0) < 2.6)
    value = q0[0, joint]
    for far in (value - 0.5, -PI, value + 0.5, PI):  # spans below and above 1 rad
        slack = 1e-9 * max(abs(far - value), 1.0)
        for past, inside in ((0.5, True), (1.5, False)):
            near = value + np.sign(far - value) * past * slack
            for limit in [(min(near, far), max(near, far))]:
                limits = [(-PI, PI)] * 5
                limits[joint] = limit
                arm = Arm("RRRRR", lengths, limits=tuple(limits), angle_convention=convention)
                _, by_chart = chart_values(arm, "isotropy", d, branch, points)
                assert arm.within_limits(q0)[0] is np.bool_(inside)
                assert bool(by_chart[0]) is inside, (far, past, limit)


def test_block_points_is_the_largest_block_whose_inverse_hessians_fit_between_64_and_the_target():
    """A block of b points keeps b (n − 2)² inverse-Hessian entries: b is the largest with
    b (n − 2)² ≤ TARGET_BLOCK · 64, clipped to [64, TARGET_BLOCK]."""
    target = selfmotion.TARGET_BLOCK
    for dof in range(3, 400):
        size, entries = selfmotion.block_points(dof), (dof - 2) ** 2
        assert type(size) is int and 64 <= size <= target  # a count of points
        assert size == 64 or size * entries <= target * 64
        assert size == target or (size + 1) * entries > target * 64 or size == 64
    assert selfmotion.block_points(3) == target and selfmotion.block_points(399) == 64


def test_ascent_weights_are_the_metrics_own_and_a_metric_without_them_is_refused(flat_metric):
    assert selfmotion.ascent_weights("isotropy") is metrics.METRICS["isotropy"].ascent_weights
    assert selfmotion.ascent_weights(flat_metric) is metrics.METRICS[flat_metric].ascent_weights
    metrics.METRICS.register("bare", metrics.Metric("bare", lambda m, d: m, None, "none"))
    try:
        with pytest.raises(
            ManipError, match=r"^metric: 'bare' has no ascent weights.* 2-DOF arms only$"
        ):
            selfmotion.ascent_weights("bare")
    finally:
        metrics.METRICS.unregister("bare")


def test_the_reference_engine_is_the_numpy_ascent_and_an_unsupported_one_names_the_key():
    from manip.compiled import selfmotion_plan

    arm = Arm("RRR", (1.0, 1.0, 1.0))
    assert selfmotion._ascender(arm, "isotropy", "reference") is selfmotion._ascend
    assert selfmotion._ascender(arm, "isotropy", "compiled") is selfmotion_plan.ascend
    absolute = Arm("RRR", (1.0, 1.0, 1.0), limits=((-PI, PI), (-1.0, 1.0), (-PI, PI)),
                   angle_convention="absolute")  # fmt: skip
    assert not selfmotion_plan.supports_self_motion(absolute, "isotropy")
    for engine, on in (("compiled", absolute), ("auto", arm)):
        with pytest.raises(ManipError, match=f"^grid.engine: '{engine}' has no compiled ascent"):
            selfmotion._ascender(on, "isotropy", engine)


def test_the_matrix_vector_product_is_the_matrix_product():
    rng = np.random.default_rng(25)
    for m in (1, 2, 5):
        matrices, vectors = rng.normal(size=(7, m, m)), rng.normal(size=(7, m))
        expected = np.einsum("rij,rj->ri", matrices, vectors)
        np.testing.assert_allclose(
            selfmotion._matrix_vector(matrices, vectors), expected, rtol=0, atol=1e-14
        )


def test_the_score_is_the_metric_or_its_negative_and_minus_infinity_where_unreachable():
    values, reachable = np.array([0.5, -2.0, 3.0]), np.array([True, False, True])
    np.testing.assert_array_equal(_score(values, reachable, "max"), [0.5, -np.inf, 3.0])
    np.testing.assert_array_equal(_score(values, reachable, "min"), [-0.5, -np.inf, -3.0])


# ------------------------- issue 25: the ascent's BFGS law, and the repair on any NumPy dispatch
@pytest.mark.parametrize(
    ("lengths", "metric", "reduce"),
    [
        ((1.0, 0.7, 0.9, 0.5), "isotropy", "max"),
        ((1.0, 1.2, 0.5, 0.4), "condition", "min"),
        ((0.8, 0.6, 0.6, 0.5, 0.4), "yoshikawa", "max"),
    ],
)
def test_every_bfgs_update_satisfies_the_secant_equation_down_to_the_smallest_steps(
    lengths, metric, reduce, monkeypatch
):
    """After a taken step with ``sᵀy > 0`` the inverse-Hessian estimate satisfies the secant
    equation ``H₊ y = s`` (Nocedal & Wright 2006, §6.1: eq. 6.17 is built to), with ``s`` the
    step of the distal joints and ``y = ∇f(d) − ∇f(d + s)`` (BFGS on −f), at every such step
    down to the converged length 10⁻⁷, not only at long ones. Read from outside: the iterate
    after j steps is ``_ascend`` run for j steps (it is deterministic), ``∇f`` is the chart's at
    it, and ``H`` is the matrix that the ascent multiplies with that gradient to get its next
    direction (recorded from ``_matrix_vector``). One row per run, six points; kills the floor
    written ``10⁻¹² / |s| · |y|``, which leaves H stale below steps of ~10⁻⁶ (residual 4 %)."""
    arm = Arm("R" * len(lengths), lengths)
    rng = np.random.default_rng(61)
    points = arm.forward_kinematics(rng.uniform(-PI, PI, (6, arm.dof)))
    calls = []
    product = selfmotion._matrix_vector

    def recorded(matrices, vectors):
        if vectors.shape[0]:  # not an update of no rows
            calls.append((matrices[0].copy(), vectors[0].copy()))
        return product(matrices, vectors)

    steps, checked, smallest = 30, 0, np.inf
    for point in points:
        target, branch = point[None], np.ones(1)
        samples = distal_samples(arm, 16)
        scores = _score(*chart_values(arm, metric, samples, np.ones(16), target), reduce)
        start = samples[np.argmax(scores)][None]  # the best sample: reachable
        start_score = scores[np.argmax(scores)][None]
        iterates = [start]
        for j in range(1, steps + 1):
            iterates.append(_ascend(arm, metric, reduce, start_score, start, branch, target, j)[1])
        gradients = [chart_gradient(arm, metric, d, branch, target, reduce)[2][0] for d in iterates]
        calls.clear()
        monkeypatch.setattr(selfmotion, "_matrix_vector", recorded)
        _ascend(arm, metric, reduce, start_score, start, branch, target, steps)
        monkeypatch.setattr(selfmotion, "_matrix_vector", product)
        # H_j: the matrix of the first call at iteration j, whose vector is ∇f(d_j).
        matrices, position = [], 0
        for j in range(steps):
            while position < len(calls) and not np.array_equal(calls[position][1], gradients[j]):
                position += 1
            if position == len(calls):
                break  # converged: no direction asked any more
            matrices.append(calls[position][0])
            position += 1
        for j in range(len(matrices) - 1):
            s = iterates[j + 1][0] - iterates[j][0]
            y = gradients[j] - gradients[j + 1]
            if not np.any(s) or s @ y <= 1e-6 * np.linalg.norm(s) * np.linalg.norm(y):
                continue  # refused (no step), or too little curvature to update
            np.testing.assert_allclose(
                matrices[j + 1] @ y, s, rtol=0, atol=1e-6 * np.linalg.norm(s)
            )
            checked += 1
            smallest = min(smallest, float(np.linalg.norm(s)))
    assert checked >= 30 and smallest < 1e-6


@pytest.mark.parametrize("lengths", [(1.0, 1.2, 0.5, 0.4), (1.0, 0.7, 0.9, 0.5)])
def test_with_a_start_for_every_candidate_the_repair_starts_from_exactly_the_32_nearest(lengths):
    """With as many starts as the repair has candidates (2 R = 64), every candidate is a start,
    so their scores are those of the 32 samples nearest in length to ℓ*, each on both branches
    (the restatement above), as a set. Where NumPy's selection does not rank them all, this is
    what tells the 32nd nearest from another (at 10 – 15 % of radii; see the next test)."""
    radii = np.concatenate([[0.0, 0.3, 1.7, sum(lengths) - 0.05], np.linspace(0.7, 1.05, 15)])
    arm, points, wanted, samples, best_score, _, _ = _repaired_from_no_start(
        lengths, radii, radii + 0.4, 200, 64
    )
    for k in range(radii.size):
        score = _repair_restated(arm, samples, points[k], wanted[k])[2]
        np.testing.assert_allclose(np.sort(best_score[:, k]), np.sort(score), rtol=0, atol=1e-12)


def _dispatched_cpu_features() -> list[str]:
    """The CPU targets NumPy dispatches to on this machine beyond its baseline (X86_V3, …)."""
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    return [name for name in __cpu_dispatch__ if __cpu_features__.get(name)]


@pytest.mark.skipif(not _dispatched_cpu_features(), reason="NumPy dispatches nothing here")
def test_the_repair_finds_the_32_nearest_under_numpy_s_portable_selection_too():
    """On an AVX2 machine NumPy's ``argpartition`` of at most 256 values is a full sort
    (x86-simd-sort), so a selection one place short of the 32 nearest still finds them;
    elsewhere (an ARM machine, an older x86) it is introselect, which orders only the kth. The
    test above, run again in a process with every dispatched target of NumPy disabled, after
    checking that the selection there is introselect."""
    env = {name: value for name, value in os.environ.items() if not name.startswith("PYTEST_")}
    env["NPY_DISABLE_CPU_FEATURES"] = " ".join(_dispatched_cpu_features())
    test = "test_with_a_start_for_every_candidate_the_repair_starts_from_exactly_the_32_nearest"
    lengths = [(1.0, 1.2, 0.5, 0.4), (1.0, 0.7, 0.9, 0.5)]
    code = (
        "import sys; import numpy as np\n"
        "x = np.abs(np.linspace(0.0, 1.0, 64) - 0.5); p = np.argpartition(x, 30)\n"
        "assert x[p[31]] != np.sort(x)[31], 'argpartition sorts fully here'\n"
        f"sys.path[:0] = [{str(Path(__file__).parent)!r}, {str(Path(__file__).parents[1])!r}]\n"
        f"import {Path(__file__).stem} as tests\n"
        f"for lengths in {lengths!r}:\n"
        f"    tests.{test}(lengths)\n"
        "print('ok')"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300
    )
    assert done.stdout.strip() == "ok", done.stderr[-3000:]
