"""The figures of ``docs/design.md`` (and its numbers) from the design sweeps' tables.

::

    uv run manip-run -m sweep=design/rr_isotropy_grid      # and the five other presets
    uv run python -m studies.design.figures outputs/multirun/design --out docs/figures/design
    uv run python -m studies.design.figures outputs/multirun/design --numbers

matplotlib (the ``figures`` dependency group) is imported only when figures are drawn.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from runner import results
from studies.design.analysis import (
    ISOTROPIC_RATIO,
    STUDIES,
    closed_form_curves,
    find_sweeps,
    numbers,
    sweep_optimum,
    sweep_table,
)
from studies.plotting import pyplot

#: What each panel of the indices figure shows: (summary column, closed-form column, title).
PANELS = (
    ("max", "max_isotropy", "largest isotropy index (objective max)"),
    ("gci", "gci_task", "global conditioning index (objective gci)"),
    ("dexterous_area", "dexterous_area", "area with isotropy ≥ 0.5 (objective dexterous_area)"),
)
#: The designs whose isotropy maps are drawn, a2 (a1 = 1).
MAP_RATIOS = (0.5, 0.7, 0.9, 1.2)


def figure_indices(plt, sweeps: dict[str, Path], out: Path) -> Path:
    """Each question's objective against a2: the closed form, the grid sweep, the Optuna
    trials and their best, Salisbury & Craig's ratio."""
    ratios = np.linspace(0.3, 1.5, 601)
    closed = closed_form_curves(ratios)
    fig, axes = plt.subplots(1, 3, figsize=(12.5, 3.8))
    for ax, (name, (column, closed_column, title)) in zip(
        axes, zip(STUDIES, PANELS, strict=True), strict=True
    ):
        ax.plot(ratios, closed[closed_column], "k-", lw=1, label="closed form (task plane)")
        if column == "gci":
            ax.plot(
                ratios, closed["gci_joint"], "k:", lw=1, label="joint-space mean, for comparison"
            )
        grid = sweeps.get(f"{name}_grid")
        if grid is not None:
            table = sweep_table(grid)
            ax.plot(table["a2"], table[column], "o-", ms=3.5, lw=1, color="C0", label="grid sweep")
        study = sweeps.get(f"{name}_optuna")
        if study is not None:
            table = sweep_table(study)
            best = sweep_optimum(table, column)
            ax.plot(table["a2"], table[column], "x", color="C1", ms=5, label="Optuna trials")
            ax.plot(best.a2, best.value, "*", color="C3", ms=12, mec="k", label="Optuna best")
        ax.axvline(ISOTROPIC_RATIO, color="grey", ls="--", lw=1, label="a2/a1 = 1/√2")
        ax.set_xlabel("a2 (a1 = 1)")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower center")
    fig.tight_layout()
    path = out / "rr_indices.png"
    fig.savefig(path)
    plt.close(fig)
    return path


def figure_maps(plt, sweep: Path, out: Path) -> Path:
    """The isotropy index over the workspace of a few designs of a grid sweep, the region where
    it is at least 0.5 outlined."""
    table = sweep_table(sweep)
    fig, axes = plt.subplots(1, len(MAP_RATIOS), figsize=(3.4 * len(MAP_RATIOS), 3.6))
    for ax, ratio in zip(axes, MAP_RATIOS, strict=True):
        row = table.iloc[int(np.argmin(np.abs(table["a2"] - ratio)))]
        grid = results.load(sweep / str(row["job_dir"]), table="grid")
        resolution = int(row["grid.resolution"])
        axis = np.linspace(row["grid_x_min"], row["grid_x_max"], resolution)
        spacing = axis[1] - axis[0]
        column = np.rint((grid["x"].to_numpy() - axis[0]) / spacing).astype(int)
        line = np.rint((grid["y"].to_numpy() - axis[0]) / spacing).astype(int)
        image = np.full((resolution, resolution), np.nan)
        image[line, column] = grid["isotropy"].to_numpy()
        extent = (axis[0], axis[-1], axis[0], axis[-1])
        shown = ax.imshow(image, origin="lower", extent=extent, cmap="viridis", vmin=0, vmax=1)
        ax.contour(axis, axis, np.nan_to_num(image), levels=[0.5], colors="w", linewidths=0.8)
        ax.set_title(
            f"a2 = {row['a2']:.2f}: gci {row['gci']:.3f}, max {row['max']:.3f}\n"
            f"area {row['area']:.2f}, of it ≥ 0.5: {row['dexterous_area']:.2f}",
            fontsize=8,
        )
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(shown, ax=axes, shrink=0.8, label="isotropy index")
    path = out / "rr_maps.png"
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path


def figures(root: Path, out: Path) -> list[Path]:
    sweeps = find_sweeps(root)
    if not sweeps:
        sys.exit(f"studies.design.figures: no design sweep under {root}")
    plt = pyplot("studies.design.figures")
    out.mkdir(parents=True, exist_ok=True)
    paths = [figure_indices(plt, sweeps, out)]
    if "rr_gci_grid" in sweeps:
        paths.append(figure_maps(plt, sweeps["rr_gci_grid"], out))
    return paths


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m studies.design.figures",
        description="The figures and numbers of docs/design.md from the design sweeps.",
    )
    parser.add_argument("root", type=Path, help="where the presets wrote their sweeps")
    parser.add_argument("--out", type=Path, default=Path("docs/figures/design"))
    parser.add_argument("--numbers", action="store_true", help="print the page's tables")
    args = parser.parse_args(argv)
    if args.numbers:
        print(numbers(args.root), end="")
        return
    for path in figures(args.root, args.out):
        print(path)


if __name__ == "__main__":
    main()
