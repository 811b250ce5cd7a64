"""runner.tasks.tracking: the streamed statistics and the recorded series are those of the
whole simulation kept in memory, to the last bit."""

import numpy as np
import pytest

from manip import cycles
from manip.metrics import metric_function, yoshikawa_manipulability
from manip.simulation import simulate
from runner.build import build
from runner.tasks import tracking


def reference(spec):
    """The previous implementation: every state kept, statistics over the whole arrays."""
    q0 = tracking.initial_configurations(spec)
    sim = spec.sim
    whole = simulate(spec.arm, spec.trajectory, spec.controller, q0, sim.dt, sim.duration,
                     sim.integrator, sim.speed_jump)  # fmt: skip
    metric = metric_function(spec.metric)(spec.arm.jacobian(whole.q))
    error_norm = whole.error_norm
    speed = np.abs(whole.qdot).max(axis=-1)
    statistics = {
        "error_initial": error_norm[0],
        "error_final": error_norm[-1],
        "error_max": error_norm.max(axis=0),
        "error_rms": np.sqrt(np.mean(error_norm**2, axis=0)),
        "qdot_max": speed.max(axis=0),
        "sigma_min": whole.sigma_min.min(axis=0),
        "singular_steps": whole.singular.sum(axis=0),
        "near_singular_steps": whole.near_singular.sum(axis=0),
        "speed_jump_steps": whole.speed_jump.sum(axis=0),
        "metric_min": metric.min(axis=0),
        "metric_mean": metric.mean(axis=0),
    }
    # The redundancy issue's columns, from the whole arrays with manip.cycles.
    w = yoshikawa_manipulability(spec.arm.jacobian(whole.q))
    steps = cycles.steps_per_cycle(spec.trajectory.period, sim.dt)
    ends = cycles.at_cycle_ends(whole.x, steps)
    statistics |= {
        "limit_steps": spec.arm.at_limits(whole.q).sum(axis=0),
        "yoshikawa_min": w.min(axis=0),
        "yoshikawa_mean": w.mean(axis=0),
    }
    if len(ends) >= 2:
        statistics |= {
            "joint_drift_per_cycle": cycles.joint_drift(whole.q, steps, spec.arm.is_revolute)[-1],
            "task_drift_per_cycle": np.linalg.norm(ends[-1] - ends[-2], axis=-1),
            "singular_steps_per_cycle": cycles.per_cycle(whole.singular, steps)[-1],
        }
    else:  # no complete cycle
        for name in ("joint_drift_per_cycle", "task_drift_per_cycle", "singular_steps_per_cycle"):
            statistics[name] = np.full(whole.status.shape, np.nan)
    if whole.secondary_error is not None:
        statistics |= {
            "secondary_error_initial": whole.secondary_error[0],
            "secondary_error_final": whole.secondary_error[-1],
            "secondary_error_max": whole.secondary_error.max(axis=0),
        }
    return whole, metric, statistics


CASES = [
    ["arm=rr", "controller=task_space"],
    ["arm=rr", "controller=joint_space"],
    ["arm=rrr", "controller=pseudoinverse", "controller.gain=0"],
    ["arm=rrr", "controller=augmented", "controller.constraint=[[1,0,0]]"],
    ["arm=rrr", "controller=nullspace", "sim.integrator=rk4"],
    ["arm=rrr", "controller=dls", "metric=sigma_min"],
    ["arm=rrr", "controller=nullspace", "controller.objective=manipulability"],
    ["arm=rrr", "controller=task_priority"],
    ["arm=rrr", "controller=task_priority", "controller.robust=true"],
]


@pytest.mark.parametrize("case", CASES, ids=lambda case: " ".join(case))
@pytest.mark.parametrize("timeseries_rollouts", [3, "null"])  # two passes / one pass
def test_streamed_statistics_and_series_are_the_whole_runs(compose, case, timeseries_rollouts):
    spec = build(compose(
        "task=tracking", *case, "trajectory.period=2", "sim.duration=3", "sim.rollouts=9",
        "recording.max_rollouts=2", f"recording.timeseries_rollouts={timeseries_rollouts}",
    ))  # fmt: skip
    result = tracking.compute(spec)
    whole, metric, expected = reference(spec)
    assert set(result.statistics) == set(expected)
    for name, values in expected.items():
        np.testing.assert_array_equal(result.statistics[name], values, err_msg=name)
    np.testing.assert_array_equal(result.status, whole.status)  # no joint limits here
    recorded = result.recorded
    assert recorded.rollouts == sorted(set(result.in_timeseries) | set(result.shown))
    rows = recorded.rollouts
    for name in ["q", "qdot", "x", "x_desired", "error", "sigma_min", "singular", "speed_jump"]:
        np.testing.assert_array_equal(getattr(recorded.states, name), getattr(whole, name)[:, rows])
    np.testing.assert_array_equal(recorded.metric, metric[:, rows])
    np.testing.assert_array_equal(recorded.error_norm, whole.error_norm[:, rows])
    final = expected["error_final"]
    assert {int(np.argmax(final)), int(np.argmin(final))} <= set(result.shown)


def test_decimation_keeps_every_kth_step_of_the_recorded_rollouts(compose):
    overrides = [
        "task=tracking",
        "sim.duration=1",
        "sim.rollouts=5",
        "recording.timeseries_rollouts=2",
    ]
    full = tracking.compute(build(compose(*overrides)))
    thin = tracking.compute(build(compose(*overrides, "recording.decimation=7")))
    np.testing.assert_array_equal(thin.recorded.steps, np.arange(0, 101, 7))
    np.testing.assert_array_equal(thin.recorded.states.q, full.recorded.states.q[::7])
    for name, values in full.statistics.items():  # the summary is over every step
        np.testing.assert_array_equal(thin.statistics[name], values, err_msg=name)


def test_one_rollout_differs_from_numpys_pairwise_mean_by_an_ulp_at_most(compose):
    spec = build(compose("task=tracking", "sim.duration=3"))
    result = tracking.compute(spec)
    _, _, expected = reference(spec)
    for name in ("error_rms", "metric_mean"):
        np.testing.assert_allclose(result.statistics[name], expected[name], rtol=4e-16, atol=0)
    for name in ("error_initial", "error_final", "error_max", "qdot_max", "singular_steps"):
        np.testing.assert_array_equal(result.statistics[name], expected[name])


def test_the_shown_rollouts_arms_and_ellipses_are_those_of_their_recorded_steps(compose):
    """What the recording draws is computed here: per shown rollout and recorded step, the
    arm's joints ending at the end effector and the ellipse at DEFAULT_ELLIPSE_SCALE."""
    from manip.ellipses import DEFAULT_ELLIPSE_SCALE
    from manip.metrics import singular_values

    spec = build(compose("task=tracking", "arm=rrr", "controller=nullspace", "sim.duration=1",
                         "sim.rollouts=6", "recording.max_rollouts=3",
                         "recording.decimation=5"))  # fmt: skip
    result = tracking.compute(spec)
    states, steps = result.recorded.states, len(result.recorded.steps)
    assert len(result.shown) == 3
    assert result.shown_poses.shape == (3, steps, spec.arm.dof + 1, 2)
    assert result.shown_ellipses.shape == (3, steps, tracking.ELLIPSE_POINTS, 2)
    for k, rollout in enumerate(result.shown):
        c = result.recorded.column(rollout)
        np.testing.assert_array_equal(result.shown_poses[k, :, 0], 0.0)  # the base
        np.testing.assert_allclose(result.shown_poses[k, :, -1], states.x[:, c], atol=1e-12)
        sigma = singular_values(spec.arm.jacobian(states.q[:, c]))  # (K, 2)
        radius = np.linalg.norm(result.shown_ellipses[k] - states.x[:, c, None], axis=-1)
        # The outline's first point is on the major axis.
        np.testing.assert_allclose(radius.max(axis=1), DEFAULT_ELLIPSE_SCALE * sigma[:, 0])
    wrapped = result.start_variables[:, spec.arm.is_revolute]
    assert result.start_variables.shape == result.q_initial.shape
    assert np.all((wrapped >= -np.pi) & (wrapped <= np.pi))


ENGINE_CASES = [
    ["arm=rr", "controller=task_space", "trajectory.radius=1.9"],  # near the outer boundary
    ["arm=rrr", "controller=nullspace", "controller.objective=joint_limits",
     "arm.limits=[[-2.5,2.5],[-2.0,2.0],[-2.0,2.0]]", "sim.integrator=rk4"],
    ["arm=rrr", "arm.joints=RRRR", "arm.lengths=[1,1,0.5,0.5]", "controller=task_priority",
     "controller.secondary=link_tip",
     "controller.secondary_link=1", "controller.secondary_target=[0.5,0.5]"],
    ["arm=rrr", "task_space=pose", "characteristic_length=0.7", "controller=pseudoinverse",
     "trajectory.center=[0.9,0]", "trajectory.radius=0.2",
     "trajectory.orientation=tangent-1.5708", "sim.integrator=rk4"],
    ["arm=rrr", "arm.joints=RRRR", "arm.lengths=[1,1,0.5,0.5]", "task_space=pose",
     "characteristic_length=0.7", "controller=nullspace", "trajectory.center=[1.2,0.4]",
     "trajectory.radius=0.3", "trajectory.orientation=0.3"],
]  # fmt: skip


@pytest.mark.parametrize("case", ENGINE_CASES, ids=lambda case: " ".join(case))
def test_sim_engine_compiled_and_reference_give_the_same_summary_and_series(compose, case):
    overrides = ["task=tracking", *case, "trajectory.period=2", "sim.duration=3",
                 "sim.rollouts=7", "recording.max_rollouts=2",
                 "recording.timeseries_rollouts=3"]  # fmt: skip
    from runner.tasks.tracking_compiled import compute_by_engine

    compiled = compute_by_engine(build(compose(*overrides, "sim.engine=compiled")))
    reference = compute_by_engine(build(compose(*overrides, "sim.engine=reference")))
    assert (compiled.engine, reference.engine) == ("compiled", "reference")
    assert set(compiled.statistics) == set(reference.statistics)
    for name, values in reference.statistics.items():
        if values.dtype.kind in "iub":
            np.testing.assert_array_equal(compiled.statistics[name], values, err_msg=name)
        else:
            np.testing.assert_allclose(
                compiled.statistics[name], values, rtol=1e-12, atol=0, err_msg=name
            )
    np.testing.assert_array_equal(compiled.status, reference.status)
    assert compiled.recorded.rollouts == reference.recorded.rollouts
    for name, values in reference.recorded.states.series().items():
        np.testing.assert_allclose(
            getattr(compiled.recorded.states, name), values, rtol=1e-12, atol=1e-12, err_msg=name
        )
    for name, values in reference.recorded.derived.items():
        np.testing.assert_allclose(compiled.recorded.derived[name], values, rtol=1e-12,
                                   err_msg=name)  # fmt: skip
    # The long table, gathered from each engine's layout of the records (the compiled one
    # rollout-major), has the same rows, every column contiguous.
    from runner.writers.tracking_tables import timeseries_columns

    compiled_table, reference_table = timeseries_columns(compiled), timeseries_columns(reference)
    assert list(compiled_table) == list(reference_table)
    for name, values in reference_table.items():
        assert compiled_table[name].flags.c_contiguous, name
        np.testing.assert_allclose(compiled_table[name], values, rtol=1e-12, atol=1e-12,
                                   err_msg=name)  # fmt: skip


def test_sim_engine_auto_compiles_only_jobs_long_enough_to_gain_and_where_a_kernel_fits():
    from manip.arm import Arm, rr_arm, rrr_arm
    from manip.controllers import Augmented, Pseudoinverse
    from runner.tasks.tracking_compiled import (
        AUTO_MIN_REFERENCE_SECONDS,
        reference_seconds,
        resolved_engine,
    )

    arm, controller = rr_arm(), Pseudoinverse()
    # The default job (20 s at dt = 0.01, one rollout) is short: the reference runs it.
    assert reference_seconds(2001, 1) < AUTO_MIN_REFERENCE_SECONDS
    assert resolved_engine("auto", arm, controller, "euler", 2001, 1) == "reference"
    assert resolved_engine("compiled", arm, controller, "euler", 2001, 1) == "compiled"
    # The job (1024 rollouts x 20000 steps) and a long single rollout compile.
    assert resolved_engine("auto", arm, controller, "euler", 20001, 1024) == "compiled"
    assert resolved_engine("auto", arm, controller, "rk4", 400001, 1) == "compiled"
    assert resolved_engine("reference", arm, controller, "euler", 20001, 1024) == "reference"
    four = Arm("RRRR", (1.0, 1.0, 0.5, 0.5))
    no_kernel = Augmented(constraint=((0, 1, 0, 0), (0, 0, 1, 0)))
    assert resolved_engine("auto", four, no_kernel, "euler", 20001, 1024) == "reference"
    assert resolved_engine("auto", rrr_arm(), Augmented(), "euler", 20001, 1024) == "compiled"
    # Under a pose task by the same rule, where a pose kernel fits.
    from manip.pose_tracking import ConstantOrientation, PoseTask

    pose = PoseTask(ConstantOrientation(0.3))
    assert resolved_engine("auto", rrr_arm(), controller, "rk4", 20001, 1024, pose) == "compiled"
    assert resolved_engine("auto", rrr_arm(), controller, "rk4", 2001, 1, pose) == "reference"
    assert resolved_engine("reference", rrr_arm(), controller, "rk4", 20001, 1024,
                           pose) == "reference"  # fmt: skip
    rrp = Arm("RRP", (1.0, 1.0, 0.5), limits=((-3.0, 3.0), (-3.0, 3.0), (0.0, 0.5)))
    assert resolved_engine("auto", rrp, controller, "euler", 20001, 1024, pose) == "reference"


def test_sim_engine_compiled_without_a_kernel_is_a_config_error(compose):
    from runner.errors import ConfigError

    overrides = ["task=tracking", "arm=rrr", "arm.joints=RRRR", "arm.lengths=[1,1,0.5,0.5]",
                 "controller=augmented", "controller.constraint=[[0,1,0,0],[0,0,1,0]]"]  # fmt: skip
    spec = build(compose(*overrides, "sim.engine=auto"))  # auto: the reference runs it
    assert spec.sim.engine == "auto"
    with pytest.raises(ConfigError, match=r"^sim\.engine: no compiled kernel .* auto or reference"):
        build(compose(*overrides, "sim.engine=compiled"))
