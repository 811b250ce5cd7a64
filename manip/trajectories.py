"""Desired end-effector paths with analytic position and velocity.

Every trajectory maps a batch of times ``t: (...)`` to positions and velocities ``(..., 2)``.
Closed curves are parameterised by the phase ``ψ(t) = 2π t / T + ψ₀`` (period ``T``, phase
``ψ₀``) so that ``ẋ = dx/dψ · 2π / T`` exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from manip.arm import Arm
from manip.errors import ManipError, UnreachableError


def _rotation(angle: float) -> np.ndarray:
    cos, sin = np.cos(angle), np.sin(angle)
    return np.array([[cos, -sin], [sin, cos]])


@dataclass(frozen=True)
class Trajectory:
    """Base class: subclasses define :meth:`position` and :meth:`velocity`."""

    def position(self, t: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def velocity(self, t: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    @property
    def period(self) -> float:  # pragma: no cover - interface
        raise NotImplementedError


@dataclass(frozen=True)
class Ellipse(Trajectory):
    """``x(t) = c + R(rotation) (rx cos ψ, ry sin ψ)``, ``ψ = 2π t / period + phase``."""

    center: tuple[float, float]
    radii: tuple[float, float]
    rotation: float = 0.0
    period_s: float = 10.0
    phase: float = 0.0

    def __post_init__(self) -> None:
        if not all(r > 0 for r in self.radii):
            raise ManipError(f"trajectory.radii: {list(self.radii)} must be > 0")
        if not self.period_s > 0:
            raise ManipError(f"trajectory.period: {self.period_s} must be > 0")

    @property
    def period(self) -> float:
        return self.period_s

    def _phase(self, t: np.ndarray) -> np.ndarray:
        return 2.0 * np.pi * np.asarray(t, dtype=float) / self.period_s + self.phase

    def position(self, t: np.ndarray) -> np.ndarray:
        psi = self._phase(t)
        local = np.stack([self.radii[0] * np.cos(psi), self.radii[1] * np.sin(psi)], axis=-1)
        return np.asarray(self.center) + local @ _rotation(self.rotation).T

    def velocity(self, t: np.ndarray) -> np.ndarray:
        psi = self._phase(t)
        rate = 2.0 * np.pi / self.period_s
        local = rate * np.stack(
            [-self.radii[0] * np.sin(psi), self.radii[1] * np.cos(psi)], axis=-1
        )
        return local @ _rotation(self.rotation).T


def circle(
    center: tuple[float, float], radius: float, period: float = 10.0, phase: float = 0.0
) -> Ellipse:
    """A circle is an ellipse with equal radii."""
    return Ellipse(center, (radius, radius), 0.0, period, phase)


@dataclass(frozen=True)
class Figure8(Trajectory):
    """Lissajous figure-eight ``c + R (a sin ψ, b sin ψ cos ψ)``, crossing itself at ``c``."""

    center: tuple[float, float]
    radii: tuple[float, float]
    rotation: float = 0.0
    period_s: float = 10.0
    phase: float = 0.0

    def __post_init__(self) -> None:
        if not all(r > 0 for r in self.radii):
            raise ManipError(f"trajectory.radii: {list(self.radii)} must be > 0")
        if not self.period_s > 0:
            raise ManipError(f"trajectory.period: {self.period_s} must be > 0")

    @property
    def period(self) -> float:
        return self.period_s

    def _phase(self, t: np.ndarray) -> np.ndarray:
        return 2.0 * np.pi * np.asarray(t, dtype=float) / self.period_s + self.phase

    def position(self, t: np.ndarray) -> np.ndarray:
        psi = self._phase(t)
        local = np.stack(
            [self.radii[0] * np.sin(psi), self.radii[1] * np.sin(psi) * np.cos(psi)], axis=-1
        )
        return np.asarray(self.center) + local @ _rotation(self.rotation).T

    def velocity(self, t: np.ndarray) -> np.ndarray:
        psi = self._phase(t)
        rate = 2.0 * np.pi / self.period_s
        local = rate * np.stack(
            [self.radii[0] * np.cos(psi), self.radii[1] * np.cos(2.0 * psi)], axis=-1
        )
        return local @ _rotation(self.rotation).T


@dataclass(frozen=True)
class Line(Trajectory):
    """Back and forth between ``start`` and ``end`` with a smooth (cosine) speed profile.

    ``x(t) = start + (end − start) (1 − cos ψ) / 2``: at rest at both ends, one return trip per
    period, so the desired velocity never jumps.
    """

    start: tuple[float, float]
    end: tuple[float, float]
    period_s: float = 10.0
    phase: float = 0.0

    def __post_init__(self) -> None:
        if not self.period_s > 0:
            raise ManipError(f"trajectory.period: {self.period_s} must be > 0")
        if np.allclose(self.start, self.end):
            raise ManipError("trajectory.end: must differ from trajectory.start")

    @property
    def period(self) -> float:
        return self.period_s

    def _phase(self, t: np.ndarray) -> np.ndarray:
        return 2.0 * np.pi * np.asarray(t, dtype=float) / self.period_s + self.phase

    def position(self, t: np.ndarray) -> np.ndarray:
        fraction = 0.5 * (1.0 - np.cos(self._phase(t)))
        delta = np.asarray(self.end) - np.asarray(self.start)
        return np.asarray(self.start) + fraction[..., None] * delta

    def velocity(self, t: np.ndarray) -> np.ndarray:
        rate = 0.5 * np.sin(self._phase(t)) * 2.0 * np.pi / self.period_s
        delta = np.asarray(self.end) - np.asarray(self.start)
        return rate[..., None] * delta


def check_in_workspace(
    arm: Arm, trajectory: Trajectory, duration: float, samples: int = 2001, elbow: str = "up"
) -> None:
    """Raise :class:`UnreachableError` unless the path over ``[0, duration]`` is reachable.

    For 2-DOF arms this is exact up to sampling (closed-form IK with joint limits); for other
    arms the radius of every sample must lie inside the arm's reachable annulus.
    """
    t = np.linspace(0.0, min(duration, trajectory.period) if duration > 0 else 0.0, samples)
    points = trajectory.position(t)  # (S, 2)
    if arm.dof == 2:
        _, reachable = arm.inverse_kinematics(points, elbow=elbow)  # type: ignore[arg-type]
    else:
        inner, outer = arm.radial_range
        radius = np.linalg.norm(points, axis=-1)
        reachable = (radius >= inner) & (radius <= outer)
    if not reachable.all():
        first = int(np.argmin(reachable))
        radius = np.linalg.norm(points, axis=-1)
        inner, outer = arm.radial_range
        raise UnreachableError(
            f"trajectory: leaves the workspace of arm {arm.name or arm.joints} "
            f"at t={t[first]:.3g} s, "
            f"point ({points[first, 0]:.3g}, {points[first, 1]:.3g}); the path's radius spans "
            f"[{radius.min():.3g}, {radius.max():.3g}], the arm reaches [{inner:.3g}, {outer:.3g}]"
        )
