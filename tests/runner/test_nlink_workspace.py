"""Workspace jobs of n-link arms: the self-motion search's keys, summary columns, tables and
memory estimate."""

import numpy as np
import pandas as pd
import pytest
from reference_maps import exhaustive_self_motion_task_grid

from manip.arm import Arm
from manip.metrics import metric_function
from runner.build import build
from runner.errors import ConfigError
from runner.memory import GIB, check_memory, estimate


def chain(n: int, *extra: str) -> list[str]:
    """Overrides for an arm of ``n`` unit revolute links (the ``rrr`` option, extended)."""
    lengths = ",".join(["1.0"] * n)
    return [
        "arm=rrr",
        f"arm.name=r{n}",
        f"arm.joints={'R' * n}",
        f"arm.lengths=[{lengths}]",
        *extra,
    ]


def test_an_rrrr_job_maps_the_search_and_says_how(run_job):
    summary, out = run_job(*chain(4, "metric=isotropy", "grid.resolution=25"))
    row = summary.iloc[0]
    assert row["samples"] == "task_grid_best_over_self_motion"
    assert row["map_method"] == "self_motion_search"
    assert (
        row["map_budget"]
        == "per radius: 2048 halton samples x 2 branches, 8 starts x 150 ascent steps"
    )
    assert (
        row["grid.samples"] == 2048 and row["grid.starts"] == 8 and row["grid.refine_steps"] == 150
    )
    assert 0.9 <= row["map_converged"] <= 1.0
    grid = pd.read_parquet(out / "grid.parquet")
    assert list(grid.columns) == ["x", "y", "q1", "q2", "q3", "q4", "isotropy"]
    arm = Arm("RRRR", (1.0,) * 4)
    q = grid[["q1", "q2", "q3", "q4"]].to_numpy()
    np.testing.assert_allclose(arm.forward_kinematics(q), grid[["x", "y"]], atol=1e-9)
    np.testing.assert_allclose(
        metric_function("isotropy")(arm.jacobian(q)), grid["isotropy"], rtol=0, atol=1e-12
    )
    assert len(grid) == row["points"] and grid["isotropy"].max() == row["max"] == 1.0
    # At least today's exhaustive map (12² distal samples on both branches) at every node.
    exhaustive = exhaustive_self_motion_task_grid(arm, "isotropy", 25, 12)
    reached = exhaustive.reachable
    x, y = exhaustive.points[reached].T
    old = pd.DataFrame({"x": x, "y": y, "old": exhaustive.values[reached]})
    merged = old.merge(grid, on=["x", "y"], how="left")  # the same axes: the same floats
    assert merged["isotropy"].notna().all()
    assert (merged["isotropy"] >= merged["old"] - 1e-5).all()


def test_the_budget_keys_change_the_map_and_are_recorded(run_job):
    small, _ = run_job(
        *chain(5, "metric=yoshikawa", "grid.resolution=21"),
        "grid.samples=8",
        "grid.starts=1",
        "grid.refine_steps=0",
    )
    default, _ = run_job(*chain(5, "metric=yoshikawa", "grid.resolution=21"))
    small, default = small.iloc[0], default.iloc[0]
    assert (
        small["map_budget"]
        == "per radius: 8 halton samples x 2 branches, 1 starts x 0 ascent steps"
    )
    assert small["grid.samples"] == 8 and small["map_converged"] == 0.0
    assert small["mean"] < default["mean"] - 0.1  # the samples alone, eight of them
    assert small["points"] == default["points"]  # the same reachable nodes


def test_a_limit_on_q1_makes_the_search_per_point(run_job):
    """A limit on q₁ stops the arm turning as a whole: a search at every node, said so, and
    every configuration inside the limit."""
    summary, out = run_job(
        *chain(4, "grid.resolution=15", "grid.samples=64", "arm.limits=[[-1.0,1.0],null,null,null]")
    )
    row = summary.iloc[0]
    assert row["map_budget"].startswith("per point: 64 halton samples")
    grid = pd.read_parquet(out / "grid.parquet")
    assert grid["q1"].between(-1.0 - 1e-8, 1.0 + 1e-8).all()  # Arm.within_limits: 2e-9


def test_a_24_link_arm_runs(run_job):
    """A 24-link arm: 48²² distal samples on a full grid were a broadcast error before."""
    summary, out = run_job(
        *chain(24, "grid.resolution=7", "grid.samples=64", "grid.refine_steps=20")
    )
    row = summary.iloc[0]
    assert row["status"] == "ok" and row["points"] == 29  # the 7 x 7 nodes inside radius 24
    grid = pd.read_parquet(out / "grid.parquet")
    assert len(grid.columns) == 2 + 24 + 1
    arm = Arm("R" * 24, (1.0,) * 24)
    q = grid[[f"q{i + 1}" for i in range(24)]].to_numpy()
    np.testing.assert_allclose(arm.forward_kinematics(q), grid[["x", "y"]], atol=1e-9)


def test_other_arms_say_their_method_and_joint_resolution_drives_the_joint_grid(run_job):
    rr = run_job("grid.resolution=21")[0].iloc[0]
    assert (
        rr["map_method"] == "closed_form_ik"
        and rr["map_budget"] == "1 IK solution per point (elbow up)"
    )
    assert np.isnan(rr["map_converged"]) and rr["engine"] == "reference"
    rrp = ["arm=rrr", "arm.name=rrp", "arm.joints=RRP", "arm.limits=[null,null,[0.0,0.5]]"]
    coarse = run_job(*rrp, "grid.resolution=21", "grid.joint_resolution=6")[0].iloc[0]
    fine = run_job(*rrp, "grid.resolution=21", "grid.joint_resolution=12")[0].iloc[0]
    assert coarse["map_method"] == "joint_grid_binned"
    assert coarse["map_budget"] == "6^3 = 216 joint samples, the largest value per cell"
    assert coarse["points"] == 6**3 and fine["points"] == 12**3


@pytest.mark.parametrize(
    ("override", "message"),
    [
        (
            "grid.samples=0",
            r"^grid\.samples: 0 must be in \[1, 1000000\] distal samples per point$",
        ),
        ("grid.starts=0", r"^grid\.starts: 0 must be in \[1, 64\] starts per point"),
        ("grid.starts=65", r"^grid\.starts: 65 must be in \[1, 64\]"),
        ("grid.refine_steps=-1", r"^grid\.refine_steps: -1 must be in \[0, 10000\] ascent steps$"),
    ],
)
def test_a_bad_budget_is_one_line_naming_the_key(compose, override, message):
    with pytest.raises(ConfigError, match=message):
        build(compose(*chain(4), override))


def test_grid_starts_at_most_two_per_sample(compose):
    with pytest.raises(
        ConfigError, match=r"^grid\.starts: 5 must be in \[1, 4\] .*2 x grid\.samples"
    ):
        build(compose(*chain(4), "grid.samples=2", "grid.starts=5"))


def test_the_memory_estimate_covers_the_search(compose):
    def needed(*overrides: str) -> float:
        return estimate(build(compose(*overrides))).bytes

    # Per grid point, linear in the joints (configurations), not in the budget.
    rrrr = needed(*chain(4, "grid.resolution=2001")) - needed(*chain(4, "grid.resolution=1001"))
    r16 = needed(*chain(16, "grid.resolution=2001")) - needed(*chain(16, "grid.resolution=1001"))
    points = 2001**2 - 1001**2
    assert 1.25 * 200 < rrrr / points < 1.25 * 260  # measured ~160 B a point (n = 3, 4)
    assert r16 / points > 1.25 * 570  # measured ~550 B a point (n = 16)
    assert needed(*chain(4, "grid.resolution=1001", "grid.samples=100000")) == needed(
        *chain(4, "grid.resolution=1001")
    )
    # A limit on q₁ means a search at every point: more memory per point.
    limited = chain(4, "grid.resolution=1001", "arm.limits=[[-3.0,3.0],null,null,null]")
    assert needed(*limited) > 1.5 * needed(*chain(4, "grid.resolution=1001"))
    with pytest.raises(ConfigError, match=r"^grid\.resolution: the job needs an estimated"):
        check_memory(build(compose(*chain(8, "grid.resolution=5001"))), available=1 * GIB)


def test_grid_engine_compiled_and_reference_give_the_same_job(run_job):
    overrides = chain(5, "metric=yoshikawa", "grid.resolution=11", "grid.samples=32",
                      "grid.starts=2", "grid.refine_steps=20",
                      "grid.ellipse_resolution=3")  # fmt: skip
    reference, _ = run_job(*overrides, "grid.engine=reference")
    compiled, _ = run_job(*overrides, "grid.engine=compiled")
    assert compiled.iloc[0]["grid.engine"] == "compiled"
    # What ran, beside what was asked: the column a sweep over grid.engine=auto is read by.
    assert (compiled.iloc[0]["engine"], reference.iloc[0]["engine"]) == ("compiled", "reference")
    for column in ("min", "max", "mean", "gci", "map_converged", "objective_value"):
        assert compiled.iloc[0][column] == reference.iloc[0][column], column


def test_grid_engine_auto_compiles_large_searches_where_the_kernel_fits(compose):
    from runner.tasks.workspace import resolved_grid_engine

    eight = build(compose("task=workspace", *chain(8)))
    assert eight.grid.engine == "auto"
    assert resolved_grid_engine(eight, 201) == "compiled"  # 2750 radii, 8 joints
    assert resolved_grid_engine(eight, 21) == "reference"  # too small to gain
    forced = build(compose("task=workspace", *chain(4, "grid.engine=compiled")))
    assert resolved_grid_engine(forced, 11) == "compiled"
    kept = build(compose("task=workspace", *chain(8, "grid.engine=reference")))
    assert resolved_grid_engine(kept, 201) == "reference"
    limited = build(
        compose("task=workspace", *chain(8, "arm.angle_convention=absolute",
                                         "arm.limits=[[-1,1],null,null,null,null,null,null,null]"))
    )  # fmt: skip
    assert resolved_grid_engine(limited, 201) == "reference"  # no kernel: auto is the library


@pytest.mark.parametrize(
    "overrides",
    [
        ["arm=rr"],
        ["arm=rrr", "task_space=pose"],
        chain(4, "arm.angle_convention=absolute", "arm.limits=[[-1,1],null,null,null]"),
    ],
)
def test_grid_engine_compiled_without_a_kernel_is_a_config_error(compose, overrides):
    allowed = r"^grid\.engine: compiled .* allowed: auto or reference$"
    with pytest.raises(ConfigError, match=allowed):
        build(compose("task=workspace", *overrides, "grid.engine=compiled"))
