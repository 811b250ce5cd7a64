"""The compiled path (manip.compiled) against the NumPy reference (manip.simulation), per step.

Every controller, null-space objective, secondary task (both task-priority forms) and both
integrators, on regular, near-singular, diverging and joint-limited rollouts, under the
position task and the pose task (``task_space=pose``): every recorded series to 1e-12, the
flags, statuses and divergence steps exactly. In a fresh cache the first
test of each law compiles that law's loop (see benchmarks/README.md for the cost); later runs
load them.
"""

import numpy as np
import pytest

from manip.arm import Arm, rp_arm, rr_arm, rrr_arm
from manip.compiled import NoKernelError, layout, run, simulate, supports
from manip.compiled.run import joint_references
from manip.controllers import (
    Augmented,
    DampedLeastSquares,
    JointSpace,
    NullSpace,
    Pseudoinverse,
    TaskPriority,
    TaskSpace,
)
from manip.cycles import steps_per_cycle
from manip.metrics import metric_values, singular_values
from manip.pose import homogenise, orientation_row
from manip.pose_tracking import (
    ConstantOrientation,
    PoseTask,
    TangentOrientation,
    pose_configurations_reaching,
)
from manip.secondary import LinkAngle, LinkTip
from manip.simulation import configurations_reaching, joint_reference
from manip.simulation import simulate as reference_simulate
from manip.trajectories import Figure8, Line, circle

FLOAT_FIELDS = ("t", "q", "qdot", "x", "x_desired", "error", "sigma_min")
EXACT_FIELDS = ("near_singular", "speed_jump", "singular", "status", "diverged_at")
LIMITED_RRR = Arm("RRR", (1.0, 1.0, 1.0), limits=((-2.5, 2.5), (-2.0, 2.0), (-2.0, 2.0)))


def assert_same_rollouts(compiled, reference, tolerance=1e-12):
    for name in FLOAT_FIELDS:
        np.testing.assert_allclose(
            getattr(compiled, name), getattr(reference, name), rtol=tolerance, atol=tolerance,
            err_msg=name,
        )  # fmt: skip
    for name in EXACT_FIELDS:
        np.testing.assert_array_equal(getattr(compiled, name), getattr(reference, name), name)
    for name in ("secondary_error", "orientation", "orientation_desired", "orientation_error"):
        if getattr(reference, name) is None:
            assert getattr(compiled, name) is None, name
        else:
            np.testing.assert_allclose(
                getattr(compiled, name), getattr(reference, name), rtol=tolerance,
                atol=tolerance, err_msg=name,
            )  # fmt: skip


def starts(arm, path, count, spread=0.1, seed=0):
    """``count`` starts on the path's first point (the self-motion of a redundant arm),
    offset at random by up to ``spread`` per joint."""
    rng = np.random.default_rng(seed)
    q = configurations_reaching(arm, path.position(0.0), count, rng)
    return q + rng.uniform(-spread, spread, q.shape)


RR_PATH = circle((3.0, 1.0), 1.0, period=4.0)
#: Beyond the outer boundary (|x| = 5 = a1 + a2) about t = 2: singular steps.
RR_STRETCHED = circle((3.6, 0.0), 1.5, period=4.0, phase=np.pi)
RRR_PATH = circle((1.5, 0.5), 0.6, period=2.0)
#: Reaching 2.9 of the RRR arm's 3: near the boundary, singular or nearly.
RRR_STRETCHED = circle((2.0, 0.0), 0.95, period=2.0)

CASES = {
    "joint_space": (rr_arm(), JointSpace(gain=5.0), RR_PATH),
    "joint_space down": (rr_arm(), JointSpace(gain=5.0, elbow="down"), RR_PATH),
    "joint_space stretched": (rr_arm(), JointSpace(gain=5.0, singular_tolerance=0.05),
                              RR_STRETCHED),
    "task_space": (rr_arm(), TaskSpace(gain=5.0), RR_PATH),
    "task_space stretched": (rr_arm(), TaskSpace(gain=5.0, singular_tolerance=0.05),
                             RR_STRETCHED),
    "task_space absolute": (rr_arm(angle_convention="absolute"), TaskSpace(gain=5.0), RR_PATH),
    "pseudoinverse rr figure8": (rr_arm(), Pseudoinverse(gain=3.0),
                                 Figure8((3.0, 0.5), (1.0, 0.8))),
    "pseudoinverse rp line": (rp_arm(), Pseudoinverse(gain=2.0), Line((0.6, 0.2), (1.2, 0.5))),
    "pseudoinverse rrr": (rrr_arm(), Pseudoinverse(gain=5.0), RRR_PATH),
    "pseudoinverse rrr open loop": (rrr_arm(), Pseudoinverse(gain=0.0), RRR_PATH),
    "pseudoinverse rrr stretched": (rrr_arm(), Pseudoinverse(gain=5.0, singular_tolerance=0.3),
                                    RRR_STRETCHED),
    "dls rr stretched": (rr_arm(), DampedLeastSquares(gain=5.0, damping=0.1), RR_STRETCHED),
    "dls rrr": (rrr_arm(), DampedLeastSquares(gain=5.0), RRR_PATH),
    "nullspace potential": (rrr_arm(), NullSpace(gain=5.0, potential_gain=1.0), RRR_PATH),
    "nullspace potential weighted": (rrr_arm(), NullSpace(gain=5.0, potential_gain=2.0,
                                                          weights=(0.5, 1.0, 2.0)), RRR_PATH),
    "nullspace potential stretched": (rrr_arm(), NullSpace(gain=5.0, potential_gain=1.0,
                                                           singular_tolerance=0.3),
                                      RRR_STRETCHED),
    "nullspace manipulability": (rrr_arm(), NullSpace(gain=5.0, potential_gain=1.0,
                                                      objective="manipulability"), RRR_PATH),
    "nullspace manipulability absolute": (
        rrr_arm(angle_convention="absolute"),
        NullSpace(gain=5.0, potential_gain=1.0, objective="manipulability"), RRR_PATH),
    "nullspace manipulability rrp": (
        Arm("RRP", (1.0, 1.0, 0.5), limits=((-3.0, 3.0), (-3.0, 3.0), (0.0, 0.5))),
        NullSpace(gain=5.0, potential_gain=1.0, objective="manipulability"), RRR_PATH),
    "nullspace joint_limits": (LIMITED_RRR, NullSpace(gain=5.0, potential_gain=5.0,
                                                      objective="joint_limits"), RRR_PATH),
    "task_priority link_angle": (rrr_arm(), TaskPriority(gain=5.0), RRR_PATH),
    "task_priority link_angle robust": (rrr_arm(), TaskPriority(gain=5.0, robust=True),
                                        RRR_PATH),
    "task_priority link_angle absolute": (rrr_arm(angle_convention="absolute"),
                                          TaskPriority(gain=5.0, secondary_gain=2.0), RRR_PATH),
    "task_priority link_tip": (
        Arm("RRRR", (1.0, 1.0, 0.5, 0.5)),
        TaskPriority(gain=5.0, secondary=LinkTip(1, (0.5, 0.8)), secondary_gain=1.0), RRR_PATH),
    "task_priority link_tip robust": (
        Arm("RRRR", (1.0, 1.0, 0.5, 0.5)),
        TaskPriority(gain=5.0, secondary=LinkTip(2, (1.0, 1.0)), robust=True), RRR_PATH),
    "task_priority link_angle conflicting": (
        rrr_arm(), TaskPriority(gain=5.0, secondary=LinkAngle(2, (2.5,)), secondary_gain=3.0,
                                singular_tolerance=0.2),
        RRR_STRETCHED),
    "augmented": (rrr_arm(), Augmented(gain=5.0), RRR_PATH),
    "augmented q1 frozen": (rrr_arm(), Augmented(gain=5.0, constraint=((1.0, 0.0, 0.0),)),
                            circle((1.5, 0.5), np.sqrt(0.5), period=4.0, phase=np.pi / 4)),
    "augmented stretched": (rrr_arm(), Augmented(gain=5.0, singular_tolerance=0.05),
                            RRR_STRETCHED),
}  # fmt: skip


RRRR = Arm("RRRR", (1.0, 1.0, 0.5, 0.5))
RRRRR = Arm("RRRRR", (1.0, 1.0, 0.5, 0.5, 0.3))
POSE_PATH = circle((1.5, 0.5), 0.4, period=2.0)
#: The RRRR arm's wrist at 2.45 of the first three links' 2.5 at x = 2.9: near-singular.
POSE_STRETCHED = circle((2.45, 0.0), 0.45, period=2.0)
AT_0_3 = PoseTask(ConstantOrientation(0.3))
LEVEL = PoseTask(ConstantOrientation(0.0))
TANGENT = PoseTask(TangentOrientation(0.2), characteristic_length=0.8)

POSE_CASES = {
    "joint_space": (rrr_arm(), JointSpace(gain=5.0), POSE_PATH, AT_0_3),
    "joint_space down": (rrr_arm(), JointSpace(gain=5.0, elbow="down"), POSE_PATH, AT_0_3),
    "task_space": (rrr_arm(), TaskSpace(gain=5.0), POSE_PATH, AT_0_3),
    "pseudoinverse rrr stretched": (rrr_arm(), Pseudoinverse(gain=5.0, singular_tolerance=0.3),
                                    circle((2.1, 0.0), 0.6, period=2.0), AT_0_3),
    "pseudoinverse rrrr tangent": (RRRR, Pseudoinverse(gain=5.0), POSE_PATH, TANGENT),
    "pseudoinverse rrrr absolute": (Arm("RRRR", (1.0, 1.0, 0.5, 0.5), angle_convention="absolute"),
                                    Pseudoinverse(gain=5.0), POSE_PATH, TANGENT),
    "pseudoinverse rrrr stretched": (RRRR, Pseudoinverse(gain=5.0, singular_tolerance=0.3),
                                     POSE_STRETCHED, LEVEL),
    "dls rrr": (rrr_arm(), DampedLeastSquares(gain=5.0), POSE_PATH, AT_0_3),
    "dls rrrr": (RRRR, DampedLeastSquares(gain=5.0, damping=0.1), POSE_PATH, TANGENT),
    "nullspace potential": (RRRR, NullSpace(gain=5.0), POSE_PATH, TANGENT),
    "nullspace potential stretched": (RRRR, NullSpace(gain=5.0, singular_tolerance=0.3),
                                      POSE_STRETCHED, LEVEL),
    "nullspace manipulability": (RRRR, NullSpace(gain=5.0, objective="manipulability"),
                                 POSE_PATH, AT_0_3),
    "nullspace joint_limits": (
        Arm("RRRR", (1.0, 1.0, 0.5, 0.5), limits=((-3.0, 3.0),) + ((-2.5, 2.5),) * 3),
        NullSpace(gain=5.0, potential_gain=5.0, objective="joint_limits"), POSE_PATH, AT_0_3),
    "task_priority link_angle": (RRRRR, TaskPriority(gain=5.0, secondary=LinkAngle(2, (0.8,))),
                                 POSE_PATH, AT_0_3),
    "task_priority link_angle robust": (
        RRRR, TaskPriority(gain=5.0, secondary=LinkAngle(3, (0.5,)), robust=True), POSE_PATH,
        TANGENT),
    "task_priority link_tip conflicting": (
        RRRRR, TaskPriority(gain=5.0, secondary=LinkTip(2, (1.0, 1.0))), POSE_PATH, AT_0_3),
    "task_priority link_tip robust": (
        RRRRR, TaskPriority(gain=5.0, secondary=LinkTip(2, (1.0, 1.0)), robust=True), POSE_PATH,
        TANGENT),
}  # fmt: skip


def pose_starts(arm, path, task, count, spread=0.1, seed=0):
    """``count`` starts at the path's first pose, offset at random by up to ``spread``."""
    rng = np.random.default_rng(seed)
    phi, _ = task.desired(path, np.asarray(0.0))
    q = pose_configurations_reaching(arm, (float(phi), *path.position(0.0)), count, rng)
    return q + rng.uniform(-spread, spread, q.shape)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
@pytest.mark.parametrize("case", list(POSE_CASES))
def test_compiled_pose_rollouts_equal_the_reference_per_step(case, integrator):
    arm, controller, path, task = POSE_CASES[case]
    assert supports(arm, controller, integrator, task)
    q0 = pose_starts(arm, path, task, 4)
    reference = reference_simulate(arm, path, controller, q0, 0.01, 2.0, integrator, task=task)
    compiled = simulate(arm, path, controller, q0, 0.01, 2.0, integrator, task=task)
    assert_same_rollouts(compiled, reference)


def test_the_singular_pose_cases_do_flag_singular_steps():
    for case in [name for name in POSE_CASES if "stretched" in name or "conflicting" in name]:
        arm, controller, path, task = POSE_CASES[case]
        q0 = pose_starts(arm, path, task, 4)
        rollouts = simulate(arm, path, controller, q0, 0.01, 2.0, task=task)
        assert rollouts.singular.any(), case


def test_pose_statistics_equal_those_of_the_reference_series():
    arm, controller, path, task = POSE_CASES["nullspace potential"]
    q0 = pose_starts(arm, path, task, 3, spread=0.3)
    reference = reference_simulate(arm, path, controller, q0, 0.01, 2.0, task=task)
    result = run(arm, path, controller, q0, 0.01, 2.0, metric="condition", recorded=[2],
                 task=task)  # fmt: skip
    totals = result.totals
    orientation = np.abs(reference.orientation_error)
    np.testing.assert_allclose(totals[:, layout.ORIENTATION_LAST], orientation[-1], atol=1e-12)
    np.testing.assert_allclose(
        totals[:, layout.ORIENTATION_MAX], orientation.max(axis=0), atol=1e-12
    )
    jacobian = homogenise(arm.jacobian(reference.q), orientation_row(arm), 0.8)
    values = metric_values(jacobian, ["condition", "yoshikawa"])
    np.testing.assert_allclose(
        totals[:, layout.METRIC_SUM], values["condition"].sum(axis=0), rtol=1e-12
    )
    np.testing.assert_allclose(
        totals[:, layout.YOSHIKAWA_MIN], values["yoshikawa"].min(axis=0), rtol=1e-12
    )
    np.testing.assert_allclose(
        result.derived["metric"][:, 0], values["condition"][:, 2], rtol=1e-12
    )


def test_no_pose_kernel_for_the_augmented_law_or_a_prismatic_joint():
    assert not supports(rrr_arm(), Augmented(), "euler", AT_0_3)
    rrp = Arm("RRP", (1.0, 1.0, 0.5), limits=((-3.0, 3.0), (-3.0, 3.0), (0.0, 0.5)))
    assert not supports(rrp, Pseudoinverse(), "euler", AT_0_3)
    assert supports(rrr_arm(), Pseudoinverse(), "rk4", AT_0_3)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
@pytest.mark.parametrize("case", list(CASES))
def test_compiled_rollouts_equal_the_reference_per_step(case, integrator):
    arm, controller, path = CASES[case]
    assert supports(arm, controller, integrator)
    q0 = starts(arm, path, 6)
    reference = reference_simulate(arm, path, controller, q0, 0.01, 4.0, integrator)
    compiled = simulate(arm, path, controller, q0, 0.01, 4.0, integrator)
    assert_same_rollouts(compiled, reference)


def test_the_stretched_cases_do_flag_singular_steps():
    """The near-singular cases above are what they say (else they would test nothing)."""
    for case in [name for name in CASES if "stretched" in name or "conflicting" in name]:
        arm, controller, path = CASES[case]
        rollouts = simulate(arm, path, controller, starts(arm, path, 6), 0.01, 4.0)
        assert rollouts.near_singular.any(), case


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_the_desired_joint_motion_through_singular_instants_is_the_per_instant_reference():
    """The batched desired motion of a joint-space law (``joint_references``) equals the
    per-instant one of the NumPy engine (``joint_reference``) at every instant of a path that
    leaves the RR arm's reach, where ``J(q_d)`` is exactly singular: finite, and without a
    warning."""
    arm, tolerance = rr_arm(), 0.05
    times = np.linspace(0.0, 4.0, 401)
    q_desired, qdot_desired = joint_references(arm, RR_STRETCHED, times, "up", tolerance)
    assert (singular_values(arm.jacobian(q_desired))[:, 1] == 0.0).any()
    for index, t in enumerate(times):
        reference = joint_reference(arm, RR_STRETCHED, float(t), 1, "up", tolerance)
        np.testing.assert_allclose(q_desired[index], reference.q[0], rtol=0, atol=1e-15)
        np.testing.assert_allclose(qdot_desired[index], reference.qdot[0], rtol=1e-12)
    assert np.isfinite(qdot_desired).all()


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_diverging_rollouts_freeze_at_the_same_step_as_the_reference(integrator):
    # A gain far beyond explicit Euler's limit (K dt = 3) in one rollout of the batch, and an
    # RP arm whose prismatic joint is not wrapped, so it grows until it passes the bound.
    arm, dt = rp_arm(), 0.01
    path = circle((0.0, 0.0), 1.0, period=5.0)
    q0 = np.array([[0.1, 1.1], [0.1, 1.1], [0.2, 1.0]])
    controller = JointSpace(gain=np.array([3.0 / dt, 1.0, 60.0 / dt]))
    reference = reference_simulate(arm, path, controller, q0, dt, 1.0, integrator)
    compiled = simulate(arm, path, controller, q0, dt, 1.0, integrator)
    assert (reference.status == "diverged").any()
    assert_same_rollouts(compiled, reference)


def test_task_space_diverging_gain_matches():
    arm, dt = rr_arm(), 0.01
    controller = TaskSpace(gain=np.array([5.0, 250.0, 400.0]))
    q0 = starts(arm, RR_PATH, 3)
    reference = reference_simulate(arm, RR_PATH, controller, q0, dt, 2.0)
    compiled = simulate(arm, RR_PATH, controller, q0, dt, 2.0)
    assert_same_rollouts(compiled, reference)


def test_statistics_and_decimated_records_equal_those_of_the_reference_series():
    arm, controller, path = CASES["nullspace joint_limits"]
    q0 = starts(arm, path, 5, spread=0.4)
    dt, duration = 0.01, 4.1
    cycle = steps_per_cycle(path.period, dt)
    reference = reference_simulate(arm, path, controller, q0, dt, duration)
    result = run(arm, path, controller, q0, dt, duration, metric="condition",
                 cycle_steps=cycle, recorded=[3, 1], decimation=3)  # fmt: skip
    totals, counts = result.totals, result.counts
    error = reference.error_norm
    np.testing.assert_allclose(totals[:, layout.ERROR_FIRST], error[0], rtol=1e-12)
    np.testing.assert_allclose(totals[:, layout.ERROR_MAX], error.max(axis=0), rtol=1e-12)
    np.testing.assert_allclose(
        totals[:, layout.ERROR_SQUARES], (error**2).sum(axis=0), rtol=1e-12
    )
    values = metric_values(arm.jacobian(reference.q), ["condition", "yoshikawa"])
    np.testing.assert_allclose(
        totals[:, layout.METRIC_SUM], values["condition"].sum(axis=0), rtol=1e-12
    )
    np.testing.assert_allclose(
        totals[:, layout.YOSHIKAWA_MIN], values["yoshikawa"].min(axis=0), rtol=1e-12
    )
    at_limit = arm.at_limits(reference.q)
    assert at_limit.any()
    np.testing.assert_array_equal(counts[:, layout.LIMIT_STEPS], at_limit.sum(axis=0))
    np.testing.assert_array_equal(
        counts[:, layout.SINGULAR_STEPS], reference.singular.sum(axis=0)
    )
    last_end = (len(reference.t) - 1) // cycle * cycle
    np.testing.assert_allclose(result.cycle_q[1], reference.q[last_end], rtol=1e-12)
    np.testing.assert_allclose(result.cycle_q[0], reference.q[last_end - cycle], rtol=1e-12)
    kept = result.recorded
    np.testing.assert_array_equal(result.steps, np.arange(0, len(reference.t), 3))
    np.testing.assert_allclose(kept.q, reference.q[::3][:, [3, 1]], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(result.derived["at_limit"], at_limit[::3][:, [3, 1]])
    np.testing.assert_array_equal(kept.status, reference.status[[3, 1]])


def test_a_controller_class_the_kernels_do_not_know_is_not_compiled():
    class Custom(Pseudoinverse):
        pass

    arm = rr_arm()
    assert not supports(arm, Custom(), "euler")
    assert not supports(arm, TaskSpace(), "midpoint")
    four = Arm("RRRR", (1.0, 1.0, 0.5, 0.5))
    assert not supports(four, Augmented(constraint=((0, 1, 1, 0), (0, 0, 1, 1))), "euler")
    with pytest.raises(NoKernelError, match=r"^sim.engine: "):
        simulate(arm, RR_PATH, Custom(), starts(arm, RR_PATH, 1), 0.01, 0.1)
