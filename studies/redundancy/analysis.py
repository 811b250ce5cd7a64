"""The numbers of ``docs/redundancy.md`` from the redundancy sweep's tables.

::

    uv run manip-run -m sweep=redundancy
    uv run python -m studies.redundancy.figures outputs/multirun/redundancy --numbers

Every number comes from the sweep table (one row per start of every job: the tracking
summary's columns); nothing is simulated here.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from runner import results
from runner.sweep.table import job_directories

PRESET = re.compile(r"(?:^|\s)experiment=redundancy/(\S+)")

#: The methods in the page's order: preset -> (label, source).
METHODS: dict[str, tuple[str, str]] = {
    "pseudoinverse": ("pseudoinverse, K = 5", "minimum norm (Whitney 1969)"),
    "pseudoinverse_open_loop": ("pseudoinverse, open loop", "Klein & Huang 1983"),
    "dls": ("damped least squares, λ = 0.05", "Wampler 1986; Nakamura & Hanafusa 1986"),
    "augmented_q1": ("augmented, q̇1 = 0", "extended Jacobian (Baillieul 1985)"),
    "augmented_q23": ("augmented, q̇2 + q̇3 = 0", "extended Jacobian (Baillieul 1985)"),
    "nullspace_potential": ("null space, V = Σ q²/2", "Liégeois 1977"),
    "nullspace_manipulability": ("null space, max w", "Yoshikawa 1985"),
    "nullspace_joint_limits": ("null space, joint limits", "Liégeois 1977"),
    "task_priority": ("task priority, φ3 = 0", "Nakamura, Hanafusa & Yoshikawa 1987"),
    "task_priority_robust": ("task priority, robust", "Chiaverini 1997"),
}


def find_sweep(path: str | Path) -> Path:
    """The redundancy sweep at ``path``, or the newest one below it."""
    path = Path(path)
    candidates = [path, *(s.parent for s in path.glob("**/summary.parquet") if s.parent != path)]
    found = [c for c in candidates if (c / "summary.parquet").is_file() and _methods(c)]
    if not found:
        raise FileNotFoundError(
            f"{path}: no redundancy sweep found; run `manip-run -m sweep=redundancy` first"
        )
    return max(found, key=lambda c: (len(_methods(c)), (c / "summary.parquet").stat().st_mtime))


def _methods(sweep: Path) -> set[str]:
    if not job_directories(sweep):
        return set()
    overrides = pd.read_parquet(sweep / "summary.parquet", columns=["overrides"])["overrides"]
    return {m.group(1) for m in map(PRESET.search, overrides.astype(str)) if m}


def sweep_table(sweep: Path) -> pd.DataFrame:
    """The sweep table with a ``method`` column (the preset's name), in the page's order."""
    table = results.load(sweep)
    table["method"] = table["overrides"].astype(str).str.extract(PRESET, expand=False)
    table = table[table["method"].isin(list(METHODS))]
    order = {name: i for i, name in enumerate(METHODS)}
    return table.sort_values(
        ["method", "rollout"], key=lambda c: c.map(order) if c.name == "method" else c
    )


def per_method(table: pd.DataFrame) -> pd.DataFrame:
    """One row per method: medians (or shares) over its starts."""

    def summarise(rows: pd.DataFrame) -> pd.Series:
        secondary = rows.get("secondary_error_final")
        return pd.Series(
            {
                "starts": len(rows),
                "ok": int((rows["status"] == "ok").sum()),
                "error_final": rows["error_final"].median(),
                "task_drift_per_cycle": rows["task_drift_per_cycle"].median(),
                "joint_drift_per_cycle": rows["joint_drift_per_cycle"].median(),
                "with_singular_steps": float((rows["singular_steps"] > 0).mean()),
                "singular_steps_per_cycle": rows["singular_steps_per_cycle"].astype(float).mean(),
                "with_limit_steps": float((rows["limit_steps"] > 0).mean()),
                "limit_steps": rows["limit_steps"].astype(float).median(),
                "yoshikawa_mean": rows["yoshikawa_mean"].median(),
                "yoshikawa_min": rows["yoshikawa_min"].median(),
                "qdot_max": rows["qdot_max"].median(),
                "secondary_error_final": np.nan if secondary is None else secondary.median(),
            }
        )

    return table.groupby("method", sort=False)[list(table.columns)].apply(summarise)


def _sci(value: float) -> str:
    if not np.isfinite(value):
        return "—"
    return f"{value:.2g}"


def numbers(sweep: Path) -> str:
    """The page's table, as markdown."""
    rows = per_method(sweep_table(sweep))
    header = [
        "method", "source", "ok / starts", "error t=2T (median)", "task drift / cycle",
        "joint drift / cycle (rad)", "starts with singular steps", "singular steps / cycle",
        "starts at a limit", "limit steps (median)", "w mean (median)", "w min (median)",
        "max joint speed (median)", "secondary error t=2T",
    ]  # fmt: skip
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for method, row in rows.iterrows():
        label, source = METHODS[str(method)]
        cells = [
            f"{label} (`redundancy/{method}`)", source, f"{int(row['ok'])} / {int(row['starts'])}",
            _sci(row["error_final"]), _sci(row["task_drift_per_cycle"]),
            _sci(row["joint_drift_per_cycle"]), f"{100 * row['with_singular_steps']:.0f} %",
            f"{row['singular_steps_per_cycle']:.1f}", f"{100 * row['with_limit_steps']:.0f} %",
            f"{row['limit_steps']:.0f}", f"{row['yoshikawa_mean']:.3f}",
            f"{row['yoshikawa_min']:.3f}", f"{row['qdot_max']:.3g}",
            _sci(row["secondary_error_final"]),
        ]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return f"Sweep: {sweep} ({len(rows)} methods)\n\n" + "\n".join(lines) + "\n"
