"""mkdocs hook: the config-key and table-column reference, generated when the site is built.

``reference/config.md`` holds the marker ``<!-- manip:config-keys -->``: it becomes a table per
config node and per option, from the schemas Hydra checks configs against
(:func:`runner.config.root_schema`, each option's schema in
:data:`runner.config.OPTION_GROUPS`, each task kind's nodes), with each key's type, default
and the ``#:`` comment above its field. ``reference/columns.md`` holds
``<!-- manip:table-columns -->``: tiny jobs of each task kind are run while the site is built,
and every column of the tables they write is listed with its dtype and its description from
:data:`COLUMNS` below. A column that the jobs write and :data:`COLUMNS` does not describe,
or a description of a column no job writes, fails the build: the page cannot go stale.
"""

from __future__ import annotations

import dataclasses
import enum
import inspect
import re
import tempfile
import typing
from functools import cache
from pathlib import Path

CONFIG_MARKER = "<!-- manip:config-keys -->"
COLUMNS_MARKER = "<!-- manip:table-columns -->"

#: What each table column is; ``{i}`` stands for a joint number, ``{metric}`` for the job's
#: metric. Config columns (``arm.lengths``, ``controller.gain``, ...) are the config keys.
COLUMNS: dict[str, dict[str, str]] = {
    "Every summary": {
        "job_dir": "the job's directory in the sweep (sweep tables only)",
        "job": "the job's number in its sweep (0 for a single run)",
        "task": "the task kind: `workspace` or `tracking`",
        "status": "`ok`; a tracking rollout's `singular`, `joint_limit`, `diverged`; in a sweep "
        "table `failed`, `missing` (never started or no result) or `corrupt` for a job",
        "error": "why the job failed (NA where it did not)",
        "arm": "the arm's name (`arm.name`)",
        "metric": "the metric's name (`metric.name`)",
        "objective": "the config key `objective`: the summary column the job reports",
        "objective_value": "the job's objective, one number (the same in every row of a job)",
        "overrides": "the overrides that made the job, as on the command line",
        "wall_time_s": "the job's wall time, seconds",
        "seed": "the config key `seed`",
    },
    "Workspace summary": {
        "min": "the metric's smallest value over the reachable workspace",
        "max": "the metric's largest value",
        "mean": "the metric's mean over the reachable grid points",
        "median": "the metric's median over the reachable grid points",
        "gci": "global conditioning index: the mean isotropy index over the workspace "
        "(Gosselin & Angeles 1991), area-weighted",
        "area": "the reachable area, N h² for N reachable nodes of spacing h",
        "dexterous_fraction": "the share of the area where the isotropy index is >= "
        "`grid.dexterous_threshold`",
        "dexterous_area": "`dexterous_fraction · area`",
        "points": "reachable grid points (rows of grid.parquet)",
        "samples": "how the workspace was covered: the samples behind the map (`map_method`)",
        "map_method": "how the map was made: `closed_form_ik`, `self_motion_search`, "
        "`joint_grid_binned`",
        "map_budget": "what the method spent (samples, starts, steps)",
        "map_converged": "the share of points whose self-motion ascent converged",
        "engine": "what ran the self-motion search's ascent: `compiled` (the numba kernel, "
        "`grid.engine`) or `reference` (NumPy; every other map)",
        "argmin_x": "where the metric is smallest, x",
        "argmin_y": "where the metric is smallest, y",
        "argmin_q{i}": "the configuration there, joint i",
        "argmax_x": "where the metric is largest, x",
        "argmax_y": "where the metric is largest, y",
        "argmax_q{i}": "the configuration there, joint i",
        "ellipses": "manipulability ellipses drawn",
        "grid_x_min": "the heat map's extent: smallest x",
        "grid_x_max": "the heat map's extent: largest x",
        "grid_y_min": "the heat map's extent: smallest y",
        "grid_y_max": "the heat map's extent: largest y",
    },
    "grid.parquet": {
        "x": "the grid point, x",
        "y": "the grid point, y",
        "q{i}": "the configuration that reaches it (for a redundant arm the best found over "
        "its self-motion), joint i",
        "{metric}": "the metric there (a column named after the metric)",
    },
    "Pose workspace summary (`task_space=pose`; beside the workspace summary's)": {
        "task_space": "the config key `task_space`: `pose` (the column is absent for "
        "`position`)",
        "characteristic_length": "the length L the position rows of the pose Jacobian are "
        "divided by",
        "characteristic_length_source": "`auto` (the length of best isotropy) or `given`",
        "dexterous_workspace_area": "the area reachable at every orientation (Kumar & Waldron "
        "1981)",
        "orientation_range_mean": "the mean, over the reachable points, of the range of tip "
        "angles reachable there, radians",
        "orientation_samples": "tip angles tried at each point",
    },
    "Pose grid.parquet (beside grid.parquet's)": {
        "phi": "the tip angle φ at which the point's value was found, radians",
        "orientation_range": "the range of tip angles reachable at the point, radians",
    },
    "Tracking summary (one row per rollout)": {
        "rollout": "the rollout's number",
        "engine": "what simulated it: `reference` (NumPy) or `compiled` (numba kernels)",
        "error_initial": "the task error `‖x_d − x‖` at the start",
        "error_final": "... at the end",
        "error_max": "... its largest",
        "error_rms": "... its root mean square",
        "qdot_max": "the largest joint speed",
        "sigma_min": "the smallest σ_min of the Jacobian the controller used",
        "singular_steps": "flagged steps: near-singular or a speed jump",
        "near_singular_steps": "steps with σ_min below `controller.singular_tolerance`",
        "speed_jump_steps": "steps whose commanded speed jumped by more than `sim.speed_jump`",
        "limit_steps": "steps with a joint at or beyond its limit",
        "metric_min": "the job's metric along the path: smallest",
        "metric_mean": "... mean",
        "yoshikawa_min": "Yoshikawa's manipulability √det(J Jᵀ) along the path: smallest",
        "yoshikawa_mean": "... mean",
        "joint_drift_per_cycle": "over the last complete cycle: ‖q(CT) − q((C−1)T)‖",
        "task_drift_per_cycle": "... ‖x(CT) − x((C−1)T)‖",
        "singular_steps_per_cycle": "... the flagged steps",
        "secondary_error_initial": "`controller=task_priority`: the secondary task's error "
        "at the start",
        "secondary_error_final": "... at the end",
        "secondary_error_max": "... its largest",
        "q{i}_initial": "the start configuration, joint i",
        "path": "the path as placed (JSON: its class and fields)",
        "in_timeseries": "whether the rollout's series are in timeseries.parquet",
    },
    "timeseries.parquet": {
        "rollout": "the rollout's number",
        "step": "the step's number",
        "t": "time, seconds",
        "q{i}": "joint i",
        "qdot{i}": "joint i's speed",
        "x": "the end effector, x",
        "y": "the end effector, y",
        "x_d": "the desired position, x",
        "y_d": "the desired position, y",
        "error": "the task error's norm",
        "error_x": "the task error, x",
        "error_y": "the task error, y",
        "{metric}": "the job's metric (named after it; `metric_sigma_min` for sigma_min)",
        "yoshikawa": "Yoshikawa's manipulability",
        "sigma_min": "σ_min of the Jacobian the controller used",
        "singular": "the step is flagged: near-singular or a speed jump",
        "near_singular": "the step is flagged near-singular",
        "speed_jump": "the commanded speed jumped",
        "at_limit": "a joint at or beyond its limit",
        "secondary_error": "`controller=task_priority`: the secondary task's error",
    },
    "Pose tracking summary (`task_space=pose`; beside the tracking summary's)": {
        "task_space": "the config key `task_space`: `pose` (the column is absent for "
        "`position`)",
        "characteristic_length": "the length L the position rows of the pose Jacobian (and "
        "the position error the controller feeds back) are divided by",
        "characteristic_length_source": "`auto` (the length of best isotropy) or `given`",
        "orientation_error_final": "the orientation error `|wrap(φ_d − φ)|` at the end, "
        "radians (the `error_*` columns stay the position's)",
        "orientation_error_max": "... its largest",
        "orientation_drift_per_cycle": "over the last complete cycle: "
        "`|wrap(φ(CT) − φ((C−1)T))|`, radians",
    },
    "Pose timeseries.parquet (beside timeseries.parquet's)": {
        "phi": "the tip angle φ, radians in (−π, π]",
        "phi_d": "the desired tip angle φ_d (`trajectory.orientation`)",
        "error_phi": "the orientation error `wrap(φ_d − φ)`",
    },
}

POSE_SUMMARY = "Pose workspace summary (`task_space=pose`; beside the workspace summary's)"
POSE_GRID = "Pose grid.parquet (beside grid.parquet's)"
POSE_TRACKING = "Pose tracking summary (`task_space=pose`; beside the tracking summary's)"
POSE_TIMESERIES = "Pose timeseries.parquet (beside timeseries.parquet's)"
#: A pose table lists only the columns the position table it extends does not describe.
EXTENDS = {
    POSE_SUMMARY: "Workspace summary",
    POSE_GRID: "grid.parquet",
    POSE_TRACKING: "Tracking summary (one row per rollout)",
    POSE_TIMESERIES: "timeseries.parquet",
}

#: The tiny jobs whose tables the column reference lists.
JOBS = {
    "workspace": ["arm=rrr", "grid.resolution=9", "grid.samples=16", "grid.refine_steps=2",
                  "grid.ellipse_resolution=2"],
    "pose": ["arm=rrr", "task_space=pose", "grid.resolution=9", "grid.orientation_samples=8",
             "grid.ellipse_resolution=2"],
    "tracking": ["task=tracking", "arm=rrr", "controller=task_priority", "sim.duration=0.1",
                 "sim.rollouts=2"],
    "pose_tracking": ["task=tracking", "arm=rrr", "task_space=pose",
                      "characteristic_length=0.7", "trajectory.orientation=tangent-1.5708",
                      "trajectory.center=[0.9,0]", "trajectory.radius=0.2",
                      "trajectory.period=0.1", "sim.duration=0.1", "sim.rollouts=2"],
}  # fmt: skip


def on_page_markdown(markdown: str, page, config, files) -> str:
    if CONFIG_MARKER in markdown:
        markdown = markdown.replace(CONFIG_MARKER, config_reference())
    if COLUMNS_MARKER in markdown:
        markdown = markdown.replace(COLUMNS_MARKER, columns_reference())
    return markdown


# ------------------------------------------------------------------------------ config keys
def _comments(schema: type) -> dict[str, str]:
    """The ``#:`` comment above each field of ``schema`` and of its bases."""
    found: dict[str, str] = {}
    for cls in reversed(schema.__mro__):
        if not dataclasses.is_dataclass(cls) or cls.__module__ == "builtins":
            continue
        try:
            source = inspect.getsource(cls)
        except (OSError, TypeError):
            continue  # a schema derived at run time (runner.config.options.derived_schema)
        comment: list[str] = []
        for line in source.splitlines():
            stripped = line.strip()
            if stripped.startswith("#:"):
                comment.append(stripped[2:].strip())
                continue
            field = re.match(r"(\w+)\s*:", stripped)
            if field and comment:
                found[field.group(1)] = " ".join(comment)
            comment = []
    return found


def _type_name(annotation) -> str:
    if isinstance(annotation, type) and issubclass(annotation, enum.Enum):
        return " \\| ".join(f"`{member.value}`" for member in annotation)
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        arguments = [a for a in typing.get_args(annotation) if a is not type(None)]
        return " \\| ".join(_type_name(a) for a in arguments) + " \\| null"
    if origin is not None:
        inner = ", ".join(_type_name(a) for a in typing.get_args(annotation))
        return f"{getattr(origin, '__name__', str(origin))}[{inner}]"
    if annotation is typing.Any:
        return "any"
    return getattr(annotation, "__name__", str(annotation)).replace("|", "\\|")


def _default(field: dataclasses.Field) -> str:
    from omegaconf import MISSING

    if field.default is not dataclasses.MISSING:
        value = field.default
    elif field.default_factory is not dataclasses.MISSING:
        value = field.default_factory()
    else:
        return "required"
    if value == MISSING:
        return "required"
    if isinstance(value, enum.Enum):
        value = value.value
    if value is None:
        return "`null`"
    if dataclasses.is_dataclass(value):
        return "(node)"
    return f"`{value!r}`".replace("|", "\\|")


def _key_table(prefix: str, schema: type, skip: tuple[str, ...] = ()) -> str:
    hints = typing.get_type_hints(schema)
    comments = _comments(schema)
    rows = ["| key | type | default | |", "|---|---|---|---|"]
    for field in dataclasses.fields(schema):
        if field.name in skip or dataclasses.is_dataclass(hints.get(field.name)):
            continue
        description = comments.get(field.name, "").replace("|", "\\|")
        rows.append(
            f"| `{prefix}{field.name}` | {_type_name(hints[field.name])} | {_default(field)} "
            f"| {description} |"
        )
    return "\n".join(rows)


@cache
def config_reference() -> str:
    from runner.config import CONFIG_DIR, OPTION_GROUPS, register_schemas, root_schema
    from runner.config.schema import ArmConfig
    from runner.kinds import TASKS

    register_schemas()
    root = root_schema()
    parts = [
        "## Every job",
        "",
        _key_table("", root),
        "",
        "`task=<name>` picks the task kind: " + ", ".join(f"`{name}`" for name in TASKS) + ".",
        "",
        "## `arm`",
        "",
        "Options (`conf/arm/`): "
        + ", ".join(f"`{path.stem}`" for path in sorted((CONFIG_DIR / "arm").glob("*.yaml")))
        + ", and a plugin's (`manip.arms`) or your own config folder's.",
        "",
        _key_table("arm.", ArmConfig),
        "",
    ]
    metric = OPTION_GROUPS["metric"]
    parts += ["## `metric`", "", "| option | what |", "|---|---|"]
    parts += [
        f"| `{name}` | {metric.registry[name].description} |" for name in metric.names
    ]
    parts.append("")
    for name, kind in TASKS.items():
        for node, schema in kind.config_schemas.items():
            parts += [f"## `{node}` (task={name})", "", _key_table(f"{node}.", schema), ""]
    for group_name in ("controller", "trajectory"):
        group = OPTION_GROUPS[group_name]
        parts += [f"## `{group_name}`", ""]
        for option in group.names:
            schema = group.schema(option)
            doc = inspect.getdoc(schema) or ""
            summary = doc.split("\n\n")[0].replace("\n", " ")
            parts += [f"### `{group_name}={option}`", "", summary, "",
                      _key_table(f"{group_name}.", schema), ""]  # fmt: skip
    return "\n".join(parts)


# ------------------------------------------------------------------------------ columns
def _pattern(name: str, metric: str) -> str:
    """The :data:`COLUMNS` key that describes column ``name`` of a job of ``metric``."""
    if name == metric or name == f"metric_{metric}":
        return "{metric}"
    return re.sub(r"(?<=q)\d+|(?<=qdot)\d+", "{i}", name)


@cache
def _tables() -> dict[str, object]:
    import pandas as pd

    import runner
    from runner.sweep.table import collect

    with tempfile.TemporaryDirectory(prefix="manip-docs-") as scratch:
        sweep = Path(scratch)
        workspace = runner.run(JOBS["workspace"], sweep / "0")
        tracking = runner.run(JOBS["tracking"], sweep / "1")
        pose = runner.run(JOBS["pose"], sweep / "2")
        pose_tracking = runner.run(JOBS["pose_tracking"], sweep / "3")
        return {
            "Workspace summary": (workspace, "isotropy"),
            "grid.parquet": (pd.read_parquet(sweep / "0" / "grid.parquet"), "isotropy"),
            POSE_SUMMARY: (pose, "isotropy"),
            POSE_GRID: (pd.read_parquet(sweep / "2" / "grid.parquet"), "isotropy"),
            "Tracking summary (one row per rollout)": (tracking, "isotropy"),
            "timeseries.parquet": (pd.read_parquet(sweep / "1" / "timeseries.parquet"),
                                   "isotropy"),
            POSE_TRACKING: (pose_tracking, "isotropy"),
            POSE_TIMESERIES: (pd.read_parquet(sweep / "3" / "timeseries.parquet"), "isotropy"),
            "Every summary": (collect(sweep), "isotropy"),
        }  # fmt: skip


@cache
def columns_reference() -> str:
    tables = _tables()
    shared = COLUMNS["Every summary"]
    described: set[tuple[str, str]] = set()
    undescribed: list[str] = []
    parts = []
    for title, descriptions in COLUMNS.items():
        frame, metric = tables[title]
        rows = ["| column | dtype | |", "|---|---|---|"]
        seen: set[str] = set()
        columns = frame.dtypes.items()
        if title == "Every summary":  # the sweep table: only what every summary has
            columns = [(name, dtype) for name, dtype in columns if name in shared]
        for name, dtype in columns:
            if "." in name:
                continue  # a config column: reference/config.md
            pattern = _pattern(name, metric)
            if title != "Every summary" and pattern in shared and pattern not in descriptions:
                continue  # listed once, under "Every summary"
            if title in EXTENDS and pattern in COLUMNS[EXTENDS[title]]:
                continue  # listed under the position table
            if pattern not in descriptions:
                undescribed.append(f"{title}: {name}")
                continue
            described.add((title, pattern))
            if pattern in seen:
                continue
            seen.add(pattern)
            shown = pattern.replace("{i}", "<i>").replace("{metric}", "<metric>")
            rows.append(f"| `{shown}` | {dtype} | {descriptions[pattern]} |")
        parts += [f"## {title}", "", *rows, ""]
    stale = [
        f"{title}: {pattern}"
        for title, descriptions in COLUMNS.items()
        for pattern in descriptions
        if (title, pattern) not in described
    ]
    if undescribed or stale:
        raise RuntimeError(
            "docs/hooks/reference.py COLUMNS is out of date; "
            f"columns without a description: {undescribed}; descriptions of no column: {stale}"
        )
    return "\n".join(parts)
