"""Closed-loop kinematic controllers: joint velocity from the desired motion.

Notation (Siciliano, Sciavicco, Villani & Oriolo, *Robotics: Modelling, Planning and
Control*, 2009, §3.5 and §3.7): ``e = x_d − x`` is the task error, ``K`` the gain and
``v = ẋ_d + K e`` the commanded task velocity.

==================  ==========================================================  ========
controller          law                                                          arms
==================  ==========================================================  ========
joint_space         ``q̇ = q̇_d + K (q_d − q)``, ``q_d`` from IK of the path       2-DOF
task_space          ``q̇ = J⁻¹ v`` (eq. 3.70)                                     2-DOF
pseudoinverse       ``q̇ = J⁺ v``, ``J⁺ = Jᵀ (J Jᵀ)⁻¹`` (eq. 3.52); K = 0 is open    any
                    loop and drifts
augmented           ``q̇ = J_a⁻¹ [v; 0]``, ``J_a = [J; C]`` square, ``C q̇ = 0``    n = 2 + m
                    (eq. 3.62 with a constraint task)
nullspace           ``q̇ = J⁺ v ± (I − J⁺ J) k₀ ∇H`` (eq. 3.54), ``H`` a secondary     n > 2
                    objective of :mod:`manip.objectives` (Liégeois 1977)
task_priority       ``q̇ = J⁺ v + (J₂ N)⁺ (v₂ − J₂ J⁺ v)`` (Nakamura, Hanafusa &     n ≥ 2 + m
                    Yoshikawa 1987), or ``J⁺ v + N J₂⁺ v₂`` (Chiaverini 1997)
dls                 ``q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ v`` (eq. 3.59)                      any
==================  ==========================================================  ========

Near a singularity (``σ_min`` of the Jacobian that is inverted below ``singular_tolerance``)
the exact inverse would put huge or infinite speeds into the state. Those rollouts take a
damped step instead (each ``1/σ`` becomes ``σ/(σ² + λ²)`` with ``λ = singular_tolerance``),
which keeps the state finite; the simulator flags the step.

Gains may be scalars or arrays of shape ``(R,)`` — one per rollout of a batch.

Position or pose
----------------
The task is the end effector's position ``x`` (2 rows, the closed forms of
:mod:`manip.linalg`) unless the :class:`Reference` carries a tip angle ``φ_d``: then it is the
pose ``(φ, x, y)`` with the 3 x n homogenised Jacobian ``J_L = [r; J_x / L]`` of
:mod:`manip.pose` (eq. P1), and the same laws run on three rows (:mod:`manip.pose_tracking`,
eq. T1): ``v = (φ̇_d + K wrap(φ_d − φ), (ẋ_d + K (x_d − x)) / L)``. The row count decides
which linear algebra runs, so the position case is the 2 x n code it always was. Under the
pose, ``joint_space`` and ``task_space`` need a square ``J_L`` (RRR), ``nullspace`` and
``task_priority`` more than three joints; ``augmented`` is position-only.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field, fields

import numpy as np

from manip.arm import Arm, Elbow, wrap_angle
from manip.errors import IncompatibleControllerError
from manip.linalg import (
    damped_pseudoinverse_apply,
    null_space_projector,
    ordered_matmul,
    ordered_matvec,
)
from manip.linalg3 import smallest_singular_value_of_entries, solve_of_entries
from manip.linalg3 import solve as solve3
from manip.metrics import singular_values, task_singular_values
from manip.objectives import OBJECTIVES, JointCentring, Objective
from manip.pose import homogenise, orientation_row
from manip.registry import Registry
from manip.secondary import LinkAngle, SecondaryTask


@dataclass(frozen=True)
class Reference:
    """The desired motion at one instant for a batch: ``x, xdot: (R, 2)``, ``q, qdot: (R, n)``.

    A pose task (:mod:`manip.pose_tracking`) adds the tip angle ``phi: (R,)`` and its rate
    ``phidot: (R,)``, and the ``characteristic_length`` ``L`` dividing the position rows; with
    ``phi`` None the task is the position."""

    x: np.ndarray
    xdot: np.ndarray
    q: np.ndarray | None = None
    qdot: np.ndarray | None = None
    phi: np.ndarray | None = None
    phidot: np.ndarray | None = None
    characteristic_length: float = 1.0

    @property
    def task_rows(self) -> int:
        """``m``: 2 for the position, 3 for the pose."""
        return 2 if self.phi is None else 3


@dataclass(frozen=True)
class Command:
    """A controller's output: ``qdot: (R, n)``, ``sigma_min: (R,)`` of the Jacobian it used and
    the end-effector position ``x: (R, 2)`` at the ``q`` it was given.

    ``x`` is a by-product of the Jacobian (:func:`end_effector`), so the simulator records it
    instead of running the forward kinematics over every state again; ``None`` (a controller
    that does not provide it) makes the simulator compute it. ``secondary_error: (R,)`` is the
    norm of a secondary task's error (:class:`TaskPriority`), recorded beside the primary's.
    """

    qdot: np.ndarray
    sigma_min: np.ndarray
    x: np.ndarray | None = None
    secondary_error: np.ndarray | None = None
    #: under a pose task, the tip angle ``φ(q): (R,)`` wrapped to ``(−π, π]``
    phi: np.ndarray | None = None


#: ``x = (J₁₀, −J₀₀)``: the first Jacobian column turned back by 90°.
_UNTURN_INDEX = np.array([1, 0])
_UNTURN_SIGN = np.array([1.0, -1.0])


def end_effector(arm: Arm, q: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
    """End-effector position ``x(q): (R, 2)``, read off ``jacobian = arm.jacobian(q)`` if exact.

    With joint variables (``angle_convention="relative"``) and a revolute first joint, the
    first column is the whole chain turned by 90° about the base at the origin,
    ``∂x/∂q₁ = Σᵢ sᵢ (−sin φᵢ, cos φᵢ) = (−x_y, x_x)`` (:meth:`Arm.jacobian`), so
    ``x = (J₁₀, −J₀₀)`` needs no second evaluation of the sines and cosines. It equals
    :meth:`Arm.forward_kinematics` up to the order of the summation (an ulp or two). Other
    arms: the forward kinematics.
    """
    if arm.angle_convention == "relative" and arm.joints[0] == "R":
        return jacobian[..., _UNTURN_INDEX, 0] * _UNTURN_SIGN
    return arm.forward_kinematics(q)


def _per_rollout(value: np.ndarray | float) -> np.ndarray:
    """A gain as ``(R, 1)`` (or a scalar array) to broadcast against ``(R, dim)``."""
    value = np.asarray(value, dtype=float)
    return value[..., None] if value.ndim else value


def _damped_where_singular(
    jacobian: np.ndarray, rhs: np.ndarray, tolerance: float
) -> tuple[np.ndarray, np.ndarray]:
    """``J⁺ v`` where ``σ_min ≥ tolerance``, else damped least squares with ``λ = tolerance``;
    ``J: (R, m, n)`` with ``m = 2`` (closed forms) or 3 (a pose task)."""
    if jacobian.shape[-2] == 3:
        sigma_min = task_singular_values(jacobian)[..., -1]
        damping = np.where(sigma_min < tolerance, tolerance, 0.0)
        return damped_pseudoinverse_apply_rows(jacobian, rhs, damping), sigma_min
    sigma_min = singular_values(jacobian)[..., 1]
    damping = np.where(sigma_min < tolerance, tolerance, 0.0)
    return damped_pseudoinverse_apply(jacobian, rhs, damping), sigma_min


def _sigma_min(jacobian: np.ndarray) -> np.ndarray:
    """``σ_min`` of ``J: (R, m, n)``, ``m = 2`` or 3: ``(R,)``."""
    if jacobian.shape[-2] == 3:
        return task_singular_values(jacobian)[..., -1]
    return singular_values(jacobian)[..., 1]


def damped_pseudoinverse_apply_rows(
    jacobian: np.ndarray, rhs: np.ndarray, damping: np.ndarray | float = 0.0
) -> np.ndarray:
    """``Jᵀ (J Jᵀ + λ² I)⁻¹ v`` for a 3-row ``J: (R, 3, n)`` (a pose task), ``v: (R, 3)``, ``λ``
    scalar or ``(R,)``: Siciliano et al. (2009) eq. 3.59, eq. 3.52 for ``λ = 0``.

    The 3 x 3 Gram matrix is solved by Cramer's rule (:func:`manip.linalg3.solve`). A square
    ``J`` (the 3R arm) undamped is solved directly, ``J⁻¹ v`` (eq. 3.70), so that its
    conditioning is not squared.
    """
    damping_sq = np.square(np.broadcast_to(np.asarray(damping, dtype=float), jacobian.shape[:-2]))
    damped = damping_sq > 0.0
    square = jacobian.shape[-1] == 3
    with np.errstate(divide="ignore", invalid="ignore"):
        direct = solve3(jacobian, rhs) if square else None
        if direct is not None and not damped.any():
            return direct
        transpose = np.swapaxes(jacobian, -1, -2)
        gram = ordered_matmul(jacobian, transpose) + damping_sq[..., None, None] * np.eye(3)
        least_squares = ordered_matvec(transpose, solve3(gram, rhs))
    return least_squares if direct is None else np.where(damped[..., None], least_squares, direct)


def _null_space_projector(jacobian: np.ndarray) -> np.ndarray:
    """``N = I − J⁺ J`` of a full-rank ``J: (R, m, n)`` (Siciliano et al. 2009, eq. 3.50): the
    closed form for ``m = 2``; for a pose task's three rows ``(J Jᵀ)⁻¹ J`` column by column by
    Cramer's rule (:func:`manip.linalg3.solve`, as accurate as LU on a 3 x 3 and what the
    compiled kernels repeat sum for sum)."""
    if jacobian.shape[-2] == 2:
        return null_space_projector(jacobian)
    transpose = np.swapaxes(jacobian, -1, -2)  # (R, n, 3)
    gram = ordered_matmul(jacobian, transpose)  # (R, 3, 3)
    # Row j of ``solved`` is G⁻¹ J_{:,j}.
    solved = solve3(np.broadcast_to(gram[..., None, :, :], (*transpose.shape, 3)), transpose)
    return np.eye(jacobian.shape[-1]) - ordered_matmul(transpose, np.swapaxes(solved, -1, -2))


def _task_jacobian(
    arm: Arm, q: np.ndarray, reference: Reference
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """``(J, x, φ, J_x)`` at ``q``: the task Jacobian (the position one, or ``J_L`` of eq. P1
    under a pose task), the end effector, its tip angle (None for the position) and the
    position Jacobian."""
    position = arm.jacobian(q)  # (R, 2, n)
    x = end_effector(arm, q, position)
    if reference.phi is None:
        return position, x, None, position
    row = orientation_row(arm)
    jacobian = homogenise(position, row, reference.characteristic_length)
    # φ = r · q summed joint by joint in order (BLAS's order is its own): the compiled kernels
    # repeat it to the bit.
    return jacobian, x, wrap_angle(ordered_matvec(row[None, :], q)[..., 0]), position


@dataclass(frozen=True)
class Controller(ABC):
    """A kinematic controller: the joint velocity that follows a reference.

    ``gain`` is ``K``; ``singular_tolerance`` the ``σ_min`` below which a step is flagged (and
    damped where the controller inverts a Jacobian). A subclass is a frozen dataclass whose
    fields are its parameters, registered in :data:`CONTROLLERS` under the name users pick it by.
    """

    gain: float | np.ndarray = 1.0
    singular_tolerance: float = 1e-3
    #: whether :meth:`command` reads ``reference.q`` and ``reference.qdot`` (the simulator then
    #: computes the joint reference of the path by closed-form IK)
    needs_joint_reference = False
    #: whether :meth:`command` follows a pose task (a :class:`Reference` with ``phi``) on the
    #: 3-row Jacobian; a law written for the position alone would ignore the orientation
    handles_pose = False

    def check_task(self, arm: Arm, task_rows: int) -> None:
        """:meth:`check` for a task of ``task_rows`` coordinates; a pose task (3) also needs a
        law that follows one (:attr:`handles_pose`)."""
        if task_rows == 2:
            self.check(arm)
            return
        if not self.handles_pose:
            names = [n for n, kind in CONTROLLERS.items() if getattr(kind, "handles_pose", False)]
            own = [name for name, kind in CONTROLLERS.items() if kind is type(self)]
            raise IncompatibleControllerError(
                f"controller: {own[0] if own else type(self).__name__} follows the position "
                f"task only; under task_space=pose use {', '.join(names)}"
            )
        self.check(arm, task_rows=task_rows)

    def check(self, arm: Arm, task_rows: int = 2) -> None:  # noqa: B027 - most fit every arm
        """Raise :class:`IncompatibleControllerError` if this controller cannot drive ``arm`` on
        a task of ``task_rows`` coordinates (2: the position; 3: the pose)."""

    @abstractmethod
    def command(self, arm: Arm, q: np.ndarray, reference: Reference) -> Command:
        """The joint velocity ``q̇: (R, n)`` at ``q: (R, n)`` for ``reference``, with ``σ_min``
        of the Jacobian used and the end effector ``x`` (:class:`Command`)."""

    def task_velocity(
        self,
        arm: Arm,
        q: np.ndarray,
        reference: Reference,
        x: np.ndarray | None = None,
        phi: np.ndarray | None = None,
    ) -> np.ndarray:
        """``v = ẋ_d + K (x_d − x)``, ``(R, 2)``; ``x`` is ``x(q)``, computed if not given.

        Under a pose task (``reference.phi`` given) eq. T1 of :mod:`manip.pose_tracking`,
        ``(R, 3)``: ``(φ̇_d + K wrap(φ_d − φ), (ẋ_d + K (x_d − x)) / L)``; ``phi`` is ``φ(q)``.
        """
        if x is None:
            x = arm.forward_kinematics(q)
        if reference.phi is None:
            return reference.xdot + _per_rollout(self.gain) * (reference.x - x)
        assert reference.phidot is not None
        if phi is None:
            phi = wrap_angle(q @ orientation_row(arm))
        gain = _per_rollout(self.gain)
        position = (reference.xdot + gain * (reference.x - x)) / reference.characteristic_length
        orientation = reference.phidot[:, None] + gain * wrap_angle(reference.phi - phi)[:, None]
        return np.concatenate([orientation, position], axis=-1)


@dataclass(frozen=True)
class _PrimaryTask:
    """The end-effector task of a redundancy controller and its null space, ``v = ẋ_d + K e``:

    ``qdot = J⁺ v`` (damped where ``σ_min < singular_tolerance``) ``(R, n)``; ``regular: (R,)``
    where it is not; ``jacobian`` ``J`` where regular, else a full-rank stand-in, since
    ``N = I − J⁺J`` is undefined at a singularity and the secondary motion is skipped there;
    ``projector`` ``N`` of that ``(R, n, n)``; ``x`` the end effector and ``sigma_min`` of ``J``.
    Under a pose task ``J`` is ``J_L`` (3 rows), ``phi`` the tip angle and
    ``position_jacobian`` the position Jacobian the objectives of :mod:`manip.objectives` are
    defined on (``jacobian`` itself for the position task).
    """

    x: np.ndarray
    qdot: np.ndarray
    sigma_min: np.ndarray
    regular: np.ndarray
    jacobian: np.ndarray
    projector: np.ndarray
    phi: np.ndarray | None = None
    position_jacobian: np.ndarray | None = None


def _primary_task(
    controller: Controller, arm: Arm, q: np.ndarray, reference: Reference
) -> _PrimaryTask:
    jacobian, x, phi, position = _task_jacobian(arm, q, reference)  # J: (R, m, n)
    qdot, sigma_min = _damped_where_singular(
        jacobian,
        controller.task_velocity(arm, q, reference, x, phi),
        controller.singular_tolerance,
    )
    regular = sigma_min >= controller.singular_tolerance
    rows = jacobian.shape[-2]
    safe_jacobian = np.where(regular[:, None, None], jacobian, np.eye(rows, arm.dof))
    projector = _null_space_projector(safe_jacobian)  # (R, n, n)
    objective_jacobian = safe_jacobian if phi is None else position
    return _PrimaryTask(
        x, qdot, sigma_min, regular, safe_jacobian, projector, phi, objective_jacobian
    )


@dataclass(frozen=True)
class JointSpace(Controller):
    """``q̇ = q̇_d + K (q_d − q)``; revolute errors are wrapped to ``(-π, π]``."""

    handles_pose = True

    elbow: Elbow = "up"
    needs_joint_reference = True

    def check(self, arm: Arm, task_rows: int = 2) -> None:
        if task_rows == 3:
            if arm.joints != "RRR":
                raise IncompatibleControllerError(
                    f"controller=joint_space under task_space=pose needs the closed-form pose "
                    f"IK, i.e. an RRR arm; arm {arm.name or arm.joints} is {arm.joints}"
                )
            return
        if arm.dof != 2:
            raise IncompatibleControllerError(
                f"controller=joint_space needs closed-form IK, i.e. a 2-DOF arm; "
                f"arm {arm.name or arm.joints} has {arm.dof} joints"
            )

    def command(self, arm: Arm, q: np.ndarray, reference: Reference) -> Command:
        assert reference.q is not None and reference.qdot is not None
        difference = reference.q - q
        difference = np.where(arm.is_revolute, wrap_angle(difference), difference)
        qdot = reference.qdot + _per_rollout(self.gain) * difference
        jacobian, x, phi, _ = _task_jacobian(arm, q, reference)
        return Command(qdot, _sigma_min(jacobian), x, phi=phi)


@dataclass(frozen=True)
class Pseudoinverse(Controller):
    """``q̇ = J⁺ (ẋ_d + K e)``, the minimum-norm joint velocity."""

    handles_pose = True

    def command(self, arm: Arm, q: np.ndarray, reference: Reference) -> Command:
        jacobian, x, phi, _ = _task_jacobian(arm, q, reference)
        qdot, sigma_min = _damped_where_singular(
            jacobian, self.task_velocity(arm, q, reference, x, phi), self.singular_tolerance
        )
        return Command(qdot, sigma_min, x, phi=phi)


@dataclass(frozen=True)
class TaskSpace(Pseudoinverse):
    """``q̇ = J⁻¹ (ẋ_d + K e)`` for a square (2-DOF) Jacobian: the pseudoinverse's law, where
    ``J⁺ = J⁻¹``, restricted to the arms whose Jacobian is square."""

    def check(self, arm: Arm, task_rows: int = 2) -> None:
        if task_rows == 3:
            if arm.dof != 3:
                raise IncompatibleControllerError(
                    f"controller=task_space inverts a square Jacobian: under task_space=pose "
                    f"it needs a 3-joint arm; arm {arm.name or arm.joints} has {arm.dof} "
                    "joints (use pseudoinverse, nullspace, task_priority or dls)"
                )
            return
        if arm.dof != 2:
            raise IncompatibleControllerError(
                f"controller=task_space inverts a square Jacobian and needs a 2-DOF arm; "
                f"arm {arm.name or arm.joints} has {arm.dof} joints (use pseudoinverse, "
                "augmented, nullspace or dls)"
            )


@dataclass(frozen=True)
class DampedLeastSquares(Controller):
    """``q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ (ẋ_d + K e)``: bounded speeds at the price of a tracking error."""

    handles_pose = True

    damping: float = 0.05

    def command(self, arm: Arm, q: np.ndarray, reference: Reference) -> Command:
        jacobian, x, phi, _ = _task_jacobian(arm, q, reference)
        velocity = self.task_velocity(arm, q, reference, x, phi)
        if phi is None:
            qdot = damped_pseudoinverse_apply(jacobian, velocity, self.damping)
        else:
            qdot = damped_pseudoinverse_apply_rows(jacobian, velocity, self.damping)
        return Command(qdot, _sigma_min(jacobian), x, phi=phi)


@dataclass(frozen=True)
class NullSpace(Controller):
    """``q̇ = J⁺ (ẋ_d + K e) + s k₀ (I − J⁺ J) ∇H(q)``: gradient projection (Liégeois 1977).

    ``H`` is the secondary objective named by ``objective`` (:mod:`manip.objectives`):
    ``"potential"`` ``V = Σ kᵢ/2 qᵢ²`` (minimised, ``s = −1``), ``"manipulability"`` Yoshikawa's
    ``w = √det(J Jᵀ)`` (maximised, ``s = +1``) or ``"joint_limits"`` Liégeois' distance from the
    joint limits (minimised); ``weights`` are the ``kᵢ`` of the potential or the joint-limit
    criterion. The projected term moves the arm along its self-motion without changing the
    task velocity (``J (I − J⁺ J) = 0``).
    """

    handles_pose = True

    potential_gain: float = 1.0
    weights: tuple[float, ...] | None = None
    objective: str = "potential"
    _objective: Objective = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        kind = OBJECTIVES[self.objective]
        if "weights" in {f.name for f in fields(kind)}:
            instance: Objective = kind(weights=self.weights)  # type: ignore[call-arg]
        elif self.weights is not None:
            raise IncompatibleControllerError(
                f"controller.weights: objective={self.objective} has no weights (set null)"
            )
        else:
            instance = kind()
        object.__setattr__(self, "_objective", instance)

    def check(self, arm: Arm, task_rows: int = 2) -> None:
        if arm.dof <= task_rows:
            task = "" if task_rows == 2 else " for the pose (task_space=pose)"
            raise IncompatibleControllerError(
                f"controller=nullspace needs a redundant arm (more than {task_rows} joints"
                f"{task}); arm {arm.name or arm.joints} has {arm.dof}, so its null space is empty"
            )
        self._objective.check(arm)

    def potential_gradient(self, q: np.ndarray) -> np.ndarray:
        """``∇V = k ⊙ q``, ``(R, n)`` (the ``"potential"`` objective's gradient)."""
        return JointCentring(self.weights).gradient(None, q)  # type: ignore[arg-type]

    def potential(self, q: np.ndarray) -> np.ndarray:
        """``V = Σ kᵢ/2 qᵢ²``, ``(R,)``."""
        return JointCentring(self.weights).value(None, q)  # type: ignore[arg-type]

    def command(self, arm: Arm, q: np.ndarray, reference: Reference) -> Command:
        task = _primary_task(self, arm, q, reference)
        gradient = self._objective.gradient(arm, q, task.position_jacobian)  # (R, n)
        if self._objective.maximise:
            secondary = _per_rollout(self.potential_gain) * gradient
        else:
            secondary = -_per_rollout(self.potential_gain) * gradient
        secondary = ordered_matvec(task.projector, secondary)
        qdot = task.qdot + np.where(task.regular[:, None], secondary, 0.0)
        return Command(qdot, task.sigma_min, task.x, phi=task.phi)


def _damped_apply(
    matrix: np.ndarray, rhs: np.ndarray, tolerance: float
) -> tuple[np.ndarray, np.ndarray]:
    """``Aᵀ (A Aᵀ + λ² I)⁻¹ b`` for ``A: (R, m, n)``, ``m ≤ 2``, with ``λ = tolerance`` where
    ``σ_min(A) < tolerance`` and 0 elsewhere (the pseudoinverse); returns ``(R, n)`` and
    ``σ_min(A)``."""
    if matrix.shape[-2] == 2:
        return _damped_where_singular(matrix, rhs, tolerance)
    norm_sq = np.sum(matrix[:, 0] ** 2, axis=-1)  # (R,): A Aᵀ of one row
    sigma = np.sqrt(norm_sq)
    damping = np.where(sigma < tolerance, tolerance**2, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        weight = np.where(norm_sq + damping > 0.0, rhs[:, 0] / (norm_sq + damping), 0.0)
    return matrix[:, 0] * weight[:, None], sigma


@dataclass(frozen=True)
class TaskPriority(Controller):
    """The end effector first, a secondary task ``x₂ = f₂(q)`` (:mod:`manip.secondary`) in its
    null space, with ``v = ẋ_d + K e``, ``v₂ = K₂ e₂`` (a set point) and ``N = I − J⁺ J``:

    - ``robust=False``: ``q̇ = J⁺ v + (J₂ N)⁺ (v₂ − J₂ J⁺ v)`` (Nakamura, Hanafusa & Yoshikawa,
      "Task-priority based redundancy control of robot manipulators", IJRR 6(2), 1987;
      Chiaverini 1997, eq. 8). ``(J₂ N)⁺`` loses rank at *algorithmic* singularities, where
      the secondary task conflicts with the primary; there (``σ_min(J₂ N) <
      singular_tolerance``) it is damped.
    - ``robust=True``: ``q̇ = J⁺ v + N J₂⁺ v₂`` (Chiaverini, "Singularity-robust
      task-priority redundancy resolution for real-time kinematic control of robot
      manipulators", IEEE Trans. Robot. Autom. 13(3), 1997, eq. 34): no inverse of ``J₂ N``,
      so no algorithmic singularity, at the price of a secondary task met only approximately.

    Either way ``J q̇ = v`` exactly where ``J`` is regular (``J N = 0``): the secondary task
    never disturbs the primary. ``sigma_min`` is that of ``J``; the command carries the
    secondary error's norm.
    """

    handles_pose = True

    secondary: SecondaryTask = field(default_factory=lambda: LinkAngle(3, (0.0,)))
    secondary_gain: float = 1.0
    robust: bool = False

    def check(self, arm: Arm, task_rows: int = 2) -> None:
        self.secondary.check(arm, task_rows)

    def command(self, arm: Arm, q: np.ndarray, reference: Reference) -> Command:
        task = _primary_task(self, arm, q, reference)
        primary, projector = task.qdot, task.projector
        secondary_jacobian = self.secondary.jacobian(arm, q)  # (R, m, n)
        error = self.secondary.error(arm, q)  # (R, m)
        velocity = _per_rollout(self.secondary_gain) * error
        if self.robust:
            step, _ = _damped_apply(secondary_jacobian, velocity, self.singular_tolerance)
            step = ordered_matvec(projector, step)
        else:
            projected = ordered_matmul(secondary_jacobian, projector)  # (R, m, n): J₂ N
            residual = velocity - ordered_matvec(secondary_jacobian, primary)
            step, _ = _damped_apply(projected, residual, self.singular_tolerance)
        qdot = primary + np.where(task.regular[:, None], step, 0.0)
        return Command(qdot, task.sigma_min, task.x, np.linalg.norm(error, axis=-1), phi=task.phi)


@dataclass(frozen=True)
class Augmented(Controller):
    """``q̇ = J_a⁻¹ [ẋ_d + K e; 0]`` with ``J_a = [J; C]``: the extra rows force ``C q̇ = 0``.

    ``J_a`` loses rank — an *algorithmic* singularity — wherever the constraint rows fall
    into the row space of ``J`` even though ``J`` and ``C`` both have full rank.
    ``sigma_min`` is that of ``J_a``.
    """

    constraint: tuple[tuple[float, ...], ...] = ((0.0, 1.0, 1.0),)
    _rows: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        rows = np.atleast_2d(np.asarray(self.constraint, dtype=float))
        object.__setattr__(self, "_rows", rows)

    def check(self, arm: Arm, task_rows: int = 2) -> None:
        if task_rows != 2:
            raise IncompatibleControllerError(
                "controller: augmented constrains the position task only; under "
                "task_space=pose use joint_space, task_space, pseudoinverse, dls, nullspace or "
                "task_priority"
            )
        rows = self._rows
        if rows.shape[1] != arm.dof:
            raise IncompatibleControllerError(
                f"controller.constraint: rows have {rows.shape[1]} entries, need {arm.dof} "
                f"(one per joint of arm {arm.name or arm.joints})"
            )
        if rows.shape[0] + 2 != arm.dof:
            raise IncompatibleControllerError(
                f"controller.constraint: {rows.shape[0]} row(s) + 2 task rows must equal the "
                f"{arm.dof} joints of arm {arm.name or arm.joints} for a square augmented Jacobian"
            )
        if np.linalg.matrix_rank(rows) < rows.shape[0]:
            raise IncompatibleControllerError(
                "controller.constraint: rows must be linearly independent"
            )

    def command(self, arm: Arm, q: np.ndarray, reference: Reference) -> Command:
        jacobian = arm.jacobian(q)  # (R, 2, n)
        x = end_effector(arm, q, jacobian)
        task = self.task_velocity(arm, q, reference, x)  # (R, 2)
        if self._rows.shape == (1, 3):
            qdot, sigma_min = self._solve_3x3(jacobian, task)
        else:
            qdot, sigma_min = self._solve_general(jacobian, task)
        return Command(qdot, sigma_min, x)

    def _solve_3x3(self, jacobian: np.ndarray, task: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(q̇, σ_min)`` for a 3 x 3 ``J_a`` (three joints, one constraint row), closed form.

        ``σ_min`` by :func:`manip.linalg3.smallest_singular_value_of_entries` (about ``ε σ_max``
        absolute error) and ``q̇ = adj(J_a) [v; 0] / det J_a`` (Cramer's rule) instead of
        batched LAPACK, which costs more per 3 x 3 than all of this arithmetic.
        """
        count = jacobian.shape[0]
        entries = np.empty((3, 3, count))  # (3, 3, R): entries first, see manip.linalg3
        entries[:2] = jacobian.transpose(1, 2, 0)
        entries[2] = self._rows[0][:, None]
        # For all rollouts at once (a singular one may divide by det = 0, overwritten below).
        with np.errstate(divide="ignore", invalid="ignore"):
            solution, determinant = solve_of_entries(entries, task.T)  # (3, R), (R,)
        sigma_min = smallest_singular_value_of_entries(entries, determinant)  # (R,)
        singular = sigma_min < self.singular_tolerance
        qdot = solution.T  # (R, 3)
        if singular.any():
            augmented = np.moveaxis(entries[:, :, singular], -1, 0)  # (S, 3, 3)
            rhs = np.concatenate([task[singular], np.zeros((len(augmented), 1))], axis=-1)
            qdot[singular] = self._damped(augmented, rhs)
        return qdot, sigma_min

    def _solve_general(
        self, jacobian: np.ndarray, task: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(q̇, σ_min)`` for any square ``J_a`` by batched LAPACK."""
        rows = np.broadcast_to(self._rows, (jacobian.shape[0], *self._rows.shape))
        augmented = np.concatenate([jacobian, rows], axis=-2)  # (R, n, n)
        rhs = np.concatenate([task, np.zeros((jacobian.shape[0], rows.shape[1]))], axis=-1)
        # σ_min from the eigenvalues of J_a J_aᵀ (a symmetric eigensolver is about twice as
        # fast as a batched SVD of small matrices); its absolute error ~ε σ_max² in σ_min² is
        # far below the tolerance it is compared with.
        gram = augmented @ np.swapaxes(augmented, -1, -2)  # (R, n, n)
        sigma_min = np.sqrt(np.maximum(np.linalg.eigvalsh(gram)[:, 0], 0.0))
        singular = sigma_min < self.singular_tolerance
        qdot = np.empty_like(rhs)
        regular = ~singular
        if regular.any():
            # LU on J_a itself, not on J_a J_aᵀ, so the conditioning is not squared.
            qdot[regular] = np.linalg.solve(augmented[regular], rhs[regular, :, None])[..., 0]
        if singular.any():
            qdot[singular] = self._damped(augmented[singular], rhs[singular])
        return qdot, sigma_min

    def _damped(self, augmented: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """``J_aᵀ (J_a J_aᵀ + λ² I)⁻¹ [v; 0]``, ``(S, n)``: each ``1/σ`` becomes ``σ/(σ² + λ²)``.

        For the few near-singular rollouts only, so batched LAPACK is fine here.
        """
        gram = ordered_matmul(augmented, np.swapaxes(augmented, -1, -2))  # (S, n, n)
        damped = gram + self.singular_tolerance**2 * np.eye(augmented.shape[-1])
        if augmented.shape[-1] == 3:
            # Cramer's rule, as the regular step: the compiled kernels repeat it to the bit.
            weights = solve3(damped, rhs)  # (S, 3)
        else:
            weights = np.linalg.solve(damped, rhs[..., None])[..., 0]  # (S, n)
        return ordered_matvec(np.swapaxes(augmented, -1, -2), weights)


#: The controllers by the name ``controller=<name>`` picks them by.
CONTROLLERS: Registry[type[Controller]] = Registry("controller")
for _name, _controller in (
    ("joint_space", JointSpace),
    ("task_space", TaskSpace),
    ("pseudoinverse", Pseudoinverse),
    ("dls", DampedLeastSquares),
    ("nullspace", NullSpace),
    ("task_priority", TaskPriority),
    ("augmented", Augmented),
):
    CONTROLLERS.register(_name, _controller)
