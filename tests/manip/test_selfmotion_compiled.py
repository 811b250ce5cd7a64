"""The compiled self-motion ascent (:mod:`manip.compiled.selfmotion`) against the NumPy
reference (:mod:`manip.selfmotion`): the same maps at every node of small grids.

The kernel repeats the reference's operations in its order, NumPy's pairwise summation
included, so on this machine (x86-64-v3, NumPy's sin/cos those of libm) the maps are equal to
the bit; the tests allow 1e-12 relative to max(1, |value|), a rounding in the last bits of a
sum, and no more: a different step, projection, gradient or repair moves the maps far more.
"""

import numpy as np
import pytest

from manip.arm import Arm
from manip.compiled.selfmotion_plan import supports_self_motion
from manip.errors import ManipError
from manip.selfmotion import SelfMotionBudget, best_over_self_motion
from manip.workspace import self_motion_task_grid

PI = np.pi
TOLERANCE = 1e-12
BUDGET = SelfMotionBudget(48, 4, 40)
ARMS = {
    "rrrr": Arm("RRRR", (1.0, 0.8, 0.6, 0.5)),
    "rrrr_limits": Arm(
        "RRRR", (1.0, 1.0, 1.0, 1.0), limits=((-PI, PI), (-2.0, 2.0), (-PI, PI), (0.2, 2.5))
    ),
    "r8": Arm("R" * 8, (1.0,) * 8),
    # A limit on q1: no rotational symmetry, the search runs at every node.
    "r8_limits": Arm(
        "R" * 8, (1.0,) * 8, limits=((-2.0, 2.0),) + ((-PI, PI),) * 6 + ((-1.5, 1.5),)
    ),
}


@pytest.mark.parametrize("reduce", ["max", "min"])
@pytest.mark.parametrize("metric", ["isotropy", "yoshikawa"])
@pytest.mark.parametrize("name", sorted(ARMS))
def test_the_compiled_map_is_the_reference_at_every_node(name, metric, reduce):
    arm = ARMS[name]
    reference = self_motion_task_grid(arm, metric, 11, BUDGET, reduce)
    compiled = self_motion_task_grid(arm, metric, 11, BUDGET, reduce, engine="compiled")
    np.testing.assert_array_equal(compiled.reachable, reference.reachable)
    reached = reference.reachable
    assert reached.sum() > 50
    scale = np.maximum(1.0, np.abs(reference.values[reached]))
    worst = np.max(np.abs(compiled.values[reached] - reference.values[reached]) / scale)
    assert worst <= TOLERANCE
    np.testing.assert_array_equal(compiled.search.converged, reference.search.converged)
    # The configurations found reach their nodes and keep the limits.
    q = compiled.q[reached]
    nodes = np.stack(np.meshgrid(compiled.x_axis, compiled.y_axis), axis=-1)[reached]
    assert np.max(np.abs(arm.forward_kinematics(q) - nodes)) < 1e-9
    assert arm.within_limits(q).all()


def test_absolute_angles_and_every_metric_at_a_few_points():
    arm = Arm("RRRRR", (1.0, 0.9, 0.8, 0.7, 0.6), angle_convention="absolute")
    points = np.array([[0.0, 0.0], [0.7, 0.2], [2.0, -1.0], [3.9, 0.1]])
    for metric in ("condition", "sigma_min"):
        reference = best_over_self_motion(arm, metric, points, BUDGET)
        compiled = best_over_self_motion(arm, metric, points, BUDGET, engine="compiled")
        np.testing.assert_allclose(compiled.values, reference.values, rtol=TOLERANCE)
        np.testing.assert_allclose(compiled.q, reference.q, rtol=0, atol=1e-12)


def test_where_no_kernel_fits_compiled_is_refused():
    limited = Arm("RRR", (1.0, 1.0, 1.0), limits=((-1.0, 1.0),) * 3, angle_convention="absolute")
    assert supports_self_motion(Arm("RRR", (1.0, 1.0, 1.0)), "isotropy")
    assert not supports_self_motion(limited, "isotropy")
    with pytest.raises(ManipError, match=r"^grid\.engine: .*allowed: reference"):
        best_over_self_motion(limited, "isotropy", np.zeros((1, 2)), BUDGET, engine="compiled")


def test_the_kernels_constants_are_the_references():
    # The kernel keeps its own copies: numba's cache would not see an edit of manip.selfmotion.
    import manip.selfmotion as reference
    from manip.compiled import selfmotion as kernel
    from manip.metrics import SINGULAR_FLOOR

    for name in ("FIRST_STEP", "LARGEST_STEP", "CONVERGED_STEP", "SHRINK", "SHELL_MARGIN",
                 "REACH_TOLERANCE"):  # fmt: skip
        assert getattr(kernel, name) == getattr(reference, name), name
    assert kernel.SINGULAR_FLOOR == SINGULAR_FLOOR
    assert reference._project_length.__defaults__ == (kernel.NEWTON_ITERATIONS,)
    from manip.compiled.selfmotion_plan import KERNEL_METRICS

    assert KERNEL_METRICS["condition"] == kernel.CONDITION
    assert KERNEL_METRICS["isotropy"] == kernel.ISOTROPY
    assert KERNEL_METRICS["sigma_min"] == kernel.SIGMA_MIN
    assert KERNEL_METRICS["yoshikawa"] == kernel.YOSHIKAWA
