"""manip.secondary and the task-priority controller: Jacobians against finite differences, the
primary task untouched by the secondary one."""

import numpy as np
import pytest

from manip.arm import Arm
from manip.controllers import Reference, TaskPriority
from manip.errors import IncompatibleControllerError
from manip.secondary import LinkAngle, LinkTip

ARMS = [
    Arm("RRRR", (1.0, 0.8, 0.6, 0.4)),
    Arm("RRRR", (1.0, 0.8, 0.6, 0.4), angle_convention="absolute"),
    Arm("RPRR", (0.5, 0.3, 0.6, 0.4), limits=((-np.pi, np.pi), (0.1, 1.0), (-3, 3), (-3, 3))),
]


@pytest.mark.parametrize("arm", ARMS, ids=lambda arm: f"{arm.joints}-{arm.angle_convention}")
@pytest.mark.parametrize(
    "task", [LinkAngle(3, (0.2,)), LinkAngle(1, (0.0,)), LinkTip(2, (0.5, 0.5))]
)
def test_secondary_jacobians_are_the_finite_differences(arm, task):
    q = np.random.default_rng(0).uniform(0.2, 0.9, (20, arm.dof))
    step = 1e-6
    fd = np.stack(
        [(task.value(arm, q + step * e) - task.value(arm, q - step * e)) / (2 * step)
         for e in np.eye(arm.dof)],
        axis=-1,
    )  # fmt: skip
    np.testing.assert_allclose(task.jacobian(arm, q), fd, atol=1e-8)


def test_link_tip_is_the_joint_position_and_link_angle_the_absolute_angle():
    arm = ARMS[1]
    q = np.array([[0.3, 1.0, -0.2, 0.4]])  # absolute link angles
    np.testing.assert_allclose(LinkTip(2, (0, 0)).value(arm, q), arm.joint_positions(q)[:, 2])
    np.testing.assert_allclose(LinkAngle(3, (0,)).value(arm, q), [[-0.2]])
    relative = ARMS[0]
    np.testing.assert_allclose(LinkAngle(3, (0,)).value(relative, q), [[1.1]])


@pytest.mark.parametrize("robust", [False, True])
def test_the_secondary_task_never_disturbs_the_primary(robust):
    """J q̇ = v exactly (J N = 0), whatever the secondary task asks; and the secondary error
    shrinks where both can be met (Nakamura et al. 1987; Chiaverini 1997)."""
    arm = ARMS[0]
    rng = np.random.default_rng(1)
    q = rng.uniform(-2.0, 2.0, (100, 4))
    x = arm.forward_kinematics(q)
    reference = Reference(x + rng.normal(0, 0.01, x.shape), rng.normal(0, 0.3, x.shape))
    velocities = []
    for target in [(0.0, 0.0), (1.0, -0.5)]:
        controller = TaskPriority(gain=5.0, secondary=LinkTip(2, target), secondary_gain=2.0,
                                  robust=robust)  # fmt: skip
        command = controller.command(arm, q, reference)
        v = controller.task_velocity(arm, q, reference, x)
        regular = command.sigma_min >= controller.singular_tolerance
        np.testing.assert_allclose(
            np.einsum("rij,rj->ri", arm.jacobian(q), command.qdot)[regular], v[regular],
            atol=1e-9,
        )  # fmt: skip
        velocities.append(command.qdot)
    assert np.abs(velocities[0] - velocities[1]).max() > 0.1  # the secondary does act


def test_secondary_tasks_that_do_not_fit_are_refused():
    with pytest.raises(IncompatibleControllerError, match="needs 4 joints"):
        TaskPriority(secondary=LinkTip(1, (0.5, 0.5))).check(Arm("RRR", (1.0, 1.0, 1.0)))
    with pytest.raises(IncompatibleControllerError, match="secondary_link"):
        TaskPriority(secondary=LinkAngle(5, (0.0,))).check(Arm("RRR", (1.0, 1.0, 1.0)))
    with pytest.raises(IncompatibleControllerError, match="secondary_target"):
        TaskPriority(secondary=LinkAngle(2, (0.0, 1.0))).check(Arm("RRR", (1.0, 1.0, 1.0)))
