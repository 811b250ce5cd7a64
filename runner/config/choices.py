"""The enumerated values of config keys that no extension adds to (Hydra checks them:
``arm.angle_convention=sideways`` fails with the allowed names). The names an extension point
adds to — task kinds, metrics, controllers, trajectories, null-space objectives, secondary
tasks — are its registry's (:mod:`manip.registry`), checked when the job is built."""

from __future__ import annotations

from enum import Enum


class AngleConvention(Enum):
    relative = "relative"
    absolute = "absolute"


class Elbow(Enum):
    up = "up"
    down = "down"


class Integrator(Enum):
    euler = "euler"
    rk4 = "rk4"


class Engine(Enum):
    """How a tracking job is simulated (``sim.engine``) or a workspace job's self-motion search
    climbs (``grid.engine``): ``compiled`` kernels (:mod:`manip.compiled`), the NumPy
    ``reference`` (:mod:`manip.simulation`, :mod:`manip.selfmotion`), or ``auto``: compiled
    where a kernel fits and the job is large enough to gain from it
    (:func:`runner.tasks.tracking_compiled.resolved_engine`,
    :func:`runner.tasks.workspace.resolved_grid_engine`), else the reference."""

    auto = "auto"
    compiled = "compiled"
    reference = "reference"


class TaskSpace(Enum):
    """The task coordinates (``task_space``): the end effector's ``position`` (x, y), or its
    ``pose`` (φ, x, y) with the 3 x n homogenised Jacobian (:mod:`manip.pose`)."""

    position = "position"
    pose = "pose"
