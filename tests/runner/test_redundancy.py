"""Redundancy resolution as the field does it, through the tracking task: each method from the
same starts of the 3-link arm on the report's ellipse, compared by its summary columns."""

import numpy as np
import pytest

from runner.build import build
from runner.tasks import tracking

LIMITS = "arm.limits=[null,[-2.6,1.2],[-2.6,1.2]]"
SETTING = ["task=tracking", "arm=rrr", "trajectory=ellipse", "sim.dt=0.02", "sim.duration=20",
           "sim.rollouts=24", "sim.initial_error=0", "recording.max_rollouts=1",
           "recording.timeseries_rollouts=1"]  # fmt: skip


@pytest.fixture(scope="module")
def outcomes():
    """Per method, its statistics (from the same 24 starts: the seed fixes them)."""
    from runner.api import compose_config

    methods = {
        "pseudoinverse": ["controller=pseudoinverse"],
        "open_loop": ["controller=pseudoinverse", "controller.gain=0"],
        "potential": ["controller=nullspace"],
        "manipulability": ["controller=nullspace", "controller.objective=manipulability"],
        "limits_plain": ["controller=pseudoinverse", LIMITS],
        "joint_limits": [
            "controller=nullspace",
            "controller.objective=joint_limits",
            LIMITS,
            "controller.potential_gain=50",  # Liégeois' criterion is small: 1/(n Δ²) a radian
        ],
        "task_priority": ["controller=task_priority"],
        "task_priority_robust": ["controller=task_priority", "controller.robust=true"],
    }
    results = {}
    for name, overrides in methods.items():
        result = tracking.compute(build(compose_config([*SETTING, *overrides])))
        results[name] = result
    return results


def test_the_same_starts_for_every_method_on_the_same_arm(outcomes):
    """The starts depend on the arm (its limits bound the IK seeds) and the seed only."""
    for group in (["pseudoinverse", "open_loop", "potential", "manipulability", "task_priority"],
                  ["limits_plain", "joint_limits"]):  # fmt: skip
        for name in group[1:]:
            np.testing.assert_array_equal(outcomes[name].q_initial, outcomes[group[0]].q_initial)


def test_the_manipulability_objective_raises_w_along_the_path(outcomes):
    """Yoshikawa 1985: following ∇w in the null space keeps the arm better conditioned than
    the minimum-norm motion from the same starts."""
    plain = outcomes["pseudoinverse"].statistics
    raised = outcomes["manipulability"].statistics
    assert np.median(raised["yoshikawa_mean"]) > np.median(plain["yoshikawa_mean"]) + 0.05
    assert np.mean(raised["yoshikawa_mean"] > plain["yoshikawa_mean"]) > 0.8
    assert np.median(raised["error_final"]) < 1e-3  # and the task is still tracked


def test_the_joint_limit_objective_hits_limits_less_often(outcomes):
    plain = outcomes["limits_plain"]
    avoiding = outcomes["joint_limits"]
    assert plain.statistics["limit_steps"].sum() > 0  # the plain motion does hit them
    assert avoiding.statistics["limit_steps"].sum() < 0.5 * plain.statistics["limit_steps"].sum()
    assert (plain.status[plain.statistics["limit_steps"] > 0] == "joint_limit").all()


def test_the_open_loop_pseudoinverse_drifts_and_the_potential_makes_the_motion_cyclic(outcomes):
    """Klein & Huang 1983: the pseudoinverse is not cyclic; the null-space potential is (from
    generic starts, after the first cycle)."""
    drift = outcomes["open_loop"].statistics
    assert np.median(drift["joint_drift_per_cycle"]) > 0.05
    assert np.median(drift["task_drift_per_cycle"]) > 1e-4  # the open loop drifts in the task too
    cyclic = outcomes["potential"].statistics
    assert np.median(cyclic["joint_drift_per_cycle"]) < 0.02
    closed = outcomes["pseudoinverse"].statistics  # closed loop: no task drift, joint drift
    assert np.median(closed["task_drift_per_cycle"]) < 1e-4
    assert np.median(closed["joint_drift_per_cycle"]) > 0.05


def test_task_priority_holds_the_secondary_task_without_disturbing_the_primary(outcomes):
    for name in ("task_priority", "task_priority_robust"):
        statistics = outcomes[name].statistics
        assert np.median(statistics["error_final"]) < 1e-3, name
        assert np.median(statistics["secondary_error_final"]) < np.median(
            statistics["secondary_error_initial"]
        ), name
    assert "secondary_error_final" not in outcomes["pseudoinverse"].statistics


def test_the_primary_task_does_not_depend_on_the_secondary_set_point(compose):
    """J q̇ = v whatever the secondary asks (J N = 0): the primary error with two set points
    differs only by the integration's error, which vanishes with the step (here O(dt))."""
    setting = ["task=tracking", "arm=rrr", "trajectory=ellipse", "sim.duration=5",
               "sim.rollouts=3", "sim.initial_error=0", "recording.timeseries_rollouts=3",
               "controller=task_priority"]  # fmt: skip
    difference = {}
    for dt in (0.02, 0.005, 0.00125):
        errors = [
            tracking.compute(build(compose(
                *setting, f"sim.dt={dt}", f"controller.secondary_target={target}"
            ))).recorded.error_norm
            for target in ("[0.0]", "[0.8]")
        ]  # fmt: skip
        difference[dt] = np.abs(errors[0] - errors[1]).max()
    assert difference[0.005] < 0.3 * difference[0.02]
    assert difference[0.00125] < 0.3 * difference[0.005] and difference[0.00125] < 5e-3


def test_per_cycle_columns_are_null_without_a_complete_cycle(compose):
    short = tracking.compute(build(compose("task=tracking", "sim.duration=5")))
    for name in ("joint_drift_per_cycle", "task_drift_per_cycle", "singular_steps_per_cycle"):
        assert np.isnan(short.statistics[name]).all(), name
    whole = tracking.compute(build(compose("task=tracking", "sim.duration=10")))
    assert np.isfinite(whole.statistics["joint_drift_per_cycle"]).all()
