"""Tests of manip.workspace (task and joint grids, extrema, binning) and manip.ellipses."""

import numpy as np
import pytest
from reference_maps import exhaustive_self_motion_task_grid
from svd_reference import svd_metric

from manip.arm import Arm, rp_arm, rr_arm, rrr_arm, wrap_angle
from manip.ellipses import ellipse_orientation, manipulability_ellipses
from manip.errors import ManipError
from manip.metrics import metric_function, yoshikawa_manipulability
from manip.selfmotion import SelfMotionBudget
from manip.workspace import (
    bin_to_task_grid,
    joint_space_grid,
    metric_extrema,
    self_motion_task_grid,
    square_axes,
    task_space_grid,
)

PI = np.pi


def notes_rr_jacobian(q1, q2, a1=3.0, a2=2.0):
    """J of the RR arm written out as in the notes, ``(..., 2, 2)``."""
    s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q1 + q2), np.cos(q1 + q2)
    return np.stack(
        [
            np.stack([-a1 * s1 - a2 * s12, -a2 * s12], -1),
            np.stack([a1 * c1 + a2 * c12, a2 * c12], -1),
        ],
        -2,
    )


def notes_rr_abs_jacobian(q1, q2, a1=3.0, a2=2.0):
    s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q1 + q2), np.cos(q1 + q2)
    return np.stack([np.stack([-a1 * s1, -a2 * s12], -1), np.stack([a1 * c1, a2 * c12], -1)], -2)


def rr_metric_of_radius(radius, metric, absolute=False):
    """Metric of the (3, 2) RR arm at distance ``radius`` from the base, from the law of cosines
    and numpy's SVD (the metrics of RR do not depend on q1 or on the elbow branch)."""
    q2 = np.arccos(np.clip((radius**2 - 13.0) / 12.0, -1.0, 1.0))
    jacobian = (notes_rr_abs_jacobian if absolute else notes_rr_jacobian)(0.0 * q2, q2)
    sigma = np.linalg.svd(jacobian, compute_uv=False)
    return sigma[..., 0] * sigma[..., 1] if metric == "yoshikawa" else sigma[..., 1] / sigma[..., 0]


def resolution_bracket(metric, resolution, absolute=False):
    """Bounds on the grid maximum of a radial metric of the RR arm.

    Every circle about the base passes within ``h / sqrt(2)`` of a node of a grid with spacing
    ``h``, so that node's radius is within ``h / sqrt(2)`` of the best radius ``r*``: the grid
    maximum lies between ``min f`` over ``|r - r*| <= h / sqrt(2)`` and ``f(r*)``.
    """
    radii = np.linspace(1.0, 5.0, 400_001)
    values = rr_metric_of_radius(radii, metric, absolute)
    best = radii[np.argmax(values)]
    spacing = 10.0 / (resolution - 1)
    window = np.linspace(best - spacing / np.sqrt(2), best + spacing / np.sqrt(2), 2001)
    return float(rr_metric_of_radius(window, metric, absolute).min()), float(values.max()), best


# ---------------------------------------------------------------------- task-space grid
@pytest.mark.parametrize("metric", ["isotropy", "yoshikawa", "condition", "sigma_min"])
@pytest.mark.parametrize("convention", ["relative", "absolute"])
@pytest.mark.parametrize("elbow", ["up", "down"])
@pytest.mark.parametrize(
    "lengths, limits",
    [((3.0, 2.0), None), ((1.0, 1.0), None), ((0.4, 2.5), ((-1.0, 2.0), (-2.5, 0.5)))],
)
def test_rr_grid_from_the_elbow_alone_equals_ik_jacobian_and_svd(
    metric, convention, elbow, lengths, limits
):
    """The RR grid's metric comes from q2 alone (rotation invariance): it must equal the
    SVD of the Jacobian at the grid's own IK solutions, and its q and mask must equal the
    general IK's, for either convention, branch and limits."""
    arm = Arm("RR", lengths, limits=limits, angle_convention=convention)
    grid = task_space_grid(arm, metric, 61, elbow=elbow)
    q, reachable = arm.inverse_kinematics(grid.points, elbow=elbow)
    np.testing.assert_array_equal(grid.reachable, reachable)
    assert grid.reachable.any() and not grid.reachable.all()
    np.testing.assert_allclose(grid.q[reachable], q[reachable], rtol=0, atol=1e-14)
    expected = svd_metric(arm.jacobian(grid.q[reachable]), metric)
    got = grid.values[reachable]
    regular = np.isfinite(expected) & (expected > 1e-6) & (expected < 1e6)
    np.testing.assert_allclose(got[regular], expected[regular], rtol=1e-11)
    # Where the SVD says singular, the closed form is exactly singular (0 or inf).
    singular = svd_metric(arm.jacobian(grid.q[reachable]), "isotropy") < 1e-12
    assert np.all(got[singular] == (np.inf if metric == "condition" else 0.0))


def test_task_grid_shapes_mask_and_nan_outside_the_rr_annulus():
    arm = rr_arm()
    grid = task_space_grid(arm, "isotropy", 41)
    assert grid.points.shape == (41, 41, 2) and grid.q.shape == (41, 41, 2)
    assert grid.values.shape == (41, 41) and grid.metric == "isotropy"
    np.testing.assert_allclose(grid.x_axis, np.linspace(-5, 5, 41))
    # Row 0 at the bottom: y increases with the row index, x with the column.
    assert grid.points[0, 0, 1] < grid.points[-1, 0, 1]
    assert grid.points[0, 0, 0] < grid.points[0, -1, 0]
    radius = np.linalg.norm(grid.points, axis=-1)
    inside = (radius > 1 + 1e-9) & (radius < 5 - 1e-9)
    outside = (radius < 1 - 1e-9) | (radius > 5 + 1e-9)
    assert grid.reachable[inside].all() and not grid.reachable[outside].any()
    assert np.isnan(grid.values[~grid.reachable]).all()
    assert np.isnan(grid.q[~grid.reachable]).all()
    assert np.isfinite(grid.values[grid.reachable]).all()
    reachable_q = grid.q[grid.reachable]
    np.testing.assert_allclose(
        arm.forward_kinematics(reachable_q), grid.points[grid.reachable], atol=1e-9
    )
    sigma = np.linalg.svd(arm.jacobian(reachable_q), compute_uv=False)
    np.testing.assert_allclose(grid.values[grid.reachable], sigma[:, 1] / sigma[:, 0], atol=1e-10)


def test_rr_grid_yoshikawa_maximum_is_6_within_resolution_bound():
    resolution = 201
    grid = task_space_grid(rr_arm(), "yoshikawa", resolution)
    lower, upper, best_radius = resolution_bracket("yoshikawa", resolution)
    assert upper == pytest.approx(6.0, abs=1e-9)  # the radius scan steps 1e-5
    assert 6.0 - lower < 2e-3  # the bound itself: h = 0.05, a quadratic loss near the peak
    low, high = metric_extrema(grid.values, grid.points, grid.q)
    assert lower - 1e-12 <= high.value <= 6.0 + 1e-12
    assert high.value == pytest.approx(6.0, abs=2e-3)
    assert np.linalg.norm(high.x) == pytest.approx(best_radius, abs=0.05)  # sqrt(13)
    assert low.value == pytest.approx(0.0, abs=1e-6)  # points on the boundaries are singular


@pytest.mark.parametrize(
    ("absolute", "reference"), [(False, 0.9201), (True, 0.6667)], ids=["relative", "absolute"]
)
def test_rr_grid_isotropy_maximum_matches_notes_within_resolution_bound(absolute, reference):
    resolution = 201
    arm = rr_arm(angle_convention="absolute" if absolute else "relative")
    grid = task_space_grid(arm, "isotropy", resolution)
    lower, upper, best_radius = resolution_bracket("isotropy", resolution, absolute)
    assert upper == pytest.approx(reference, abs=5e-5)
    _, high = metric_extrema(grid.values, grid.points, grid.q)
    assert lower - 1e-12 <= high.value <= upper + 1e-9
    assert high.value == pytest.approx(reference, abs=1e-4)
    assert np.linalg.norm(high.x) == pytest.approx(best_radius, abs=0.05)
    np.testing.assert_allclose(arm.forward_kinematics(high.q), high.x, atol=1e-9)


def test_rr_isotropy_maximum_is_near_135_degrees_and_two_thirds_absolute():
    # The same numbers from the grid's joint coordinates: q2 of the best cell.
    relative = task_space_grid(rr_arm(), "isotropy", 201)
    _, high = metric_extrema(relative.values, relative.points, relative.q)
    assert 130 < abs(np.degrees(high.q[1])) < 140
    absolute_arm = rr_arm(angle_convention="absolute")
    absolute = task_space_grid(absolute_arm, "isotropy", 201)
    _, high = metric_extrema(absolute.values, absolute.points, absolute.q)
    q2 = wrap_angle(absolute_arm.to_relative(high.q)[1])  # θ2 − θ1 may be a turn off
    assert abs(np.degrees(q2)) == pytest.approx(90.0, abs=2.0)


def test_rp_grid_isotropy_in_half_to_one_and_yoshikawa_in_half_to_three_halves():
    # 61 points on [-1.5, 1.5]: spacing 0.05, so the radii 0.5, 1 and 1.5 are grid nodes.
    arm = rp_arm()
    isotropy = task_space_grid(arm, "isotropy", 61)
    yoshikawa = task_space_grid(arm, "yoshikawa", 61)
    iso = isotropy.values[isotropy.reachable]
    yosh = yoshikawa.values[yoshikawa.reachable]
    assert iso.min() == pytest.approx(0.5, abs=1e-9) and iso.max() == pytest.approx(1.0, abs=1e-12)
    assert yosh.min() == pytest.approx(0.5, abs=1e-9) and yosh.max() == pytest.approx(1.5, abs=1e-9)
    radius = np.linalg.norm(yoshikawa.points[yoshikawa.reachable], axis=-1)
    np.testing.assert_allclose(yosh, radius, atol=1e-12)  # Yoshikawa = d = r
    np.testing.assert_allclose(iso, np.minimum(radius, 1) / np.maximum(radius, 1), atol=1e-12)
    low, high = metric_extrema(isotropy.values, isotropy.points, isotropy.q)
    assert np.linalg.norm(low.x) == pytest.approx(0.5, abs=1e-9)
    assert np.linalg.norm(high.x) == pytest.approx(1.0, abs=1e-9)


def test_square_axes_and_grid_resolution_validation():
    x_axis, y_axis = square_axes(rr_arm(), 5)
    np.testing.assert_allclose(x_axis, [-5, -2.5, 0, 2.5, 5])
    np.testing.assert_allclose(y_axis, x_axis)
    with pytest.raises(ManipError):
        task_space_grid(rr_arm(), "isotropy", 1)
    with pytest.raises(ManipError):
        joint_space_grid(rrr_arm(), "isotropy", 1)
    with pytest.raises(ManipError):
        task_space_grid(rr_arm(), "not_a_metric", 11)


# ---------------------------------------------------------------------- extrema
@pytest.mark.parametrize("metric", ["isotropy", "yoshikawa", "sigma_min"])
def test_metric_extrema_joint_and_task_coordinates_agree_on_rr_grid(metric):
    arm = rr_arm()
    grid = task_space_grid(arm, metric, 61)
    metric_of = metric_function(metric)
    for extremum in metric_extrema(grid.values, grid.points, grid.q):
        np.testing.assert_allclose(arm.forward_kinematics(extremum.q), extremum.x, atol=1e-9)
        assert float(metric_of(arm.jacobian(extremum.q))) == pytest.approx(extremum.value)
    low, high = metric_extrema(grid.values, grid.points, grid.q)
    assert low.value == np.nanmin(grid.values) and high.value == np.nanmax(grid.values)


def test_metric_extrema_on_rrr_joint_grid_are_consistent():
    arm = rrr_arm()
    grid = joint_space_grid(arm, "yoshikawa", 10)
    low, high = metric_extrema(grid.values, grid.points, grid.q)
    for extremum in (low, high):
        np.testing.assert_allclose(arm.forward_kinematics(extremum.q), extremum.x, atol=1e-12)
        sigma = np.linalg.svd(arm.jacobian(extremum.q), compute_uv=False)
        assert sigma[0] * sigma[1] == pytest.approx(extremum.value, abs=1e-12)
    assert low.value == pytest.approx(0.0, abs=1e-12)  # q = (-pi, -pi, -pi) is stretched


def test_metric_extrema_ignores_nan_and_counts_inf_as_largest():
    values = np.array([[np.nan, 2.0], [np.inf, -1.0]])
    points = np.arange(8.0).reshape(2, 2, 2)
    q = np.arange(12.0).reshape(2, 2, 3)
    low, high = metric_extrema(values, points, q)
    assert low.value == -1.0 and high.value == np.inf
    np.testing.assert_array_equal(low.x, [6.0, 7.0])
    np.testing.assert_array_equal(low.q, [9.0, 10.0, 11.0])
    np.testing.assert_array_equal(high.x, [4.0, 5.0])
    np.testing.assert_array_equal(high.q, [6.0, 7.0, 8.0])
    with pytest.raises(ManipError):
        metric_extrema(np.full((2, 2), np.nan), points, q)


def test_condition_number_extremum_on_task_grid_is_inf_at_boundary():
    grid = task_space_grid(rr_arm(), "condition", 41)  # nodes on radius 5 (e.g. (5, 0))
    low, high = metric_extrema(grid.values, grid.points, grid.q)
    assert high.value == np.inf and low.value >= 1.0
    radius = np.linalg.norm(high.x)
    assert min(abs(radius - 1.0), abs(radius - 5.0)) < 1e-9  # on the inner or outer boundary


# ---------------------------------------------------------------------- joint-space grid
def test_joint_space_grid_for_rrr_covers_limits_without_duplicate_endpoint():
    arm = rrr_arm()
    resolution = 8
    grid = joint_space_grid(arm, "isotropy", resolution)
    assert grid.q.shape == (resolution**3, 3) and grid.points.shape == (resolution**3, 2)
    assert grid.values.shape == (resolution**3,) and grid.metric == "isotropy"
    expected_axis = -PI + 2 * PI * np.arange(resolution) / resolution
    for j in range(3):
        np.testing.assert_allclose(np.unique(grid.q[:, j]), expected_axis, atol=1e-12)
    assert len(np.unique(grid.q, axis=0)) == resolution**3
    phi = np.cumsum(grid.q, axis=-1)
    np.testing.assert_allclose(
        grid.points, np.stack([np.cos(phi).sum(-1), np.sin(phi).sum(-1)], -1), atol=1e-12
    )
    sigma = np.linalg.svd(arm.jacobian(grid.q), compute_uv=False)
    np.testing.assert_allclose(grid.values, sigma[:, 1] / sigma[:, 0], atol=1e-10)


def test_joint_space_grid_includes_prismatic_endpoints_and_rr_yoshikawa_peak():
    grid = joint_space_grid(rp_arm(), "yoshikawa", 5)
    np.testing.assert_allclose(np.unique(grid.q[:, 1]), [0.5, 0.75, 1.0, 1.25, 1.5])
    np.testing.assert_allclose(grid.values, grid.q[:, 1], atol=1e-12)
    rr = joint_space_grid(rr_arm(), "yoshikawa", 16)  # q2 = -pi/2 is a node
    assert rr.values.max() == pytest.approx(6.0, abs=1e-12)


# ---------------------------------------------------------------------- binning
def test_bin_to_task_grid_reduces_to_nearest_node_by_hand():
    x_axis, y_axis = np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0])
    points = np.array([[0.1, 0.1], [0.2, -0.2], [1.9, 1.2], [5.0, 5.0], [-0.7, 0.0], [1.0, 0.6]])
    values = np.array([1.0, 3.0, 5.0, 100.0, 200.0, 7.0])
    best = bin_to_task_grid(points, values, x_axis, y_axis, reduce="max")
    worst = bin_to_task_grid(points, values, x_axis, y_axis, reduce="min")
    nan = np.nan
    np.testing.assert_array_equal(best, [[3.0, nan, nan], [nan, 7.0, 5.0]])
    np.testing.assert_array_equal(worst, [[1.0, nan, nan], [nan, 7.0, 5.0]])


def test_bin_to_task_grid_matches_brute_force_on_rrr_joint_grid():
    arm = rrr_arm()
    grid = joint_space_grid(arm, "yoshikawa", 9)
    x_axis = y_axis = np.linspace(-3, 3, 13)
    binned = bin_to_task_grid(grid.points, grid.values, x_axis, y_axis, reduce="max")
    assert binned.shape == (13, 13)
    expected = np.full((13, 13), np.nan)
    for point, value in zip(grid.points, grid.values, strict=True):
        column = np.argmin(np.abs(x_axis - point[0]))
        row = np.argmin(np.abs(y_axis - point[1]))
        expected[row, column] = np.fmax(expected[row, column], value)
    np.testing.assert_allclose(binned, expected, atol=1e-12)
    # Each landed cell holds a value that some configuration reaching it attains.
    assert np.nanmax(binned) == pytest.approx(grid.values.max())


# ---------------------------------------------------------------------- ellipses
def ellipse_configurations():
    rng = np.random.default_rng(5)
    q = rng.uniform(-PI, PI, (40, 2))
    return q[np.abs(np.sin(q[:, 1])) > 0.2]  # away from singular (degenerate) ellipses


@pytest.mark.parametrize("arm_factory", [rr_arm, rrr_arm], ids=["RR", "RRR"])
def test_ellipse_semi_axes_are_singular_values_along_left_singular_vectors(arm_factory):
    arm = arm_factory()
    q = np.random.default_rng(6).uniform(-PI, PI, (30, arm.dof))
    scale = 0.25
    ellipses = manipulability_ellipses(arm, q, scale=scale)
    jacobian = arm.jacobian(q)
    u, sigma, _ = np.linalg.svd(jacobian)
    keep = sigma[:, 1] / sigma[:, 0] < 0.99  # orientation is undefined for a circle
    np.testing.assert_allclose(ellipses.semi_axes, sigma, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(
        np.linalg.norm(ellipses.axes, axis=-1), scale * sigma, rtol=1e-10, atol=1e-12
    )
    dot = np.einsum("ni,ni->n", ellipses.axes[:, 0], ellipses.axes[:, 1])
    np.testing.assert_allclose(dot, 0.0, atol=1e-12)
    for k in range(2):
        direction = ellipses.axes[:, k] / np.linalg.norm(ellipses.axes[:, k], axis=-1)[:, None]
        alignment = np.abs(np.einsum("ni,ni->n", direction, u[:, :, k]))
        np.testing.assert_allclose(alignment[keep], 1.0, atol=1e-9)
    np.testing.assert_allclose(ellipses.centers, arm.forward_kinematics(q), atol=1e-14)
    np.testing.assert_array_equal(ellipses.q, q)
    assert ellipses.scale == scale


def test_ellipse_orientation_is_angle_of_first_left_singular_vector_mod_pi():
    arm = rr_arm()
    q = ellipse_configurations()
    u, _, _ = np.linalg.svd(arm.jacobian(q))
    expected = np.arctan2(u[:, 1, 0], u[:, 0, 0])
    difference = np.mod(ellipse_orientation(arm.jacobian(q)) - expected + PI / 2, PI) - PI / 2
    np.testing.assert_allclose(difference, 0.0, atol=1e-9)


def test_ellipse_outlines_satisfy_ellipse_equation_and_are_closed():
    arm = rr_arm()
    q = ellipse_configurations()
    scale = 0.1
    ellipses = manipulability_ellipses(arm, q, scale=scale, num_points=50)
    assert ellipses.outlines.shape == (len(q), 50, 2)
    np.testing.assert_allclose(ellipses.outlines[:, 0], ellipses.outlines[:, -1], atol=1e-12)
    u, sigma, _ = np.linalg.svd(arm.jacobian(q))
    offsets = ellipses.outlines - ellipses.centers[:, None, :]
    coordinates = np.einsum("nij,nki->nkj", u, offsets)  # components along u1, u2
    radius = np.sum((coordinates / (scale * sigma[:, None, :])) ** 2, axis=-1)
    np.testing.assert_allclose(radius, 1.0, atol=1e-9)


@pytest.mark.parametrize("arm_factory", [rr_arm, rrr_arm], ids=["RR", "RRR"])
def test_ellipse_is_image_of_unit_joint_speeds(arm_factory):
    # {J qdot : |qdot| <= 1}: with A = [axes0 axes1] / scale, |A^-1 J u| <= 1 for unit u,
    # with equality everywhere for a square J and at the first right singular vector for n > 2.
    arm = arm_factory()
    q = np.random.default_rng(7).uniform(-PI, PI, (20, arm.dof))
    q = q[np.abs(np.sin(q[:, -1])) > 0.2]
    scale = 0.2
    ellipses = manipulability_ellipses(arm, q, scale=scale)
    frame = np.swapaxes(ellipses.axes, -1, -2) / scale  # columns: the semi-axis vectors
    rng = np.random.default_rng(8)
    unit = rng.normal(size=(len(q), 200, arm.dof))
    unit /= np.linalg.norm(unit, axis=-1, keepdims=True)
    velocities = np.einsum("nij,nkj->nki", arm.jacobian(q), unit)
    norms = np.linalg.norm(np.linalg.solve(frame[:, None], velocities[..., None])[..., 0], axis=-1)
    if arm.dof == 2:
        np.testing.assert_allclose(norms, 1.0, atol=1e-9)
    else:
        assert norms.max() <= 1.0 + 1e-9
        _, _, vt = np.linalg.svd(arm.jacobian(q))
        best = np.einsum("nij,nj->ni", arm.jacobian(q), vt[:, 0])
        best_norm = np.linalg.norm(np.linalg.solve(frame, best[..., None])[..., 0], axis=-1)
        np.testing.assert_allclose(best_norm, 1.0, atol=1e-9)


def test_ellipse_scale_multiplies_axes_and_outline_offsets_only():
    arm = rr_arm()
    q = ellipse_configurations()[:5]
    unit = manipulability_ellipses(arm, q, scale=1.0)
    small = manipulability_ellipses(arm, q, scale=0.1)
    default = manipulability_ellipses(arm, q)
    assert default.scale == pytest.approx(1.0 / 15.0)
    np.testing.assert_allclose(small.semi_axes, unit.semi_axes)
    np.testing.assert_allclose(small.axes, 0.1 * unit.axes, atol=1e-14)
    np.testing.assert_allclose(
        small.outlines - small.centers[:, None],
        0.1 * (unit.outlines - unit.centers[:, None]),
        atol=1e-13,
    )
    np.testing.assert_allclose(default.axes, unit.axes / 15.0, atol=1e-14)


def test_ellipse_at_singular_configuration_degenerates_to_a_finite_segment():
    arm = rr_arm()
    ellipses = manipulability_ellipses(arm, np.array([[0.3, 0.0], [0.3, PI]]), scale=1.0)
    np.testing.assert_array_equal(ellipses.semi_axes[:, 1], 0.0)
    np.testing.assert_array_equal(ellipses.axes[:, 1], 0.0)
    assert np.isfinite(ellipses.outlines).all()


def test_self_motion_grid_is_exact_ik_and_bounds_every_configuration_reaching_a_node():
    arm = rrr_arm()
    grid = self_motion_task_grid(arm, "yoshikawa", 21, SelfMotionBudget(36, 2, 50))
    reached = grid.reachable
    np.testing.assert_allclose(
        arm.forward_kinematics(grid.q[reached]), grid.points[reached], atol=1e-12
    )
    # Any configuration that reaches a node does no better than the map's best there (up to
    # the search's convergence): take the numeric IK from random seeds at a few nodes.
    rng = np.random.default_rng(5)
    nodes = np.argwhere(reached)[rng.choice(reached.sum(), 20, replace=False)]
    checked = 0
    for row, column in nodes:
        target = grid.points[row, column]
        seeds = rng.uniform(-np.pi, np.pi, size=(64, 3))
        q, ok = arm.inverse_kinematics_numeric(np.broadcast_to(target, (64, 2)), seeds)
        if ok.any():  # on the reach circle damped Newton may not converge
            values = yoshikawa_manipulability(arm.jacobian(q[ok]))
            assert values.max() <= grid.values[row, column] + 1e-9
            checked += 1
    assert checked >= 15
    # The unreachable part of the square is NaN, the disc of radius 3 is covered.
    radius = np.hypot(grid.points[..., 0], grid.points[..., 1])
    assert np.all(reached[radius < 3 - 1e-9]) and np.all(np.isnan(grid.values[~reached]))


@pytest.mark.parametrize("metric", ["isotropy", "condition"])
@pytest.mark.parametrize("arm_of", [rr_arm, rp_arm, rrr_arm])
def test_task_grid_extrema_equal_metric_extrema(metric, arm_of):
    from manip.workspace import task_grid_extrema

    arm = arm_of()
    if arm.dof == 2:
        grid = task_space_grid(arm, metric, 41)
    else:
        grid = self_motion_task_grid(arm, metric, 21, SelfMotionBudget(6, 2, 10))
    for fast, reference in zip(
        task_grid_extrema(grid), metric_extrema(grid.values, grid.points, grid.q), strict=True
    ):
        assert fast.value == reference.value
        np.testing.assert_array_equal(fast.x, reference.x)
        np.testing.assert_array_equal(fast.q, reference.q)


# ---------------------------------------------------------------------------------- n-link maps
#: How far below the exhaustive map's value the search's may be at a node: 1e-5 of
#: max(1, |value|). Measured (resolution 25, the default budget): at most 1e-6 (σ_min of RRR,
#: whose maximum sits on the kink of λ_min at an isotropic configuration), 1e-15 elsewhere.
TOLERANCE = 1e-5


def goodness(values, metric):
    """What the map maximises, on a scale where the tolerance means something: the value, or
    for the condition number (``reduce="max"`` as before: the largest over the self-motion)
    the isotropy index ``1 / κ``, negated."""
    return -1.0 / values if metric == "condition" else values


@pytest.mark.parametrize("metric", ["isotropy", "yoshikawa", "condition", "sigma_min"])
@pytest.mark.parametrize(
    "arm, per_joint",
    [
        (rrr_arm(), 48),
        (rrr_arm(angle_convention="absolute"), 48),
        (Arm("RRRR", (1.0, 1.0, 1.0, 1.0)), 32),
        (Arm("RRRR", (1.0, 0.5, 1.5, 0.7)), 32),
    ],
    ids=["RRR", "RRR-absolute", "RRRR", "RRRR-unequal"],
)
def test_the_search_is_at_least_as_good_as_the_exhaustive_grid_at_every_node(
    arm, per_joint, metric
):
    """The default search against the full grid of distal samples (48 per joint for RRR,
    32² = 1024 for RRRR, both branches): every node the grid reaches is reached, with a value
    at least the grid's less TOLERANCE; the configurations reach their nodes and have the
    values stated."""
    exhaustive = exhaustive_self_motion_task_grid(arm, metric, 25, per_joint)
    grid = self_motion_task_grid(arm, metric, 25)
    assert np.all(grid.reachable[exhaustive.reachable])
    reached = exhaustive.reachable
    new, old = goodness(grid.values[reached], metric), goodness(exhaustive.values[reached], metric)
    scale = np.maximum(1.0, np.abs(old))
    assert np.all(new >= old - TOLERANCE * scale), np.max((old - new) / scale)
    # Better somewhere: the grid's samples miss the best configurations between them.
    assert np.mean(new - old) > 1e-4
    assert grid.reachable[grid.y_axis.size // 2, grid.x_axis.size // 2] == (
        arm.radial_range[0] == 0.0
    )  # the base itself, where it is reachable
    q = grid.q[grid.reachable]
    np.testing.assert_allclose(arm.forward_kinematics(q), grid.points[grid.reachable], atol=1e-9)
    np.testing.assert_array_equal(
        grid.values[grid.reachable], metric_function(metric)(arm.jacobian(q))
    )
    assert np.isnan(grid.values[~grid.reachable]).all() and np.isnan(grid.q[~grid.reachable]).all()
    # Never worse than its own samples.
    search = grid.search
    assert np.all(
        goodness(grid.values, metric)[reached] >= goodness(search.sampled, metric)[reached] - 1e-12
    )


@pytest.mark.parametrize(
    "limits",
    [((-1.0, 2.0), (-PI, PI), (-PI, PI)), ((-PI, PI), (-PI, PI), (-1.5, 1.0))],
    ids=["q1", "q3"],
)
def test_the_search_with_joint_limits_is_as_good_as_the_exhaustive_grid(limits):
    """A limit on q₁ breaks the rotational symmetry (a search at every node), one on q₃
    bounds the distal samples; the configurations keep the limits."""
    arm = Arm("RRR", (1.0, 0.8, 0.6), limits=limits)
    for metric in ["isotropy", "yoshikawa"]:
        exhaustive = exhaustive_self_motion_task_grid(arm, metric, 25, 48)
        grid = self_motion_task_grid(arm, metric, 25)
        reached = exhaustive.reachable
        assert np.all(grid.reachable[reached])
        assert np.all(grid.values[reached] >= exhaustive.values[reached] - TOLERANCE)
        assert arm.within_limits(grid.q[grid.reachable]).all()
        np.testing.assert_allclose(
            arm.forward_kinematics(grid.q[grid.reachable]), grid.points[grid.reachable], atol=1e-9
        )


def test_the_map_of_an_arm_turned_as_a_whole_depends_on_the_radius_only():
    """Without a limit on q₁ the search runs once per radius: nodes at one radius share the
    value, and each has its own configuration, turned to its bearing."""
    arm = Arm("RRRRR", (1.0, 0.9, 0.8, 0.7, 0.6))
    grid = self_motion_task_grid(arm, "isotropy", 21, SelfMotionBudget(64, 2, 20))
    values = grid.values
    np.testing.assert_allclose(values, values[::-1, :], atol=1e-12)  # mirror in x
    np.testing.assert_allclose(values, values.T, atol=1e-12)  # the diagonal
    np.testing.assert_allclose(
        arm.forward_kinematics(grid.q[grid.reachable]), grid.points[grid.reachable], atol=1e-9
    )


def test_a_24_link_arm_maps_without_an_exponential_grid():
    """The full grid of distal samples would be 48²² of them (a broadcast error before); the
    search is the budget's, and the arm is isotropic up to a third of its reach."""
    arm = Arm("R" * 24, (1.0,) * 24)
    grid = self_motion_task_grid(arm, "isotropy", 9, SelfMotionBudget(256, 2, 40))
    radius = np.hypot(grid.points[..., 0], grid.points[..., 1])
    np.testing.assert_array_equal(grid.reachable, radius <= 24 + 1e-9)  # 49 nodes, rim included
    q = grid.q[grid.reachable]
    np.testing.assert_allclose(arm.forward_kinematics(q), grid.points[grid.reachable], atol=1e-9)
    assert np.nanmax(grid.values) == pytest.approx(1.0, abs=1e-9)
    assert np.all(grid.values[radius < 9] == pytest.approx(1.0, abs=1e-9))  # isotropic there


# ---------------------------------------------------------------------- global indices
def annulus_by_geometry(grid, inner, outer):
    """The nodes of ``grid`` inside the annulus ``inner <= |x| <= outer``, from the geometry
    alone (the tolerance of the IK's reachability test, 1e-9 relative)."""
    radius = np.hypot(grid.points[..., 0], grid.points[..., 1])
    return (radius >= inner * (1 - 1e-9)) & (radius <= outer * (1 + 1e-9))


def band_bound(spacing, boundary_length):
    """The largest error of a node-count area: the band within h/sqrt(2) of the boundary."""
    return np.sqrt(2.0) * spacing * boundary_length


@pytest.mark.parametrize(("arm_of", "inner", "outer"), [(rr_arm, 1.0, 5.0), (rp_arm, 0.5, 1.5)])
def test_area_is_the_node_count_of_the_annulus_and_within_the_band_of_its_closed_form(
    arm_of, inner, outer
):
    """RR (3, 2): the annulus pi (5² − 1²); RP: pi (1.5² − 0.5²), both within the band bound
    sqrt(2) h L of their closed forms; on the grid itself, exactly the geometric count."""
    from manip.workspace import global_indices

    arm = arm_of()
    for resolution in (101, 401):
        grid = task_space_grid(arm, "yoshikawa", resolution, with_isotropy=True)
        spacing = grid.x_axis[1] - grid.x_axis[0]
        indices = global_indices(grid.isotropy, spacing * spacing, 0.5)
        count = np.count_nonzero(annulus_by_geometry(grid, inner, outer))
        assert indices.area == pytest.approx(count * spacing * spacing, rel=1e-12)
        exact = np.pi * (outer**2 - inner**2)
        length = 2 * np.pi * (outer + inner)
        assert abs(indices.area - exact) <= band_bound(spacing, length)
    # In practice the cut cells cancel: far inside the bound at 401 points.
    assert abs(indices.area - exact) < 0.02 * band_bound(spacing, length)


def rr_gci_of_the_radius(a1, a2, samples=200_001):
    """The RR arm's global conditioning index over the task plane by an independent route:
    the isotropy index from numpy's SVD of the notes' Jacobian at the elbow angle of each
    radius (law of cosines), integrated over the annulus with the area element 2 pi r dr."""
    radius = np.linspace(abs(a1 - a2), a1 + a2, samples)
    cos_q2 = np.clip((radius**2 - a1**2 - a2**2) / (2 * a1 * a2), -1.0, 1.0)
    jacobian = notes_rr_jacobian(0.0 * radius, np.arccos(cos_q2), a1, a2)
    sigma = np.linalg.svd(jacobian, compute_uv=False)
    isotropy = sigma[:, 1] / sigma[:, 0]
    weight = 2 * np.pi * radius
    return np.trapezoid(isotropy * weight, radius) / np.trapezoid(weight, radius)


@pytest.mark.parametrize("lengths", [(3.0, 2.0), (1.0, 2**-0.5), (1.0, 1.3)])
@pytest.mark.parametrize("metric", ["isotropy", "yoshikawa"])
def test_rr_gci_matches_the_radial_integral_and_the_mean_over_the_same_nodes(lengths, metric):
    from manip.workspace import global_indices

    arm = Arm("RR", lengths)
    grid = task_space_grid(arm, metric, 401, with_isotropy=True)
    spacing = grid.x_axis[1] - grid.x_axis[0]
    gci = global_indices(grid.isotropy, spacing**2, 0.5).gci
    # The same nodes, each node's isotropy from the SVD at the grid's own IK solution.
    reached = grid.reachable
    sigma = np.linalg.svd(arm.jacobian(grid.q[reached]), compute_uv=False)
    assert gci == pytest.approx(np.mean(sigma[:, 1] / sigma[:, 0]), rel=1e-12)
    # The integral, to the grid's resolution (a midpoint rule with cut cells at the border).
    assert gci == pytest.approx(rr_gci_of_the_radius(*lengths), abs=2e-3)


def test_rp_global_indices_are_the_closed_forms_of_isotropy_min_d_max_d():
    """RP: isotropy min(d, 1) / max(d, 1) at radius d in [0.5, 1.5], so
    gci = (∫_.5^1 d² dd + ∫_1^1.5 dd) / (1.5² − .5²) * 2 = 19/24 and the share where it is at
    least 0.8 is d in [0.8, 1.25]: (1.25² − 0.8²) / (1.5² − 0.5²)."""
    from manip.workspace import global_indices

    grid = task_space_grid(rp_arm(), "yoshikawa", 801, with_isotropy=True)
    spacing = grid.x_axis[1] - grid.x_axis[0]
    indices = global_indices(grid.isotropy, spacing**2, 0.8)
    assert indices.gci == pytest.approx(19 / 24, abs=2e-3)
    assert indices.dexterous_fraction == pytest.approx((1.25**2 - 0.8**2) / 2.0, abs=5e-3)
    assert indices.dexterous_area == pytest.approx(np.pi * (1.25**2 - 0.8**2), rel=1e-2)
    everywhere = global_indices(grid.isotropy, spacing**2, 0.5)
    assert everywhere.dexterous_fraction == 1.0  # isotropy >= 0.5 on the whole annulus


def test_global_indices_by_hand_and_without_a_reachable_node():
    from manip.workspace import global_indices

    isotropy = np.array([[np.nan, 0.2], [0.6, 1.0]])
    indices = global_indices(isotropy, 0.5, 0.5)
    assert indices.gci == pytest.approx(0.6) and indices.area == 1.5
    assert indices.dexterous_fraction == pytest.approx(2 / 3)
    assert global_indices(isotropy, 0.5, 0.6).dexterous_fraction == pytest.approx(2 / 3)
    assert global_indices(isotropy, 0.5, 0.61).dexterous_fraction == pytest.approx(1 / 3)
    empty = global_indices(np.full((3, 3), np.nan), 1.0, 0.5)
    assert empty.area == 0.0 and np.isnan(empty.gci) and np.isnan(empty.dexterous_fraction)


@pytest.mark.parametrize("arm_of", [rr_arm, rp_arm])
@pytest.mark.parametrize("metric", ["yoshikawa", "condition", "sigma_min"])
def test_task_grid_isotropy_is_that_of_its_own_configurations(arm_of, metric):
    """The isotropy beside another metric (RR: from the elbow's invariants; RP: from the IK's
    Jacobian) is the SVD's at the grid's q; NaN exactly where unreachable; with the metric
    itself the isotropy index, the very same array."""
    arm = arm_of()
    grid = task_space_grid(arm, metric, 61, with_isotropy=True)
    reached = grid.reachable
    np.testing.assert_array_equal(np.isnan(grid.isotropy), ~reached)
    expected = svd_metric(arm.jacobian(grid.q[reached]), "isotropy")
    np.testing.assert_allclose(grid.isotropy[reached], expected, rtol=1e-11, atol=1e-14)
    assert task_space_grid(arm, metric, 61).isotropy is None
    same = task_space_grid(arm, "isotropy", 61, with_isotropy=True)
    assert same.isotropy is same.values


def test_self_motion_and_joint_grids_give_the_isotropy_of_the_configuration_they_keep():
    from manip.workspace import best_sample_per_cell, self_motion_task_grid

    arm = rrr_arm()
    grid = self_motion_task_grid(
        arm, "yoshikawa", 21, SelfMotionBudget(64, 2, 20), with_isotropy=True
    )
    reached = grid.reachable
    expected = svd_metric(arm.jacobian(grid.q[reached]), "isotropy")
    np.testing.assert_allclose(grid.isotropy[reached], expected, rtol=1e-11, atol=1e-14)
    assert np.isnan(grid.isotropy[~reached]).all()
    samples = joint_space_grid(arm, "yoshikawa", 16, with_isotropy=True)
    np.testing.assert_allclose(
        samples.isotropy, svd_metric(arm.jacobian(samples.q), "isotropy"), atol=1e-12
    )
    x_axis, y_axis = square_axes(arm, 31)
    best = best_sample_per_cell(samples.points, samples.values, x_axis, y_axis)
    binned = bin_to_task_grid(samples.points, samples.values, x_axis, y_axis, "max")
    np.testing.assert_array_equal(best < 0, np.isnan(binned))
    np.testing.assert_array_equal(samples.values[best[best >= 0]], binned[best >= 0])


@pytest.mark.parametrize("arm_of", [rr_arm, rp_arm])
@pytest.mark.parametrize("metric", ["isotropy", "yoshikawa"])
def test_a_tally_of_the_blocks_gives_the_indices_of_the_whole_map(arm_of, metric, monkeypatch):
    """Block by block (small blocks: many of them) as from the map, to rounding."""
    import manip.workspace as workspace
    from manip.workspace import IsotropyTally, global_indices

    monkeypatch.setattr(workspace, "BLOCK_POINTS", 500)
    tally = IsotropyTally(0.6)
    grid = task_space_grid(arm_of(), metric, 101, with_isotropy=True, tally=tally)
    cell = (grid.x_axis[1] - grid.x_axis[0]) ** 2
    expected = global_indices(grid.isotropy, cell, 0.6)
    got = tally.indices(cell)
    assert got.area == expected.area and got.dexterous_fraction == expected.dexterous_fraction
    assert got.gci == pytest.approx(expected.gci, rel=1e-12)
    alone = IsotropyTally(0.6)
    task_space_grid(arm_of(), metric, 101, tally=alone)  # no map: scratch rows
    assert alone == tally


def test_extremum_indices_are_the_first_of_the_reachable_values() -> None:
    from manip.workspace import _extremum_indices

    values = np.array([np.nan, 2.0, 0.5, np.nan, 3.0, 0.5, 3.0])
    assert _extremum_indices(values) == (2, 4)
    assert _extremum_indices(np.array([1.0, np.inf, -0.0, 0.0, np.inf])) == (2, 1)
    for nothing in (np.full(3, np.nan), np.empty(0)):
        with pytest.raises(ManipError, match="no reachable point"):
            _extremum_indices(nothing)


@pytest.mark.parametrize("arm_of", [rr_arm, rp_arm])
@pytest.mark.parametrize(
    ("metric", "with_isotropy"), [("isotropy", False), ("yoshikawa", True), ("condition", False)]
)
@pytest.mark.parametrize("threads", [2, 3])
def test_blocks_on_threads_give_the_same_grid_tally_and_calls_in_order(
    arm_of, metric, with_isotropy, threads, monkeypatch
):
    """The blocks of several threads: the same bits, the same tally, and the callbacks of every
    block in order on the calling thread (8 blocks: three threads leave the last group short)."""
    import threading

    import manip.workspace as workspace
    from manip.workspace import IsotropyTally

    monkeypatch.setattr(workspace, "BLOCK_POINTS", 8 * 61)  # 8 rows a block

    def run(count: int):
        tally, calls = IsotropyTally(0.6), []

        def rows_done(grid, rows: slice) -> None:
            calls.append((rows.start, rows.stop, threading.current_thread().name))
            # The rows are final when reported: what a caller reads of them now is what stays.
            calls.append(grid.values[rows].copy())

        grid = task_space_grid(
            arm_of(), metric, 61, rows_done=rows_done, with_isotropy=with_isotropy,
            tally=tally, threads=count,
        )  # fmt: skip
        return grid, tally, calls

    alone, alone_tally, alone_calls = run(1)
    grid, tally, calls = run(threads)
    for name in ("q", "values", "reachable"):
        np.testing.assert_array_equal(getattr(grid, name), getattr(alone, name))
    if with_isotropy:
        np.testing.assert_array_equal(grid.isotropy, alone.isotropy)
    assert tally == alone_tally and tally.count > 0
    spans = calls[::2]
    assert spans == alone_calls[::2]
    assert [start for start, _, _ in spans] == list(range(0, 61, 8))
    assert {name for _, _, name in spans} == {threading.current_thread().name}
    for got, expected in zip(calls[1::2], alone_calls[1::2], strict=True):
        np.testing.assert_array_equal(got, expected)
    with pytest.raises(ManipError, match="threads 0 must be >= 1"):
        task_space_grid(arm_of(), metric, 5, threads=0)


def test_a_block_failing_on_a_helper_thread_fails_the_grid(monkeypatch):
    """The helper's error is the grid's, raised on the calling thread."""
    import threading

    import manip.workspace as workspace

    monkeypatch.setattr(workspace, "BLOCK_POINTS", 8 * 61)
    solve_block = workspace._rr_block
    helper_failed = threading.Event()

    def failing_on_a_helper(*args):
        if threading.current_thread() is not threading.main_thread():
            helper_failed.set()
            raise ManipError("a helper's block failed")
        # The calling thread's first block waits for the helper's failure, so the helper
        # takes a block whatever the scheduling (the others are left to it).
        helper_failed.wait()
        solve_block(*args)

    monkeypatch.setattr(workspace, "_rr_block", failing_on_a_helper)
    with pytest.raises(ManipError, match="a helper's block failed"):
        task_space_grid(rr_arm(), "isotropy", 61, threads=2)
